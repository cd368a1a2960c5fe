#pragma once
/// Normal cones for cluster backface culling (Shirman & Abi-Ezzi 1993; thesis 2.2.3): a
/// cone holding every face normal of a mesh plus a sphere holding every face. When the eye
/// lies behind every face plane, GL face culling would discard every triangle, so the part
/// can be skipped without changing the image.
#include <glm/glm.hpp>

#include "cad2sg/graph/mesh.h"

namespace cad2sg::render {

/// In the mesh's own frame. Normals are the winding normals (counter-clockwise = front),
/// not the stored vertex normals: they are what GL face culling uses.
struct NormalCone {
    glm::dvec3 axis{0.0, 0.0, 1.0};
    double cos_half_angle = -1.0;  ///< every face normal n has dot(n, axis) >= this
    double sin_half_angle = 0.0;
    glm::dvec3 center{0.0};        ///< sphere holding every triangle
    double radius = 0.0;
    bool valid = false;            ///< false: no useful cone (half angle >= ~89 degrees, no faces)
};

/// Builds the cone of `indices[first, first+count)` of `m` (all of it by default).
/// Degenerate triangles are ignored (they draw nothing).
[[nodiscard]] NormalCone compute_normal_cone(const Mesh& m, uint32_t first = 0,
                                             uint32_t count = UINT32_MAX);

/// True only if `eye` (in the mesh frame) is strictly behind every face plane, with a margin
/// for float rounding in GL: then every triangle is back-facing. Invariant under affine
/// transforms, so the world eye is mapped into the mesh frame by the inverse world matrix.
[[nodiscard]] bool cone_backfacing(const NormalCone& c, const glm::dvec3& eye);

}  // namespace cad2sg::render
