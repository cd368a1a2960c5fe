#pragma once
// Helpers shared by the rendering commands (bench, view, depth); defined in cmd_bench.cpp.
#include <glm/glm.hpp>

#include <optional>
#include <string>

#include "cad2sg/graph/animation.h"
#include "cad2sg/graph/scene.h"
#include "cad2sg/importers/importer.h"
#include "command.h"

namespace cad2sg::cli {

/// FILE is anything import_file reads, or "synthetic:NAME[:N]" (render/synthetic_scenes.h).
/// `file_animation` (if given) receives the animation the file itself carries (a glb's).
Scene load_render_scene(const std::string& file, ImportOptions& opt, CLI::App& cmd,
                        Animation* file_animation = nullptr);
/// The animation bench and view play: `explicit_file` (--animation) if given; else, unless
/// `no_animation`, the file's own (`file_animation`, a glb's), else the samples' sibling
/// <stem>.anim.json beside `file`. The file's own wins over a sibling: a glb's world frame
/// is Y-up, a sibling .anim.json's is its STEP file's. `source` names what was chosen.
/// Throws InputError for an unusable animation file.
std::optional<Animation> choose_animation(const std::string& file, const std::string& explicit_file,
                                          bool no_animation, Animation&& file_animation, const Scene& s,
                                          std::string& source);
/// "WxH" -> width, height. Throws UsageError.
void parse_size(const std::string& s, int& w, int& h);
/// "x", "y", "z" (or with a sign) -> axis. Throws UsageError.
glm::dvec3 parse_up(const std::string& s);
/// "auto" is the scene's own up axis (Z for STEP/IGES, Y for OBJ/glTF); else as parse_up.
glm::dvec3 resolve_up(const std::string& s, const Scene& scene);

}  // namespace cad2sg::cli
