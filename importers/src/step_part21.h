// A fast reader of STEP Part 21 text into OpenCASCADE's StepData model.
//
// OpenCASCADE 7.6 parses Part 21 with a flex scanner and a bison parser (StepFile_Read) at
// about 15-20 MB/s: a third of cad2sg's wall time on the corpus assemblies, spent on one core
// while the other waits. parse_part21() produces the very records that parser hands to
// StepData_StepReaderData (same record order, sub-list numbering, parameter texts and types),
// in one pass over the file held in memory; load_part21() then runs OpenCASCADE's own
// entity recognition and loading on them, so the model is the one OpenCASCADE builds.
//
// It takes the well-formed subset of Part 21 that real files use and declines everything
// else (a syntax error, a scope, an unterminated string or comment, a token the flex scanner
// would call "misc"): Part21Library falls back to OpenCASCADE's reader for those files, whose
// error recovery and messages then stay exactly OpenCASCADE's.
#pragma once

#include <IFSelect_WorkLibrary.hxx>
#include <Interface_ParamType.hxx>
#include <StepData_Protocol.hxx>
#include <StepData_StepModel.hxx>
#include <StepSelect_WorkLibrary.hxx>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace cad2sg::detail {

/// Records of a Part 21 file as StepFile_Read collects them (StepFile_ReadData): entities,
/// sub-lists ("$n", before the record that holds them) and the parts of complex entities
/// ("#0" after the first), each with its parameters.
struct Part21Records {
    struct Param {
        const char* text;  ///< NUL-terminated, owned by `texts`
        Interface_ParamType type;
    };
    struct Record {
        const char* ident;   ///< "#12", "$1", "#0"
        const char* type;    ///< entity type, or "/* (SUB) */" for an untyped sub-list
        uint32_t first = 0;  ///< into params
        uint32_t count = 0;
    };
    std::vector<Record> records;
    std::vector<Param> params;
    int header_records = 0;                      ///< records before DATA
    size_t dropped_unreferenced = 0;             ///< see parse_part21's drop_unreferenced
    std::vector<std::unique_ptr<char[]>> texts;  ///< token texts and sub-list names
};

/// The records of `text` (a whole Part 21 file), or nullopt when the text leaves the subset
/// this parser reproduces; `why` then says where and what (line numbers from 1), and
/// `*refused` whether OpenCASCADE's parser cannot take the text either (a scope: it aborts).
/// With `drop_unreferenced`, CARTESIAN_POINT and DIRECTION entities that no "#n" in the text
/// refers to are left out (nothing can reach them, no transfer takes them as a root; a file
/// of millions of stray points then costs OpenCASCADE nothing): counted in
/// Part21Records::dropped_unreferenced.
[[nodiscard]] std::optional<Part21Records> parse_part21(const std::string& text, std::string& why,
                                                        bool* refused = nullptr,
                                                        bool drop_unreferenced = false);

/// Loads `records` into `model` as StepFile_Read does after its parse: StepData's reader data,
/// header and entity recognition, parameter loading (unresolved references become checks).
void load_part21(const Part21Records& records, const Handle(StepData_StepModel) & model,
                 const Handle(StepData_Protocol) & protocol);

/// STEP work library whose ReadFile parses with parse_part21 and falls back to OpenCASCADE's
/// reader for the files it declines; with `own_parser` false it always uses OpenCASCADE's.
/// Either way it refuses (status 1, a fail message) the files OpenCASCADE 7.6's parser
/// aborts on. Set it on a reader's work session before ReadFile.
class Part21Library : public StepSelect_WorkLibrary {
  public:
    /// With `text` (the whole file, outliving ReadFile) the file is parsed from it instead of
    /// being read again; OpenCASCADE's parser, where it is used, reads the file itself.
    /// `drop_unreferenced`: as parse_part21's (the model then differs from OpenCASCADE's by
    /// those entities only).
    explicit Part21Library(bool own_parser = true, const std::string* text = nullptr,
                           bool drop_unreferenced = false);
    Standard_Integer ReadFile(const Standard_CString name, Handle(Interface_InterfaceModel) & model,
                              const Handle(Interface_Protocol) & protocol) const override;

    /// Why the last ReadFile used OpenCASCADE's parser (empty: it did not).
    [[nodiscard]] std::string fallback_reason() const { return fallback_; }
    /// Why the last ReadFile refused the file (empty: it did not).
    [[nodiscard]] std::string refusal() const { return refusal_; }
    /// Entities the last ReadFile left out (drop_unreferenced).
    [[nodiscard]] size_t dropped() const { return dropped_; }

  private:
    bool own_parser_;
    const std::string* text_;
    bool drop_unreferenced_;
    mutable size_t dropped_ = 0;
    mutable std::string fallback_;
    mutable std::string refusal_;
};

}  // namespace cad2sg::detail
