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

#include <algorithm>
#include <cctype>
#include <chrono>
#include <fstream>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "ap242_tessellated.h"
#include "cad2sg/graph/errors.h"
#include "occt_xde_scene.h"
#include "registry.h"
#include "large_stack.h"
#include "step_part21.h"
#include "step_reference_check.h"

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

/// OpenCASCADE's names for read.step.codepage (Interface_Static enum values).
constexpr const char* kCodePages[] = {
    "SJIS",      "EUC",       "NoConversion", "GB",        "UTF8",      "SystemLocale",
    "CP1250",    "CP1251",    "CP1252",       "CP1253",    "CP1254",    "CP1255",
    "CP1256",    "CP1257",    "CP1258",       "iso8859-1", "iso8859-2", "iso8859-3",
    "iso8859-4", "iso8859-5", "iso8859-6",    "iso8859-7", "iso8859-8", "iso8859-9",
    "CP850"};

/// The OpenCASCADE code page name matching `name` (case-insensitive), or nullptr.
const char* find_code_page(const std::string& name) {
    for (const char* cp : kCodePages) {
        const std::string_view v(cp);
        if (v.size() == name.size() &&
            std::equal(v.begin(), v.end(), name.begin(), [](char a, char b) {
                return std::tolower(static_cast<unsigned char>(a)) ==
                       std::tolower(static_cast<unsigned char>(b));
            }))
            return cp;
    }
    return nullptr;
}

/// Guesses the code page of the file's 8-bit bytes (Part 21 strings are ISO 646 with \X\,
/// \X2\ escapes, but CAD systems write raw local bytes): all high bytes valid UTF-8 (or
/// none) -> "UTF8"; else mostly runs of letters 0xC0..0xFF (whole words outside ASCII, as
/// Cyrillic) -> "CP1251"; else isolated accented letters among ASCII -> "CP1252".
const char* guess_step_code_page(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::vector<char> buf(1 << 20);
    size_t high = 0, in_runs = 0, letters = 0, invalid = 0;
    int need = 0;          // UTF-8 continuation bytes still expected
    bool prev_high = false;
    size_t run = 0;        // current run of high bytes
    auto end_run = [&] {
        if (run >= 2) in_runs += run;
        run = 0;
    };
    while (in) {
        in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
        const auto n = static_cast<size_t>(in.gcount());
        for (size_t i = 0; i < n; ++i) {
            const auto c = static_cast<unsigned char>(buf[i]);
            if (c < 0x80) {
                if (need > 0) ++invalid;
                need = 0;
                if (prev_high) end_run();
                prev_high = false;
                continue;
            }
            ++high;
            ++run;
            prev_high = true;
            if (c >= 0xC0) ++letters;
            if (need > 0) {
                if ((c & 0xC0) == 0x80) {
                    --need;
                    continue;
                }
                ++invalid;  // a lead byte too early: it starts the next sequence
                need = 0;
            }
            if ((c & 0xE0) == 0xC0 && c >= 0xC2) need = 1;
            else if ((c & 0xF0) == 0xE0) need = 2;
            else if ((c & 0xF8) == 0xF0 && c <= 0xF4) need = 3;
            else ++invalid;
        }
        if (invalid > 0 && high > 65536) break;  // enough evidence
    }
    end_run();
    if (need > 0) ++invalid;
    if (high == 0 || invalid == 0) return "UTF8";
    return (in_runs * 2 > high && letters * 4 > high * 3) ? "CP1251" : "CP1252";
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
        // OpenCASCADE's transfer recurses per assembly level: on a stack that holds the
        // deepest assembly step_reference_check.h accepts.
        Scene scene;
        run_with_stack(kStepReadStackBytes, [&] { scene = read_any_healing(path, opt, report); });
        return scene;
    }

