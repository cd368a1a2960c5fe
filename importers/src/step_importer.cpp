// STEP (ISO 10303-21) through OpenCASCADE's XDE reader, with a reader of our own for AP242
// tessellated geometry (which OpenCASCADE 7.6 does not transfer).
//
// Unusable files are refused before OpenCASCADE sees them where the text shows it (no
// "ISO-10303-21" header, no "END-ISO-10303-21" trailer): the reader would otherwise return
// a partial model or nothing, silently.
#include <IFSelect_ReturnStatus.hxx>
#include <Interface_Static.hxx>
#include <STEPCAFControl_Reader.hxx>
#include <STEPControl_Controller.hxx>
#include <STEPControl_Reader.hxx>
#include <Standard_Failure.hxx>
#include <TColStd_SequenceOfAsciiString.hxx>
#include <TDF_LabelSequence.hxx>
#include <XCAFDoc_DocumentTool.hxx>
#include <XCAFDoc_ShapeTool.hxx>
#include <XSControl_WorkSession.hxx>

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <fstream>

#include "ap242_tessellated.h"
#include "cad2sg/graph/errors.h"
#include "occt_xde_scene.h"
#include "registry.h"

namespace cad2sg::detail {
namespace {

using Clock = std::chrono::steady_clock;

/// What the raw text says about a STEP file, from its first and last few KiB.
struct StepTextCheck {
    bool header = false;   ///< "ISO-10303-21" near the start
    bool trailer = false;  ///< "END-ISO-10303-21" near the end
    bool data = false;     ///< a DATA section starts in the head
    bool binary = false;   ///< NUL or many control bytes in the head
};

StepTextCheck check_step_text(const std::filesystem::path& path) {
    StepTextCheck r;
    std::ifstream in(path, std::ios::binary);
    std::string head(8192, '\0');
    in.read(head.data(), static_cast<std::streamsize>(head.size()));
    head.resize(static_cast<size_t>(in.gcount()));
    size_t control = 0;
    for (unsigned char c : head)
        if (c == 0 || (c < 32 && c != '\n' && c != '\r' && c != '\t' && c != '\f')) ++control;
    r.binary = control > head.size() / 100 + 2;
    // The header must come first (after whitespace or comments, allowed by Part 21).
    const size_t h = head.find("ISO-10303-21");
    r.header = h != std::string::npos && h < 2048;
    r.data = head.find("DATA;") != std::string::npos;
    in.clear();
    in.seekg(0, std::ios::end);
    const auto size = static_cast<std::streamoff>(in.tellg());
    const std::streamoff tail_len = std::min<std::streamoff>(size, 4096);
    std::string tail(static_cast<size_t>(tail_len), '\0');
    in.seekg(size - tail_len);
    in.read(tail.data(), tail_len);
    r.trailer = tail.find("END-ISO-10303-21") != std::string::npos;
    return r;
}

const char* status_text(IFSelect_ReturnStatus s) {
    switch (s) {
        case IFSelect_RetVoid: return "no data";
        case IFSelect_RetDone: return "done";
        case IFSelect_RetError: return "syntax or file error";
        case IFSelect_RetFail: return "reader failure";
        case IFSelect_RetStop: return "reader stopped";
    }
    return "unknown status";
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
        try {
            return read_checked(path, opt, report);
        } catch (const Standard_Failure& e) {
            throw InputError(path.string(),
                             fmt::format("STEP reader failed: OpenCASCADE exception {}: {}",
                                         e.DynamicType()->Name(),
                                         e.GetMessageString() ? e.GetMessageString() : ""));
        }
    }

private:
    [[nodiscard]] Scene read_checked(const std::filesystem::path& path, const ImportOptions& opt,
                                     ImportReport& report) const {
        const std::string file = path.string();
        report.format = "STEP";
        const StepTextCheck text = check_step_text(path);
        if (!text.header)
            throw InputError(file, text.binary
                                       ? "not a STEP file (binary data, no ISO-10303-21 header)"
                                       : "not a STEP file (no ISO-10303-21 header)");
        if (!text.trailer)
            throw InputError(file, text.data ? "truncated: no END-ISO-10303-21 (the file ends "
                                               "inside its DATA section)"
                                             : "truncated: no END-ISO-10303-21");

        const auto t0 = Clock::now();
        Handle(TDocStd_Document) doc = new_xcaf_document();
        XdeUnits units;
        std::vector<std::string> length_units;
        bool transferred = false;
        int roots = 0;
        {
            OcctMessageCapture capture;
            STEPControl_Controller::Init();
            // The reader converts lengths to the session unit; pin it to millimetres.
            Interface_Static::SetCVal("xstep.cascade.unit", "MM");
            STEPCAFControl_Reader reader;
            reader.SetColorMode(true);
            reader.SetNameMode(true);
            reader.SetLayerMode(true);
            reader.SetPropsMode(false);
            reader.SetSHUOMode(false);
            reader.SetGDTMode(false);
            reader.SetMatMode(false);
            reader.SetViewMode(false);
            IFSelect_ReturnStatus st = IFSelect_RetFail;
            try {
                st = reader.ReadFile(file.c_str());
            } catch (const Standard_Failure& e) {
                throw InputError(file, fmt::format("STEP reader failed: {}",
                                                   e.GetMessageString()));
            }
            if (st != IFSelect_RetDone) {
                std::string first;
                for (const auto& l : capture.lines())
                    if (l.gravity >= Message_Fail) {
                        first = l.text;
                        break;
                    }
                throw InputError(file, fmt::format("STEP reader failed ({}){}", status_text(st),
                                                   first.empty() ? "" : ": " + first));
            }
            STEPControl_Reader& base = reader.ChangeReader();
            TColStd_SequenceOfAsciiString lu, au, su;
            try {
                base.FileUnits(lu, au, su);
            } catch (const Standard_Failure&) {
            }
            for (int i = 1; i <= lu.Length(); ++i) length_units.push_back(lu.Value(i).ToCString());
            roots = reader.NbRootsForTransfer();
            try {
                transferred = reader.Transfer(doc);
            } catch (const Standard_Failure& e) {
                report.warn(fmt::format("reader_errors: transfer aborted: {}",
                                        e.GetMessageString()));
                ++report.counts["reader_errors"];
            }
            add_reader_checks(base.WS()->ModelCheckList(), capture.lines(), report);
        }
        report.read_seconds = std::chrono::duration<double>(Clock::now() - t0).count();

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
        units.doc_unit_to_metre = 0.001;
        {
            Standard_Real doc_unit = 0.0;
            if (XCAFDoc_DocumentTool::GetLengthUnit(doc, doc_unit, UnitsMethods_LengthUnit_Meter) &&
                doc_unit > 0.0)
                units.doc_unit_to_metre = doc_unit;
        }
        units.model_unit_in_doc_units = report.unit_to_metre / units.doc_unit_to_metre;

        TDF_LabelSequence free_shapes;
        XCAFDoc_DocumentTool::ShapeTool(doc->Main())->GetFreeShapes(free_shapes);
        if (transferred && !free_shapes.IsEmpty()) {
            try {
                spdlog::debug("{}: read in {:.2f} s, unit {}", file, report.read_seconds,
                              report.unit);
                Scene s = build_scene_from_xde(doc, units, file, opt, report);
                // Mixed files: the B-rep wins; the tessellated parts are only counted.
                if (Ap242Tessellated::contains_tessellation(path))
                    if (const int64_t n = Ap242Tessellated::count_items(path); n > 0)
                        s.notes["tessellated_items_skipped"] = n;
                return s;
            } catch (const NoGeometryError&) {
                if (!Ap242Tessellated::contains_tessellation(path)) throw;
            }
        }
        // OpenCASCADE 7.6 transfers no shape from AP242 tessellated geometry.
        if (Ap242Tessellated::contains_tessellation(path)) {
            const auto tt = Clock::now();
            Scene s = Ap242Tessellated::read(path, report.unit_to_metre, report);
            report.build_seconds = std::chrono::duration<double>(Clock::now() - tt).count();
            return s;
        }
        throw NoGeometryError(file, roots == 0 ? "no geometry: no shape representation in the file"
                                               : fmt::format("no geometry: none of its {} root "
                                                             "entities gave a shape",
                                                             roots));
    }
};

}  // namespace

std::unique_ptr<Importer> make_step_importer() { return std::make_unique<StepImporter>(); }

}  // namespace cad2sg::detail
