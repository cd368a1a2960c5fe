#pragma once
/// The view frustum as six world-space planes, and the box test with plane masks used by
/// hierarchical view-frustum culling (thesis 2.2.3; OpenSceneGraph's Polytope: a plane a
/// parent box is fully inside of is not tested again for its children).
#include <glm/glm.hpp>

#include <array>
#include <cstdint>

#include "cad2sg/graph/aabb.h"

namespace cad2sg::render {

/// n . x + d >= 0 on the inner side; |n| = 1.
struct Plane {
    glm::dvec3 n{0.0};
    double d = 0.0;
};

class Frustum {
public:
    static constexpr uint32_t kAllPlanes = 0x3f;
    enum Index { Left, Right, Bottom, Top, Near, Far };

    Frustum() = default;
    /// Extracts the planes of `clip_from_world` = projection * view (Gribb & Hartmann), so
    /// a point is inside exactly when GL would not clip it (up to rounding).
    explicit Frustum(const glm::dmat4& clip_from_world);

    /// Tests `box` against the planes in `mask` (bit i = plane i). Returns false when the box is
    /// wholly outside one of them (it can be culled). Otherwise clears in `mask` the planes the
    /// box is wholly inside of: the box's children need not test those again.
    /// A box is called outside only when it is outside by more than a margin of 1e-9 of its
    /// distance scale, so float rasterization can never draw a pixel of a culled box.
    [[nodiscard]] bool test(const Aabb& box, uint32_t& mask) const;

    [[nodiscard]] const std::array<Plane, 6>& planes() const { return planes_; }

private:
    std::array<Plane, 6> planes_{};
};

}  // namespace cad2sg::render
