// Stage 1 of a STEP import, read: the file's bytes, read from disk once, and what its text
// says (Part 21 header and trailer, schema, B-rep and/or tessellated content, code page).
// Every later stage (step_parse.h, ap242_tessellated.h) works on this buffer; none opens the
// file again. Plain C++, no OpenCASCADE.
//
// The STEP route, one stage per file, each handing its result to the next (step_importer.cpp
// runs them in this order; none calls back):
//   1. read             step_file.h         bytes + facts
//   2. parse            step_parse.h        Part 21 text -> StepData model (step_part21.h)
//      (AP242 tessellated files without B-rep leave here for ap242_tessellated.h)
//   3. transfer, heal   occt_transfer.h     model -> XCAF document, ShapeFix (occt_healing.h)
//   4. tessellate       brep_tessellate.h   unique part shapes -> triangles (pool, mesher
//                                           check, deviation measurement)
//   5. build the scene  xde_scene.h         XDE walk (xde_parts.h: names, colours, instancing)
//                                           and the Scene of the tessellated parts
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

namespace cad2sg::detail {

/// A STEP file's text and its facts. Built by read_step_file or step_file_from_memory.
struct StepFile {
    std::string name;  ///< for messages: the path, or the name given with the bytes
    std::string text;  ///< the whole file

    // From the first 8 KiB and the last 4 KiB of the text:
    bool header = false;   ///< "ISO-10303-21" within the first 2 KiB (after comments)
    bool trailer = false;  ///< "END-ISO-10303-21" within the last 4 KiB
    bool data = false;     ///< a DATA section starts in the first 8 KiB
    bool binary = false;   ///< NUL or many control bytes in the first 8 KiB
    /// The first name of the header's FILE_SCHEMA (e.g. "AUTOMOTIVE_DESIGN"), "" if none seen
    /// in the first 8 KiB. Informative only: no stage decides by it.
    std::string schema;

    // From the whole text (whole keywords: GEOMETRIC_SET is not TESSELLATED_GEOMETRIC_SET):
    /// AP242 tessellated faces or surface sets (TRIANGULATED_FACE, ...).
    bool tessellated = false;
    /// B-rep topology or wireframe sets OpenCASCADE transfers (ADVANCED_FACE, FACE_SURFACE,
    /// face bounds, loops, GEOMETRIC_(CURVE_)SET).
    bool brep = false;
};

/// Reads `path` whole, in one read, and finds its facts. Throws InputError naming the file
/// if it cannot be opened or read.
[[nodiscard]] StepFile read_step_file(const std::filesystem::path& path);

/// The facts of `text` (a whole STEP file held by the caller, e.g. a fuzzer), named `name`
/// in messages.
[[nodiscard]] StepFile step_file_from_memory(std::string name, std::string text);

/// The OpenCASCADE read.step.codepage name for the 8-bit bytes of `text` (Part 21 strings are
/// ISO 646 with \X\, \X2\ escapes, but CAD systems write raw local bytes): all high bytes
/// valid UTF-8 (or none) -> "UTF8"; else mostly runs of letters 0xC0..0xFF (whole words
/// outside ASCII, as Cyrillic) -> "CP1251"; else isolated accented letters among ASCII ->
/// "CP1252". Stops at the first MiB boundary past 64 Ki high bytes with an invalid sequence.
[[nodiscard]] const char* guess_step_code_page(std::string_view text);

/// The OpenCASCADE code page name matching `name` (case-insensitive: "utf8", "CP1251",
/// "iso8859-5", ...), or nullptr.
[[nodiscard]] const char* find_step_code_page(const std::string& name);

/// True if any of `words` occurs in `text` as a whole keyword (not inside a longer
/// identifier).
[[nodiscard]] bool contains_keyword(std::string_view text,
                                    std::initializer_list<std::string_view> words);

}  // namespace cad2sg::detail
