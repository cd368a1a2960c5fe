#pragma once
/// Reads the `.anim.json` side file that `cad2sg samples f1anim` writes beside its STEP file
/// (docs/samples.md): per track a node path ("f1anim/car_1": names from below the scene's
/// root) and per frame the node's world matrix (column-major 4x4, metres) at `fps`.
///
/// The tracks become keyframed local TRS poses of the named nodes (local = inverse(parent's
/// world) * frame matrix, the parents being static), one key per frame at i / fps, linear
/// interpolation. Refused with an InputError naming the file and the track: not JSON, a
/// missing or non-numeric field, a unit other than "m", fps not in (0, 1000], a frame count
/// that disagrees with the matrices, non-finite numbers, a matrix with shear, a path that
/// names no node; and files over 256 MB or not regular files.
#include <filesystem>
#include <string_view>

#include "cad2sg/graph/animation.h"
#include "cad2sg/graph/scene.h"

namespace cad2sg {

[[nodiscard]] Animation load_animation_json(const std::filesystem::path& file, const Scene& scene);
/// The same from text in memory; `name` is used in messages.
[[nodiscard]] Animation parse_animation_json(std::string_view text, const Scene& scene,
                                             const std::string& name);
/// `<dir>/<stem>.anim.json` for a scene file, if it exists as a regular file; else empty.
[[nodiscard]] std::filesystem::path sibling_animation_file(const std::filesystem::path& scene_file);

}  // namespace cad2sg
