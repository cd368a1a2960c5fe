#pragma once
/// The summary documents of an imported file: what `cad2sg info FILE --json` prints, and its
/// parts that other commands embed. One implementation for the CLI and the Python module
/// (`Scene.stats()`), so both report the same keys and values. Returned as JSON text, so that
/// this header pulls no JSON library into its users.
#include <string>

#include "cad2sg/graph/scene.h"
#include "cad2sg/importers/importer.h"

namespace cad2sg {

/// An object with the figures of `compute_stats`: nodes, groups, transforms, parts, instances
/// (= parts), instanced_parts, meshes, shared_meshes, materials, triangles, unique_triangles,
/// vertices, primitives, max_depth, nodes_per_level (a list), bounds ({min, max} in metres, or
/// null for an empty scene).
[[nodiscard]] std::string stats_json_text(const SceneStats& stats);

/// The file's length unit in one spelling ("millimetre", "inch", ...) whatever the file wrote
/// ("MILLIMETRE", "mm", ".MILLI..METRE."): named from the scale to metres when it is a known
/// unit, else the declared text in lower case; "" when the file declares none.
[[nodiscard]] std::string unit_name(const ImportReport& report);

/// An object with an import's format, unit (`unit_name`), unit_declared (the file's own
/// text), unit_to_metre, warnings, counts, read_seconds, tessellate_seconds, and where
/// measured stage_seconds, deviation {max_m, rms_m, samples} and brep_bounds {min, max}.
[[nodiscard]] std::string import_report_json_text(const ImportReport& report);

/// The document of `cad2sg info FILE --json`: `stats_json_text(compute_stats(scene))` plus
/// file (as given), import (`import_report_json_text`), brep_bounds (when measured), skipped
/// (the scene's notes) and, with `validate`, valid and problems (`Scene::validate()`).
[[nodiscard]] std::string info_json_text(const Scene& scene, const ImportReport& report,
                                         const std::string& file, bool validate = false);

}  // namespace cad2sg
