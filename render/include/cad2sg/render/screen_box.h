#pragma once
/// Screen-space rectangles of world-space boxes (contribution culling here; the occupancy
/// map and the software depth buffer of thesis 5.2 / 5.3 later).
///
/// The box is clipped against the near plane in homogeneous clip space before any division,
/// so boxes that cross the near plane or surround the eye get the rectangle of their visible
/// part; nothing is ever divided by w <= 0. The result is the bounding rectangle of the
/// projection of the clipped box (a convex polytope: its vertices are the box corners in
/// front of the near plane and the crossings of its 12 edges with it), clamped to the viewport.
/// The side planes are not clipped: the rectangle is conservative (never too small).
#include <glm/glm.hpp>

#include <cstdint>

#include "cad2sg/graph/aabb.h"

namespace cad2sg::render {

struct ScreenBox {
    /// Window coordinates (GL convention: origin at the bottom-left, x right, y up, in pixels)
    /// of the projected rectangle, clamped to [0,width] x [0,height].
    glm::dvec2 min{0.0};
    glm::dvec2 max{0.0};
    /// Every pixel the rectangle touches: columns [x0, x1), rows [y0, y1).
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    /// Nearest window depth ([0,1], GL default depth range: 0 = near, the CPU convention of
    /// camera.h; a reverse-Z GL depth buffer holds 1 - this) of the clipped box; 0 when the box
    /// crosses the near plane.
    double min_depth = 1.0;
    /// False when the box lies wholly behind the near plane or outside the viewport.
    bool visible = false;
    /// True when part of the box lies behind the near plane (the eye may be inside it).
    bool crosses_near = false;

    [[nodiscard]] int width() const { return x1 - x0; }
    [[nodiscard]] int height() const { return y1 - y0; }
    /// Pixels touched: an upper bound of the pixels the box can cover.
    [[nodiscard]] int64_t pixel_count() const { return int64_t(width()) * int64_t(height()); }
    /// Area of the continuous rectangle in pixels.
    [[nodiscard]] double area() const { return (max.x - min.x) * (max.y - min.y); }
};

/// Projects `box` (world coordinates) with `clip_from_world` = projection * view into a
/// `width` x `height` viewport. An empty box gives an invisible ScreenBox.
[[nodiscard]] ScreenBox project_box(const Aabb& box, const glm::dmat4& clip_from_world, int width,
                                    int height);

}  // namespace cad2sg::render
