#pragma once
/// Draco encoding for KHR_draco_mesh_compression (private to converters; Draco types never
/// leave gltf_draco.cpp, STYLE.md rule 2): one primitive, and a whole mesh primitive by
/// primitive (the glTF writer encodes the meshes in parallel, then places the bytes).
#include <cstdint>
#include <glm/glm.hpp>
#include <span>
#include <vector>

#include "cad2sg/converters/gltf_writer.h"
#include "cad2sg/graph/aabb.h"
#include "cad2sg/graph/mesh.h"

namespace cad2sg::detail {

/// One primitive's vertices, compacted (only the vertices its triangles use) and its
/// indices into them. `normals`, `texcoords`, `colors` are empty or as long as `positions`.
/// Positions are in the mesh frame (metres).
struct DracoPrimitiveInput {
    std::span<const glm::vec3> positions;
    std::span<const glm::vec3> normals;
    std::span<const glm::vec2> texcoords;
    std::span<const glm::vec4> colors;
    std::span<const uint32_t> indices;  ///< 3 per triangle, each < positions.size()
};

/// The encoded bytes and the Draco attribute unique ids to name in the extension's
/// `attributes` (-1 where the attribute is absent).
struct DracoPrimitiveOutput {
    std::vector<unsigned char> bytes;
    int position_id = -1;
    int normal_id = -1;
    int texcoord_id = -1;
    int color_id = -1;
    /// Position error measured by decoding `bytes` again: for every original vertex, the
    /// distance to the nearest decoded vertex, and for every decoded vertex the distance to
    /// the nearest original (Draco reorders vertices, so there is no 1:1 correspondence; the
    /// two directions together are the vertex Hausdorff distance). In the mesh frame.
    double max_error = 0.0;
    /// What a decoder gets back (Draco may drop degenerate faces and reorders points).
    uint32_t decoded_points = 0;
    uint32_t decoded_faces = 0;
    std::vector<glm::vec3> decoded_positions;
    double sum_squared_error = 0.0;
    size_t error_samples = 0;
};

/// Encodes with draco::Encoder (edgebreaker, quantization bits and speed from `opt`).
/// Throws OutputError if Draco fails.
DracoPrimitiveOutput draco_encode_primitive(const DracoPrimitiveInput& in,
                                            const GltfWriteOptions& opt);

/// One primitive encoded by Draco, with its Scene material.
struct DracoEncoded {
    DracoPrimitiveOutput enc;
    int32_t material = 0;
};
struct DracoMesh {
    std::vector<DracoEncoded> prims;
    size_t repaired_normals = 0;
    bool has_n = false, has_t = false, has_c = false;
};

/// Draco: every primitive gets its own compacted vertex set, encoded on its own. Pure (no
/// model state), so the meshes are encoded in parallel before the model is built.
DracoMesh encode_draco_mesh(const Mesh& mesh, const GltfWriteOptions& opt);

}  // namespace cad2sg::detail
