#pragma once
/// Private to importers/: turns an OpenCASCADE XDE (XCAF) document into a Scene. Shared by
/// the STEP and the IGES importer; OpenCASCADE types never leave importers/src.
#include <Message_Gravity.hxx>
#include <Message_Printer.hxx>
#include <TDocStd_Document.hxx>

#include <chrono>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <Standard_Failure.hxx>

#include "cad2sg/graph/errors.h"
#include "cad2sg/importers/importer.h"
#include "occt_healing.h"

namespace cad2sg::detail {

/// How the document's lengths relate to metres and to the file's declared unit.
struct XdeUnits {
    /// One document length unit in metres (the readers convert to the session unit, mm).
    double doc_unit_to_metre = 0.001;
    /// One model (file) unit in document units; absolute deflections are given in model units.
    double model_unit_in_doc_units = 1.0;
};

/// The document holds no usable geometry (no shape, or nothing that tessellates).
class NoGeometryError : public InputError {
public:
    using InputError::InputError;
};

/// Builds the Scene of `doc` (see occt_xde_scene.cpp for the mapping rules: node per part
/// instance, shared meshes, colors, units, far-origin precision). Fills the tessellation time
/// and counts in `report`. Part shapes and face colors go through `healed` (a deferred light
/// healing) where given. Throws NoGeometryError naming `file` when the document holds no
/// geometry at all.
[[nodiscard]] Scene build_scene_from_xde(const Handle(TDocStd_Document)& doc, const XdeUnits& units,
                                         const std::string& file, const ImportOptions& opt,
                                         ImportReport& report,
                                         const HealedShapes* healed = nullptr);

/// A new, empty XCAF document (thread-safe), closed when this goes out of scope: the
/// application session keeps every document it made alive until it is closed (a batch
/// grew by 13 MB per trj4_pm2 file).
class XcafDocument {
public:
    XcafDocument();
    ~XcafDocument();
    XcafDocument(const XcafDocument&) = delete;
    XcafDocument& operator=(const XcafDocument&) = delete;
    [[nodiscard]] const Handle(TDocStd_Document)& handle() const { return doc_; }

private:
    Handle(TDocStd_Document) doc_;
};

/// Captures what OpenCASCADE's readers send to the default messenger while it lives, and
/// silences the stock printers (which write to stdout and would break `info --json`).
/// Only one capture can be active at a time (a process-wide mutex serialises readers).
class OcctMessageCapture {
public:
    OcctMessageCapture();
    ~OcctMessageCapture();
    OcctMessageCapture(const OcctMessageCapture&) = delete;
    OcctMessageCapture& operator=(const OcctMessageCapture&) = delete;

    struct Line {
        Message_Gravity gravity;
        std::string text;
    };
    /// Lines received so far (warnings and worse; trace/info dropped).
    [[nodiscard]] std::vector<Line> lines() const;

private:
    std::unique_lock<std::mutex> lock_;
    Handle(Message_Printer) printer_;
    std::vector<Handle(Message_Printer)> saved_;
};

/// One readable line from a name: UTF-8, raw CR/LF/TAB replaced by spaces, runs collapsed,
/// trimmed.
[[nodiscard]] std::string clean_name(std::string s);

}  // namespace cad2sg::detail

#include <Interface_CheckIterator.hxx>
#include <XSControl_WorkSession.hxx>

#include <functional>
#include <future>
#include <memory>
#include <thread>

namespace cad2sg::detail {

/// Worker threads for an import: ImportOptions::threads, all cores by default, 1 when not
/// parallel.
[[nodiscard]] unsigned import_threads(const ImportOptions& opt);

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
    static ImportReport run_checks(const Handle(XSControl_WorkSession)& ws,
                                   const std::vector<OcctMessageCapture::Line>& messages);

    std::future<ImportReport> found_;
    std::thread thread_;
};

/// Turns the reader's entity checks and captured messages into report warnings with counts
/// by kind ("syntax_errors", "unresolved_references", "reader_errors", "reader_warnings").
/// `max_lines` warning lines are kept per kind; the counts are exact.
void add_reader_checks(const Interface_CheckIterator& checks,
                       const std::vector<OcctMessageCapture::Line>& messages,
                       ImportReport& report, size_t max_lines = 5);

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

/// An OpenCASCADE failure escaping a reader, as the InputError the user sees:
/// "FILE: STEP reader failed: OpenCASCADE exception TYPE: MESSAGE".
[[noreturn]] inline void throw_reader_failure(const std::string& file, const char* format,
                                              const Standard_Failure& e) {
    throw InputError(file, fmt::format("{} reader failed: OpenCASCADE exception {}: {}", format,
                                       e.DynamicType()->Name(),
                                       e.GetMessageString() ? e.GetMessageString() : ""));
}

/// Length of a unit named in a STEP or IGES file ("MILLIMETRE", "MM", "INCH", "IN", ...) in
/// metres; 0 if unknown.
[[nodiscard]] double unit_name_to_metre(std::string name);

}  // namespace cad2sg::detail
