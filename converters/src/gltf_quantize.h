// KHR_mesh_quantization for the glTF writer (private to converters): a mesh's positions as
// normalized SHORTs over its box (a uniform scale, so normals stay normals under the node
// transform that carries the dequantization) and its unit normals as normalized BYTEs, with
// the error that causes.
#pragma once

#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

#include "cad2sg/graph/mesh.h"

namespace cad2sg::detail {

struct QuantizedVertices {
    std::vector<int16_t> positions;  ///< 4 per vertex (x, y, z, padding): an 8-byte stride
    std::vector<int8_t> normals;     ///< 4 per vertex (x, y, z, padding)
    /// Translate to the box centre, then scale uniformly by the half extent: applied by the
    /// node that draws the mesh.
    glm::dmat4 dequant{1.0};
    double max_error = 0.0;       ///< largest position error, mesh units (metres)
    double max_normal_deg = 0.0;  ///< largest normal error, degrees
};

/// Quantizes `mesh`'s positions and `normals` (unit normals, one per vertex, or empty).
[[nodiscard]] QuantizedVertices quantize_vertices(const Mesh& mesh,
                                                  const std::vector<glm::vec3>& normals);

}  // namespace cad2sg::detail
