#pragma once
/// Axis-aligned bounding boxes in double precision (CPU-side bounds are always double).
#include <glm/glm.hpp>

#include <limits>

namespace cad2sg {

/// An axis-aligned box; `empty()` while no point has been added (min > max).
struct Aabb {
    glm::dvec3 min{std::numeric_limits<double>::infinity()};
    glm::dvec3 max{-std::numeric_limits<double>::infinity()};

    [[nodiscard]] bool empty() const { return min.x > max.x || min.y > max.y || min.z > max.z; }
    void extend(const glm::dvec3& p) {
        min = glm::min(min, p);
        max = glm::max(max, p);
    }
    void extend(const Aabb& b) {
        if (b.empty()) return;
        min = glm::min(min, b.min);
        max = glm::max(max, b.max);
    }
    [[nodiscard]] glm::dvec3 center() const { return 0.5 * (min + max); }
    [[nodiscard]] glm::dvec3 size() const { return empty() ? glm::dvec3(0.0) : max - min; }
    [[nodiscard]] double diagonal() const { return glm::length(size()); }
    [[nodiscard]] double volume() const {
        const glm::dvec3 s = size();
        return s.x * s.y * s.z;
    }
    /// True if `b` lies inside this box, allowing a relative tolerance `rel` of this box's
    /// diagonal (float meshes transformed in double give last-bit differences).
    [[nodiscard]] bool contains(const Aabb& b, double rel = 1e-9) const;
    /// The box of this box's 8 corners transformed by `m` (an affine 4x4, column-major).
    [[nodiscard]] Aabb transformed(const glm::dmat4& m) const;
};

}  // namespace cad2sg
