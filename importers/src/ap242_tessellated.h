#pragma once
/// Private to importers/: a reader of our own for STEP AP242 tessellated geometry
/// (TRIANGULATED_FACE, COMPLEX_TRIANGULATED_FACE, TRIANGULATED_SURFACE_SET,
/// COMPLEX_TRIANGULATED_SURFACE_SET with their COORDINATES_LIST, grouped by TESSELLATED_SOLID /
/// TESSELLATED_SHELL), which OpenCASCADE 7.6's reader does not transfer. Plain C++: an
/// ISO 10303-21 DATA-section indexer plus a bounds-checked parameter cursor; no OpenCASCADE.
/// Whether a file holds tessellated geometry is a fact of the read stage (StepFile in
/// step_file.h); this reader takes the text from there (or from any caller's memory).
#include <cstdint>
#include <string>

#include "cad2sg/importers/importer.h"

namespace cad2sg::detail {

struct Ap242Tessellated {
    /// Reads the tessellated items of `text` (a whole STEP file, from memory: a StepFile's
    /// text, or a fuzzer's bytes; `name` names it in messages) into a Scene:
    /// * one Geometry node per TESSELLATED_SOLID / TESSELLATED_SHELL, one per representation
    ///   for faces listed directly in a (tessellated) shape representation, one for faces no
    ///   one groups; parts of a product (SHAPE_DEFINITION_REPRESENTATION -> ... -> PRODUCT)
    ///   sit under a Group node named after it; faces of TESSELLATED_GEOMETRIC_SETs (PMI
    ///   presentation) are skipped and counted in notes["tessellated_annotation_items"];
    /// * meshes in metres relative to their box centre (the centre in the node transform), one
    ///   vertex per face point (hard edges between faces), the file's normals where given,
    ///   else area-weighted ones; one Primitive per colour (STYLED_ITEM surface styles);
    /// * the length unit from the representation context (SI_UNIT prefix,
    ///   CONVERSION_BASED_UNIT); `fallback_unit_to_metre` where the file declares none.
    /// Fills `report` (unit, read/build seconds, counts "tessellated_faces",
    /// "tessellated_triangles", ...). Throws InputError naming the file and the entity #id on
    /// malformed text or references, NoGeometry-style InputError when no triangle results.
    [[nodiscard]] static Scene read(const std::string& name, const std::string& text,
                                    double fallback_unit_to_metre, ImportReport& report);

    /// Number of tessellated parts `read` would make (solids, shells, loose face groups),
    /// without building meshes: for files whose B-rep OpenCASCADE reads (those win). 0 when
    /// there is none or the text is unreadable (never throws InputError).
    [[nodiscard]] static int64_t count_items(const std::string& name, const std::string& text);
};

}  // namespace cad2sg::detail
