// Stage 2 of a STEP import, parse: the text of the read stage (step_file.h) into
// OpenCASCADE's StepData model, inside an XDE reader (STEPCAFControl_Reader) set up for the
// transfer stage (occt_transfer.h). The Part 21 text is parsed from the StepFile's buffer by
// cad2sg's parser (step_part21.h), which falls back to OpenCASCADE's for the files it
// declines (OpenCASCADE's parser then reads the file itself). The code page of 8-bit names
// is settled here: ImportOptions::step_codepage, else the guess from the text.
//
// Between this stage and the transfer, `StepReading::reader` holds the parsed model and
// nothing has been transferred: the place for checks on the model as parsed.
#pragma once

#include <STEPCAFControl_Reader.hxx>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cad2sg/importers/importer.h"
#include "occt_healing.h"
#include "occt_session.h"
#include "step_file.h"
#include "step_part21.h"

namespace cad2sg::detail {

/// A STEP reader session from parse to the end of the transfer: OpenCASCADE's messages
/// captured (and readers serialised) and the shape healing mode set while it lives.
/// Destroy it (after handing the reader to a ReaderFinisher) before meshing.
struct StepReading {
    OcctMessageCapture capture;
    std::optional<ShapeHealingGuard> healing;
    std::unique_ptr<STEPCAFControl_Reader> reader;
    Handle(Part21Library) part21;
    std::vector<std::string> length_units;  ///< the file's declared length units
    int roots = 0;                          ///< roots for transfer
};

/// Parses `file` with `heal` (Off, Full or Light: not Auto) set for the transfer to come.
/// Adds stages "codepage" and "parse" and the counts "step_parser_fallbacks" and
/// "step_unreferenced_points_skipped" (CARTESIAN_POINT/DIRECTION entities nothing refers to,
/// left out by cad2sg's parser) to `report`.
/// Throws InputError naming the file when the text is refused or the reader fails.
[[nodiscard]] std::unique_ptr<StepReading> parse_step(const StepFile& file,
                                                      const ImportOptions& opt, ShapeHealing heal,
                                                      ImportReport& report);

}  // namespace cad2sg::detail
