// What every OpenCASCADE-based import stage shares (STEP and IGES): the XCAF document, the
// capture of OpenCASCADE's messages, units and names, the worker count, the error a
// reader's failure becomes. No stage logic here; OpenCASCADE types never leave importers/src.
#pragma once

#include <fmt/format.h>

#include <Message_Gravity.hxx>
#include <Message_Printer.hxx>
#include <Standard_Failure.hxx>
#include <TDocStd_Document.hxx>
#include <mutex>
#include <string>
#include <vector>

#include "cad2sg/graph/errors.h"
#include "cad2sg/importers/importer.h"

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

/// A new, empty XCAF document (thread-safe), closed when this goes out of scope: the
/// application session keeps every document it made alive until it is closed (a batch
/// grew by 13 MB per trj4_pm2 file).
class XcafDocument {
  public:
    XcafDocument();
    ~XcafDocument();
    XcafDocument(const XcafDocument&) = delete;
    XcafDocument& operator=(const XcafDocument&) = delete;
    [[nodiscard]] const Handle(TDocStd_Document) & handle() const { return doc_; }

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

/// Worker threads for an import: ImportOptions::threads, all cores by default, 1 when not
/// parallel.
[[nodiscard]] unsigned import_threads(const ImportOptions& opt);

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
