#pragma once
/// glTF 2.0 output (.glb binary, or .gltf with an embedded buffer), optional Draco.
#include <filesystem>
#include <string>

#include "cad2sg/graph/animation.h"
#include "cad2sg/graph/scene.h"

namespace cad2sg {

struct GltfWriteOptions {
    bool draco = false;          ///< KHR_draco_mesh_compression (Blender/F3D on Debian cannot read it)
    int draco_speed = 3;         ///< Draco encoder speed 0 (best) .. 10 (fastest)
    int quant_position = 14;     ///< quantization bits
    int quant_normal = 10;
    int quant_texcoord = 12;
    int quant_color = 8;
    /// KHR_mesh_quantization (without Draco): positions as normalized 16-bit integers over
    /// each mesh's box (the dequantizing scale and offset go into the node transforms),
    /// normals as normalized 8-bit integers. Half the vertex bytes; three.js, Babylon.js and
    /// Blender read it. Ignored with `draco`.
    bool quantize = false;
    /// Triangle strips (glTF mode 5, core glTF) instead of lists where they are shorter:
    /// about half the index bytes on CAD tessellations (see triangle_strip). Ignored with
    /// `draco`, which codes the connectivity itself.
    bool strips = false;
    std::string generator = "cad2sg";
    /// A node animation of the scene (node ids are Scene ids), written as glTF animation 0:
    /// node TRS channels, LINEAR or STEP as its keys say, times in seconds, keys as floats
    /// (the spec's sampler types). Not owned; null = none. Throws OutputError where glTF
    /// cannot carry it (an animated node with shear, or with a quantized mesh).
    const Animation* animation = nullptr;
};

struct GltfWriteReport {
    size_t bytes = 0;            ///< size of the written file
    double seconds = 0.0;
    size_t gltf_meshes = 0;
    size_t gltf_nodes = 0;
    size_t accessors = 0;
    /// With Draco: distance of decoded vertex positions from the originals, in metres.
    double draco_max_error = 0.0;
    double draco_rms_error = 0.0;
    /// With `quantize`: the largest distance of a dequantized position from the original and
    /// the largest angle of a dequantized normal from the original (degrees).
    double quantize_max_error = 0.0;
    double quantize_max_normal_deg = 0.0;
    /// Without Draco: unique triangles written (shared meshes once) and the indices that
    /// draw them (3 per triangle as lists; fewer with `strips`).
    size_t triangles = 0;
    size_t indices = 0;
};

/// Writes `scene` to `out` (.glb or .gltf by extension) atomically: a temporary file is
/// renamed onto `out` only on success. One glTF mesh per unique Scene mesh (and material
/// override), shared by all nodes that instance it. Throws OutputError.
GltfWriteReport write_gltf(const Scene& scene, const std::filesystem::path& out,
                           const GltfWriteOptions& opt = {});

}  // namespace cad2sg
