// glTF animations from a cad2sg Animation (private to converters; gltf_writer.cpp calls it).
#pragma once

#include <tiny_gltf.h>

#include <functional>
#include <glm/glm.hpp>
#include <vector>

#include "cad2sg/graph/animation.h"
#include "cad2sg/graph/scene.h"
#include "gltf_buffers.h"

namespace cad2sg::detail {

/// How the writer laid the Scene out, as far as the animation needs it.
struct AnimationTargets {
    /// The rotation the writer puts in front of node 0's transform (Z-up to Y-up); a track of
    /// node 0 gets it too, so the animated root stays upright.
    glm::dmat4 root_pre{1.0};
    /// Per Scene node: the extra glTF nodes that copy its transform (MSFT_lod alternates);
    /// they get the node's channels as well. May be empty (no alternates anywhere).
    std::vector<std::vector<int>> copies;
    /// True for a node whose written transform is not its Scene `local` (e.g. it carries a
    /// KHR_mesh_quantization dequantization); animating it is refused.
    std::function<bool(uint32_t)> rewritten;
};

/// Appends `anim` to `m` as one glTF animation (the glTF 2.0 node-TRS model, which is the
/// Animation model: one sampler per path, LINEAR or STEP, rotations as unit quaternions
/// x, y, z, w, times in seconds). glTF node i must be Scene node i (gltf_writer.cpp's layout).
/// Key times and values become floats, as the spec requires of sampler accessors; the
/// animation's `fps` and `loop_period` go to the animation's `extras` (cad2sg's reader uses
/// them to restore exact times k / fps and the loop). Throws OutputError for what glTF
/// cannot hold: a track on a node written as a matrix (shear) or rewritten, times that are
/// not strictly increasing once rounded to float, non-finite keys.
void add_animation(tinygltf::Model& m, BufferWriter& buffer, const Scene& s, const Animation& anim,
                   const AnimationTargets& targets);

}  // namespace cad2sg::detail
