#pragma once
/// Area-weighted vertex normals: the one routine the readers that generate normals (glTF,
/// AP242 tessellated) and the renderer share. Each triangle adds its edges' cross product
/// (twice its area times its unit normal: Gouraud's average, weighted by area) to its three
/// corners, in triangle order; a vertex's normal is the direction of the sum. The crease-angle
/// variants (the OBJ reader's per-position clusters, converters' recompute_normals with angle
/// weights) split vertices where faces meet at an angle and are not this routine.
#include <glm/glm.hpp>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

namespace cad2sg {

/// Adds the area-weighted normal of every triangle (3 entries of `indices` each, each below
/// positions.size(); a trailing partial triangle is ignored) to `sums[corner]` for its three
/// corners, in the precision of `Vec` (glm::vec3 or glm::dvec3). `sums` has one entry per
/// position; it is not cleared first. Winding decides the direction (counter-clockwise seen
/// from the front gives the front normal).
template <class Vec>
void add_area_weighted_normals(std::span<const Vec> positions, std::span<const uint32_t> indices,
                               std::span<Vec> sums) {
    for (size_t t = 0; t + 2 < indices.size(); t += 3) {
        const uint32_t a = indices[t], b = indices[t + 1], c = indices[t + 2];
        const Vec n = glm::cross(positions[b] - positions[a], positions[c] - positions[a]);
        sums[a] += n;
        sums[b] += n;
        sums[c] += n;
    }
}

/// `n` scaled to unit length; +Z where it has no direction (zero, infinite or NaN length).
[[nodiscard]] inline glm::vec3 unit_normal_or_up(const glm::vec3& n) {
    const float l = glm::length(n);
    return l > 0.0f && std::isfinite(l) ? n / l : glm::vec3(0.0f, 0.0f, 1.0f);
}

}  // namespace cad2sg
