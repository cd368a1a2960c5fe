// Stage 2: the STEP text parsed into a reader's model (see step_parse.h).
#include "step_parse.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <IFSelect_ReturnStatus.hxx>
#include <Interface_Static.hxx>
#include <STEPControl_Controller.hxx>
#include <STEPControl_Reader.hxx>
#include <Standard_Failure.hxx>
#include <TColStd_SequenceOfAsciiString.hxx>
#include <XSControl_WorkSession.hxx>
#include <chrono>
#include <string_view>

#include "cad2sg/graph/errors.h"

namespace cad2sg::detail {
namespace {

using Clock = std::chrono::steady_clock;

const char* status_text(IFSelect_ReturnStatus s) {
    switch (s) {
        case IFSelect_RetVoid:
            return "no data";
        case IFSelect_RetDone:
            return "done";
        case IFSelect_RetError:
            return "syntax or file error";
        case IFSelect_RetFail:
            return "reader failure";
        case IFSelect_RetStop:
            return "reader stopped";
    }
    return "unknown status";
}

/// The code page for read.step.codepage: the one asked for, else the guess from the text.
const char* resolve_code_page(const StepFile& file, const ImportOptions& opt,
                              ImportReport& report) {
    const char* code_page = nullptr;
    if (!opt.step_codepage.empty() && opt.step_codepage != "auto") {
        code_page = find_step_code_page(opt.step_codepage);
        if (!code_page)
            report.warn(fmt::format("unknown STEP code page '{}'; detecting it instead",
                                    opt.step_codepage));
    }
    if (!code_page) {
        code_page = guess_step_code_page(file.text);
        if (std::string_view(code_page) != "UTF8")
            spdlog::info(
                "{}: strings are not UTF-8; decoding them as {} (--step-codepage "
                "to choose)",
                file.name, code_page);
    }
    return code_page;
}

}  // namespace

std::unique_ptr<StepReading> parse_step(const StepFile& file, const ImportOptions& opt,
                                        ShapeHealing heal, ImportReport& report) {
    const std::string& name = file.name;
    const auto t0 = Clock::now();
    const char* code_page = resolve_code_page(file, opt, report);
    report.stage_seconds["codepage"] = std::chrono::duration<double>(Clock::now() - t0).count();

    auto r = std::make_unique<StepReading>();  // captures messages from here on
    STEPControl_Controller::Init();
    // The reader converts lengths to the session unit; pin it to millimetres.
    Interface_Static::SetCVal("xstep.cascade.unit", "MM");
    Interface_Static::SetCVal("read.step.codepage", code_page);
    r->healing.emplace(heal != ShapeHealing::Off, heal == ShapeHealing::Light);
    r->reader = std::make_unique<STEPCAFControl_Reader>();
    STEPCAFControl_Reader& reader = *r->reader;
    reader.SetColorMode(true);
    reader.SetNameMode(true);
    reader.SetLayerMode(true);
    reader.SetPropsMode(false);
    reader.SetSHUOMode(false);
    reader.SetGDTMode(false);
    reader.SetMatMode(false);
    reader.SetViewMode(false);
    const bool own_parser = opt.step_parser != "occt";
    r->part21 = new Part21Library(own_parser, &file.text, /*drop_unreferenced=*/true);
    reader.ChangeReader().WS()->SetLibrary(r->part21);
    IFSelect_ReturnStatus st = IFSelect_RetFail;
    const auto tp = Clock::now();
    try {
        // The name reaches only OpenCASCADE's parser, on a fallback.
        st = reader.ReadFile(name.c_str());
        report.stage_seconds["parse"] = std::chrono::duration<double>(Clock::now() - tp).count();
        if (!r->part21->refusal().empty()) throw InputError(name, r->part21->refusal());
        if (r->part21->dropped() > 0)
            report.counts["step_unreferenced_points_skipped"] =
                static_cast<int64_t>(r->part21->dropped());
        if (!r->part21->fallback_reason().empty() && own_parser) {
            spdlog::debug("{}: read by OpenCASCADE's STEP parser ({})", name,
                          r->part21->fallback_reason());
            ++report.counts["step_parser_fallbacks"];
        }
    } catch (const Standard_Failure& e) {
        throw InputError(name, fmt::format("STEP reader failed: {}", e.GetMessageString()));
    }
    if (st != IFSelect_RetDone) {
        std::string first;
        for (const auto& l : r->capture.lines())
            if (l.gravity >= Message_Fail) {
                first = l.text;
                break;
            }
        throw InputError(name, fmt::format("STEP reader failed ({}){}", status_text(st),
                                           first.empty() ? "" : ": " + first));
    }
    STEPControl_Reader& base = reader.ChangeReader();
    TColStd_SequenceOfAsciiString lu, au, su;
    try {
        base.FileUnits(lu, au, su);
    } catch (const Standard_Failure&) {
    }
    for (int i = 1; i <= lu.Length(); ++i) r->length_units.push_back(lu.Value(i).ToCString());
    r->roots = reader.NbRootsForTransfer();
    return r;
}

}  // namespace cad2sg::detail
