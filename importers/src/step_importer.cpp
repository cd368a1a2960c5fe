// STEP (ISO 10303-21) through OpenCASCADE's XDE reader, with a reader of our own for AP242
// tessellated geometry (which OpenCASCADE 7.6 does not transfer). The import is a straight
// line of stages, one file each (the list is in step_file.h): read, parse, transfer and
// heal, tessellate, build the scene. This file only runs them in order and decides the
// route (B-rep, tessellated, the healing retry); no stage calls back into an earlier one.
//
// Unusable files are refused before OpenCASCADE sees them where the text shows it (no
// "ISO-10303-21" header, no "END-ISO-10303-21" trailer): the reader would otherwise return
// a partial model or nothing, silently.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <STEPControl_Reader.hxx>
#include <Standard_Failure.hxx>
#include <TDF_LabelSequence.hxx>
#include <XCAFDoc_DocumentTool.hxx>
#include <XCAFDoc_ShapeTool.hxx>
#include <XSControl_WorkSession.hxx>
#include <chrono>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "ap242_tessellated.h"
#include "cad2sg/graph/errors.h"
#include "large_stack.h"
#include "occt_transfer.h"
#include "registry.h"
#include "step_file.h"
#include "step_parse.h"
#include "step_reference_check.h"
#include "xde_scene.h"

namespace cad2sg::detail {
namespace {

using Clock = std::chrono::steady_clock;

/// The file's declared length unit into `report`, and how the document relates to it.
XdeUnits resolve_units(const std::vector<std::string>& length_units,
                       const Handle(TDocStd_Document) & doc, ImportReport& report) {
    if (!length_units.empty()) {
        report.unit = length_units.front();
        report.unit_to_metre = unit_name_to_metre(report.unit);
        if (report.unit_to_metre <= 0.0) {
            report.warn("unknown length unit '" + report.unit + "', read as millimetres");
            report.unit_to_metre = 0.001;
        }
    } else {
        report.unit = "MILLIMETRE";
        report.unit_to_metre = 0.001;
    }
    XdeUnits units;
    units.doc_unit_to_metre = 0.001;
    Standard_Real doc_unit = 0.0;
    if (XCAFDoc_DocumentTool::GetLengthUnit(doc, doc_unit, UnitsMethods_LengthUnit_Meter) &&
        doc_unit > 0.0)
        units.doc_unit_to_metre = doc_unit;
    units.model_unit_in_doc_units = report.unit_to_metre / units.doc_unit_to_metre;
    return units;
}

class StepImporter final : public Importer {
  public:
    [[nodiscard]] std::string_view format() const override { return "STEP"; }
    [[nodiscard]] std::vector<std::string> extensions() const override {
        return {".step", ".stp", ".p21"};
    }
    [[nodiscard]] bool sniff(std::string_view head) const override {
        const size_t h = head.find("ISO-10303-21");
        return h != std::string_view::npos && h < 2048;
    }

    [[nodiscard]] Scene read(const std::filesystem::path& path, const ImportOptions& opt,
                             ImportReport& report) const override {
        // OpenCASCADE's transfer recurses per assembly level: on a stack that holds the
        // deepest assembly step_reference_check.h accepts.
        Scene scene;
        run_with_stack(kStepReadStackBytes, [&] { scene = read_any_healing(path, opt, report); });
        return scene;
    }

  private:
    [[nodiscard]] Scene read_any_healing(const std::filesystem::path& path,
                                         const ImportOptions& opt, ImportReport& report) const {
        // Stage 1, read: the file's bytes, once, for every later stage and the retry.
        const StepFile file = read_step_file(path);
        try {
            if (opt.shape_healing != ShapeHealing::Auto)
                return read_checked(file, opt, report, opt.shape_healing);
            // Auto: light healing (deferred, on all cores). Full healing, from the same
            // bytes, only if that gives no geometry or fails. Faces it leaves bare are
            // reported, not retried: on the corpus a full re-read never recovered one
            // (trj6_b1: 289 of 292 faces triangulated light, 288 full; bug32314: 78 of 79
            // both) and took three times as long.
            ImportReport light = report;
            try {
                Scene s = read_checked(file, opt, light, ShapeHealing::Light);
                report = std::move(light);
                return s;
            } catch (const NoGeometryError&) {
            } catch (const Standard_Failure&) {
            }
            spdlog::info(
                "{}: no geometry with light shape healing; reading again with full "
                "healing",
                file.name);
            const double first_pass =
                light.read_seconds + light.tessellate_seconds + light.build_seconds;
            Scene healed = read_checked(file, opt, report, ShapeHealing::Full);
            report.stage_seconds["light_healing_attempt"] = first_pass;
            ++report.counts["healing_retries"];
            return healed;
        } catch (const Standard_Failure& e) {
            throw_reader_failure(file.name, "STEP", e);
        }
    }

