#pragma once
// The CLI's command registry. Each cmd_*.cpp registers one subcommand with a static
// `const bool registered = register_command(...)`; main() builds the CLI11 app from them.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <functional>
#include <string>

#include "cad2sg/graph/errors.h"
#include "cad2sg/graph/progress.h"
#include "cad2sg/graph/scene.h"

namespace cad2sg::cli {

/// Adds options to `cmd` and returns the function that runs the command (its exit code).
using CommandSetup = std::function<std::function<int()>(CLI::App& cmd)>;

struct CommandInfo {
    std::string name;
    std::string description;
    CommandSetup setup;
};

bool register_command(std::string name, std::string description, CommandSetup setup);
std::vector<CommandInfo>& commands();

/// The scene summary used by `info` and the main job (keys: nodes, parts, meshes,
/// triangles, max_depth, bounds{min,max}, ...): cad2sg::stats_json_text (importers/info.h).
nlohmann::json stats_json(const SceneStats& st);

/// A progress printer for stderr: prints only when stderr is a terminal and the work has
/// taken longer than a moment; thread-safe.
ProgressFn make_progress(bool enabled);

/// Batch workers: from now on make_progress returns `sink` (whatever `enabled` says), which
/// streams the stages to the batch's parent instead of drawing on a terminal.
void set_progress_sink(ProgressFn sink);

/// Writes `j` to `path` atomically (pretty-printed); "-" writes to stdout.
void write_json(const std::string& path, const nlohmann::json& j);

}  // namespace cad2sg::cli

namespace cad2sg {
/// The input was read but part of its geometry could not be tessellated (faces or whole parts
/// left without triangles, a mesher stopped at its deadline): writing the rest would silently
/// drop geometry. main() maps it to exit code 5; `--allow-partial` writes the rest instead.
/// A CLI policy (the importers report what they dropped and throw nothing), so it lives here.
class IncompleteGeometryError : public InputError {
public:
    using InputError::InputError;
};

struct ImportOptions;
struct ImportReport;
struct GltfWriteOptions;
struct GltfWriteReport;
}  // namespace cad2sg

namespace cad2sg::cli {
/// Adds the import options (--deflection, --angular, --relative, --strict, --obj-groups,
/// --threads) to a command. `opt` must outlive parsing. With `allow_partial`, also
/// --allow-partial (see require_complete).
void add_import_options(CLI::App& cmd, ImportOptions& opt, bool* allow_partial = nullptr);
/// Resolves option defaults after parsing (relative/absolute deflection).
void finish_import_options(ImportOptions& opt, const CLI::App& cmd);
/// Adds --draco and its quantization/speed options (main job and convert).
void add_draco_options(CLI::App& cmd, GltfWriteOptions& gltf, const std::string& draco_help);
/// What the import left out: "3 parts and 47 of 276 faces untessellated", or "" when every
/// face of every part has triangles. Read from the scene's notes (untriangulated_parts,
/// untriangulated_faces, tessellation_abandoned) and the report's face count.
std::string dropped_summary(const Scene& s, const ImportReport& r);
/// Honest defaults: throws IncompleteGeometryError (exit 5) naming `file` and what was dropped
/// unless `allow_partial` or nothing was dropped.
void require_complete(const std::string& file, const Scene& s, const ImportReport& r,
                      bool allow_partial);
/// "relative 0.001 of each part's box diagonal, angular 20 deg" or "absolute 0.05 mm, ...":
/// which tessellation mode a run used (the unit is the file's, known after reading).
std::string deflection_summary(const ImportOptions& opt, const ImportReport& r);
nlohmann::json deflection_json(const ImportOptions& opt);
/// Logs an import's warnings (grouped) at warning level.
void log_import_warnings(const ImportReport& r);
/// The lines log_import_warnings logs: the first 10 warnings and "... and N more".
std::vector<std::string> import_warning_lines(const ImportReport& r);
nlohmann::json import_report_json(const ImportReport& r);
/// "max X m, rms Y m from the B-rep (N points)" for --measure-deviation; "" if not measured.
std::string deviation_summary(const ImportReport& r);
/// "positions max X m, normals max Y deg" of a --quantize write.
std::string quantize_summary(const GltfWriteReport& w);
/// " (Draco)", " (quantized, strips)", ... for the output line; "" for plain lists.
std::string output_kind(const GltfWriteOptions& g);
/// Indices written per unique triangle (3 for lists); 0 with Draco.
double indices_per_triangle(const GltfWriteReport& w);
}  // namespace cad2sg::cli
