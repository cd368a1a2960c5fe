#pragma once
/// The exact screen footprint of a world box wholly in front of the near plane, for the
/// software occlusion tests (software depth buffer, thesis 5.3; depth read-back, thesis 4.2).
///
/// A perspective projection maps the box to a convex polyhedron in window space (x, y in
/// pixels, z = window depth in [0,1] for the GL default depth range, 0 = near: the CPU convention
/// of camera.h, whatever the GL's depth buffer stores). Its silhouette is the
/// convex hull of the 8 projected corners; over the silhouette, the depth of the box's front
/// surface is front(x, y) = max over the front-facing faces k of plane_k(x, y), an affine
/// function each (window z is affine over the window image of a plane): a ray along window z
/// enters the box where it has crossed every front face's plane (the slab argument). Hence
///  * a lower bound of front() over a region is max_k min_region plane_k (computed at the
///    region's corners), valid with any subset of the front faces;
///  * an upper bound over a convex region inside the silhouette is the maximum of front() at
///    the region's corners (front() is convex), valid only with *all* front faces.
/// Faces are classified front / back from the eye's position in world space (exact sign in
/// double), not from their projected winding, which is unstable for faces seen edge-on.
#include <glm/glm.hpp>

#include "cad2sg/graph/aabb.h"

namespace cad2sg::render::detail {

struct BoxSilhouette {
    /// False when the box is empty, touches or crosses the near plane, or the projection is
    /// not a perspective one: callers must then answer conservatively.
    bool valid = false;
    glm::dvec3 corner[8]{};  ///< window x, y (pixels), window depth z (unclamped)
    glm::dvec2 hull[8]{};    ///< convex hull of the corners' x, y, counter-clockwise
    int hull_n = 0;
    /// Front-facing face planes z = a x + b y + c, window coordinates.
    struct Plane {
        double a, b, c;
        [[nodiscard]] double at(double x, double y) const { return a * x + b * y + c; }
    };
    Plane front[3]{};
    int front_n = 0;
    /// True when every front-facing face has a plane in `front` (none skipped as edge-on in
    /// window space): only then may upper_bound() go below zmax.
    bool all_front_faces = false;
    double zmin = 1.0, zmax = 1.0;  ///< extreme corner depths
    glm::dvec2 lo{0.0}, hi{0.0};    ///< bounding rectangle of the hull

    /// The hull has a positive area (at least a thousandth of a square pixel).
    [[nodiscard]] bool has_area() const;
    /// True when the rectangle [x0,x1] x [y0,y1] and the hull intersect (touching counts):
    /// separating-axis test on the hull's edge normals and the rectangle's axes.
    [[nodiscard]] bool overlaps(double x0, double y0, double x1, double y1) const;
    /// The x extent [xmin, xmax] of the hull's part inside the band y0 <= y <= y1; false when
    /// the band misses the hull. A rectangle [x0,x1] x [y0,y1] overlaps the hull exactly when
    /// [x0,x1] overlaps [xmin, xmax] (the hull is convex).
    [[nodiscard]] bool band_extent(double y0, double y1, double& xmin, double& xmax) const;
    /// True when the rectangle lies in the hull's interior (all four corners strictly inside).
    [[nodiscard]] bool contains(double x0, double y0, double x1, double y1) const;
    /// A lower bound of the front depth anywhere in the rectangle's part of the silhouette.
    [[nodiscard]] double lower_bound(double x0, double y0, double x1, double y1) const;
    /// An upper bound of the front depth over a rectangle that contains() says is inside.
    [[nodiscard]] double upper_bound(double x0, double y0, double x1, double y1) const;
};

/// Projects `box` with `clip_from_world` into a `width` x `height` window.
[[nodiscard]] BoxSilhouette make_box_silhouette(const Aabb& box, const glm::dmat4& clip_from_world,
                                                int width, int height);

}  // namespace cad2sg::render::detail
