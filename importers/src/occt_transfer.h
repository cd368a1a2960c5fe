// Stage 3 of a STEP or IGES import, transfer and heal: the parsed model's roots into the
// XCAF document (transfer_roots), the deferred light healing of what the transfer recorded
// (heal_transferred, occt_healing.h), and the reader finished off the critical path
// (ReaderFinisher: its entity checks become report warnings while the caller meshes).
// Takes a reader that has parsed the file (step_parse.h, or IGESCAFControl_Reader::ReadFile);
// hands the document and the HealedShapes to the scene stage (xde_scene.h).
#pragma once

#include <Interface_CheckIterator.hxx>
#include <XSControl_WorkSession.hxx>
#include <chrono>
#include <functional>
#include <future>
#include <memory>
#include <thread>

#include "occt_healing.h"
#include "occt_session.h"

namespace cad2sg::detail {

/// Heals what the transfer recorded (ShapeHealingGuard::heal_deferred on
/// import_threads(opt) threads) and puts the healing's time and counts in `report` (stage
/// "heal", "healed_shapes").
[[nodiscard]] HealedShapes heal_transferred(ShapeHealingGuard& healing, const ImportOptions& opt,
                                            ImportReport& report);

/// Finishes a reader off the critical path, on a thread of its own at low priority: computes
/// the work session's complete model check list (a pass over every entity: 20-100 ms on the
/// corpus files), then frees the reader (its model and transfer records: 20-30 ms), while
/// the caller meshes. The caller only holds the document, which the reader does not touch.
class ReaderFinisher {
  public:
    template <class Reader>
    ReaderFinisher(std::unique_ptr<Reader> reader, Handle(XSControl_WorkSession) ws,
                   std::vector<OcctMessageCapture::Line> messages) {
        auto found = std::make_shared<std::promise<ImportReport>>();
        found_ = found->get_future();
        start([r = std::shared_ptr<Reader>(std::move(reader)), ws = std::move(ws),
               messages = std::move(messages), found]() mutable {
            found->set_value(run_checks(ws, messages));
            ws.Nullify();
            r.reset();
        });
    }
    ~ReaderFinisher();
    ReaderFinisher(const ReaderFinisher&) = delete;
    ReaderFinisher& operator=(const ReaderFinisher&) = delete;

    /// Waits for the checks and adds them, with the messages captured during reading, to
    /// `report` (add_reader_checks), before the warnings already there. Once.
    void add_checks(ImportReport& report);

  private:
    void start(std::function<void()> work);
    /// The checks and `messages` as warnings and counts.
    static ImportReport run_checks(const Handle(XSControl_WorkSession) & ws,
                                   const std::vector<OcctMessageCapture::Line>& messages);

    std::future<ImportReport> found_;
    std::thread thread_;
};

/// Turns the reader's entity checks and captured messages into report warnings with counts
/// by kind ("syntax_errors", "unresolved_references", "reader_errors", "reader_warnings").
/// `max_lines` warning lines are kept per kind; the counts are exact.
void add_reader_checks(const Interface_CheckIterator& checks,
                       const std::vector<OcctMessageCapture::Line>& messages, ImportReport& report,
                       size_t max_lines = 5);

/// Transfers an XDE reader's roots (STEPCAFControl_Reader or IGESCAFControl_Reader) into
/// `doc`, timing it as stage "transfer"; an OpenCASCADE failure during the transfer becomes
/// a counted "reader_errors" warning (what was transferred before it is kept). Returns
/// whether the reader reported a successful transfer.
template <class XdeReader>
bool transfer_roots(XdeReader& reader, Handle(TDocStd_Document) doc, ImportReport& report) {
    const auto t0 = std::chrono::steady_clock::now();
    try {
        const bool ok = reader.Transfer(doc);
        report.stage_seconds["transfer"] =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return ok;
    } catch (const Standard_Failure& e) {
        report.warn(fmt::format("reader_errors: transfer aborted: {}", e.GetMessageString()));
        ++report.counts["reader_errors"];
        return false;
    }
}

}  // namespace cad2sg::detail