private:
    [[nodiscard]] Scene read_any_healing(const std::filesystem::path& path,
                                         const ImportOptions& opt, ImportReport& report) const {
        try {
            if (opt.shape_healing >= 0) return read_checked(path, opt, report, opt.shape_healing);
            // Auto: light healing (deferred, on all cores). Full healing, reading the file
            // again, only if that gives no geometry or fails. Faces it leaves bare are
            // reported, not retried: on the corpus a full re-read never recovered one
            // (trj6_b1: 289 of 292 faces triangulated light, 288 full; bug32314: 78 of 79
            // both) and took three times as long.
            ImportReport light = report;
            try {
                Scene s = read_checked(path, opt, light, 2);
                report = std::move(light);
                return s;
            } catch (const NoGeometryError&) {
            } catch (const Standard_Failure&) {
            }
            spdlog::info("{}: no geometry with light shape healing; reading again with full "
                         "healing",
                         path.string());
            const double first_pass = light.read_seconds + light.tessellate_seconds +
                                      light.build_seconds;
            Scene healed = read_checked(path, opt, report, 1);
            report.stage_seconds["light_healing_attempt"] = first_pass;
            ++report.counts["healing_retries"];
            return healed;
        } catch (const Standard_Failure& e) {
            throw_reader_failure(path.string(), "STEP", e);
        }
    }

    [[nodiscard]] Scene read_checked(const std::filesystem::path& path, const ImportOptions& opt,
                                     ImportReport& report, int heal) const {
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

        // AP242 tessellated geometry without B-rep: OpenCASCADE 7.6 transfers none of it (and
        // its parser is quadratic on the long index lists); our own reader takes it.
        if (Ap242Tessellated::contains_tessellation(path) && !Ap242Tessellated::contains_brep(path))
            return Ap242Tessellated::read(path, 0.001, report);

        const auto t0 = Clock::now();
        const char* code_page = nullptr;
        if (!opt.step_codepage.empty() && opt.step_codepage != "auto") {
            code_page = find_code_page(opt.step_codepage);
            if (!code_page)
                report.warn(fmt::format("unknown STEP code page '{}'; detecting it instead",
                                        opt.step_codepage));
        }
        if (!code_page) {
            code_page = guess_step_code_page(path);
            if (std::string_view(code_page) != "UTF8")
                spdlog::info("{}: strings are not UTF-8; decoding them as {} (--step-codepage "
                             "to choose)",
                             file, code_page);
        }
        report.stage_seconds["codepage"] = std::chrono::duration<double>(Clock::now() - t0).count();
        const XcafDocument xcaf;
        const Handle(TDocStd_Document)& doc = xcaf.handle();
        XdeUnits units;
        std::vector<std::string> length_units;
        bool transferred = false;
        int roots = 0;
        HealedShapes healed;
        std::optional<ReaderFinisher> finisher;  // checks and frees the reader while meshing
        {
            OcctMessageCapture capture;
            STEPControl_Controller::Init();
            // The reader converts lengths to the session unit; pin it to millimetres.
            Interface_Static::SetCVal("xstep.cascade.unit", "MM");
            Interface_Static::SetCVal("read.step.codepage", code_page);
            ShapeHealingGuard healing(heal != 0, heal == 2);
            auto owned_reader = std::make_unique<STEPCAFControl_Reader>();
            STEPCAFControl_Reader& reader = *owned_reader;
            reader.SetColorMode(true);
            reader.SetNameMode(true);
            reader.SetLayerMode(true);
            reader.SetPropsMode(false);
            reader.SetSHUOMode(false);
            reader.SetGDTMode(false);
            reader.SetMatMode(false);
            reader.SetViewMode(false);
            const Handle(Part21Library) part21 =
                new Part21Library(opt.step_parser != "occt", /*drop_unreferenced=*/true);
            reader.ChangeReader().WS()->SetLibrary(part21);
            IFSelect_ReturnStatus st = IFSelect_RetFail;
            const auto tp = Clock::now();
            try {
                st = reader.ReadFile(file.c_str());
                report.stage_seconds["parse"] =
                    std::chrono::duration<double>(Clock::now() - tp).count();
                if (!part21->refusal().empty()) throw InputError(file, part21->refusal());
                if (part21->dropped() > 0)
                    report.counts["step_unreferenced_points_skipped"] =
                        static_cast<int64_t>(part21->dropped());
                if (!part21->fallback_reason().empty() && opt.step_parser != "occt") {
                    spdlog::debug("{}: read by OpenCASCADE's STEP parser ({})", file,
                                  part21->fallback_reason());
                    ++report.counts["step_parser_fallbacks"];
                }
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
            // Cycles, self references, missing required entities, depth: refused before
            // the transfer walks them (it would crash).
            check_step_references(base.StepModel(), base.WS()->Graph(), file);
            TColStd_SequenceOfAsciiString lu, au, su;
            try {
                base.FileUnits(lu, au, su);
            } catch (const Standard_Failure&) {
            }
            for (int i = 1; i <= lu.Length(); ++i) length_units.push_back(lu.Value(i).ToCString());
            roots = reader.NbRootsForTransfer();
            transferred = transfer_roots(reader, doc, report);
            healed = heal_transferred(healing, opt, report);
            finisher.emplace(std::move(owned_reader), base.WS(), capture.lines());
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
                Scene s = build_scene_from_xde(doc, units, file, opt, report, &healed);
                // Mixed files: the B-rep wins; the tessellated parts are only counted.
                if (Ap242Tessellated::contains_tessellation(path))
                    if (const int64_t n = Ap242Tessellated::count_items(path); n > 0)
                        s.notes["tessellated_items_skipped"] = n;
                finisher->add_checks(report);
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
            finisher->add_checks(report);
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
