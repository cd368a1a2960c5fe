#pragma once
// Helpers shared by the rendering commands (bench, view, depth); defined in cmd_bench.cpp.
#include <glm/glm.hpp>

#include <string>

#include "cad2sg/graph/scene.h"
#include "cad2sg/importers/importer.h"
#include "command.h"

namespace cad2sg::cli {

/// FILE is anything import_file reads, or "synthetic:NAME[:N]" (render/synthetic_scenes.h).
Scene load_render_scene(const std::string& file, ImportOptions& opt, CLI::App& cmd);
/// "WxH" -> width, height. Throws UsageError.
void parse_size(const std::string& s, int& w, int& h);
/// "x", "y", "z" (or with a sign) -> axis. Throws UsageError.
glm::dvec3 parse_up(const std::string& s);
/// "auto" is the scene's own up axis (Z for STEP/IGES, Y for OBJ/glTF); else as parse_up.
glm::dvec3 resolve_up(const std::string& s, const Scene& scene);

}  // namespace cad2sg::cli