    /// One pass over the stages with `heal` (not Auto).
    [[nodiscard]] Scene read_checked(const StepFile& file, const ImportOptions& opt,
                                     ImportReport& report, ShapeHealing heal) const {
        report.format = "STEP";
        if (!file.header)
            throw InputError(file.name,
                             file.binary ? "not a STEP file (binary data, no ISO-10303-21 header)"
                                         : "not a STEP file (no ISO-10303-21 header)");
        if (!file.trailer)
            throw InputError(file.name, file.data ? "truncated: no END-ISO-10303-21 (the file "
                                                    "ends inside its DATA section)"
                                                  : "truncated: no END-ISO-10303-21");

        // AP242 tessellated geometry without B-rep: OpenCASCADE 7.6 transfers none of it (and
        // its parser is quadratic on the long index lists); our own reader takes it.
        if (file.tessellated && !file.brep)
            return Ap242Tessellated::read(file.name, file.text, 0.001, report);

        const auto t0 = Clock::now();
        const XcafDocument xcaf;
        const Handle(TDocStd_Document)& doc = xcaf.handle();
        bool transferred = false;
        int roots = 0;
        std::vector<std::string> length_units;
        HealedShapes healed;
        std::optional<ReaderFinisher> finisher;  // checks and frees the reader while meshing
        {
            // Stage 2, parse.
            const std::unique_ptr<StepReading> reading = parse_step(file, opt, heal, report);
            // (Here the parsed model is complete and nothing is transferred yet.)
            // Cycles, self references, missing required entities, depth: refused before
            // the transfer walks them (it would crash).
            // A model left empty (its only entities unreferenced points, dropped by the
            // parser) has no graph to check: the transfer then finds no geometry.
            STEPControl_Reader& base = reading->reader->ChangeReader();
            if (base.StepModel()->NbEntities() > 0)
                check_step_references(base.StepModel(), base.WS()->Graph(), file.name);
            // Stage 3, transfer and heal.
            transferred = transfer_roots(*reading->reader, doc, report);
            healed = heal_transferred(*reading->healing, opt, report);
            roots = reading->roots;
            length_units = reading->length_units;
            Handle(XSControl_WorkSession) ws = reading->reader->ChangeReader().WS();
            finisher.emplace(std::move(reading->reader), ws, reading->capture.lines());
        }  // the reading's message capture and healing mode end here, before meshing
        report.read_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
        const XdeUnits units = resolve_units(length_units, doc, report);

        TDF_LabelSequence free_shapes;
        XCAFDoc_DocumentTool::ShapeTool(doc->Main())->GetFreeShapes(free_shapes);
        if (transferred && !free_shapes.IsEmpty()) {
            try {
                spdlog::debug("{}: read in {:.2f} s, unit {}", file.name, report.read_seconds,
                              report.unit);
                // Stages 4 and 5, tessellate and build the scene.
                Scene s = build_scene_from_xde(doc, units, file.name, opt, report, &healed);
                // Mixed files: the B-rep wins; the tessellated parts are only counted.
                if (file.tessellated)
                    if (const int64_t n = Ap242Tessellated::count_items(file.name, file.text);
                        n > 0)
                        s.notes["tessellated_items_skipped"] = n;
                finisher->add_checks(report);
                return s;
            } catch (const NoGeometryError&) {
                if (!file.tessellated) throw;
            }
        }
        // OpenCASCADE 7.6 transfers no shape from AP242 tessellated geometry.
        if (file.tessellated) {
            const auto tt = Clock::now();
            Scene s = Ap242Tessellated::read(file.name, file.text, report.unit_to_metre, report);
            report.build_seconds = std::chrono::duration<double>(Clock::now() - tt).count();
            finisher->add_checks(report);
            return s;
        }
        throw NoGeometryError(file.name, roots == 0
                                             ? "no geometry: no shape representation in the file"
                                             : fmt::format("no geometry: none of its {} root "
                                                           "entities gave a shape",
                                                           roots));
    }
};

}  // namespace

std::unique_ptr<Importer> make_step_importer() { return std::make_unique<StepImporter>(); }

}  // namespace cad2sg::detail
