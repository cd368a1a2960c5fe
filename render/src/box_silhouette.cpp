#include "box_silhouette.h"

#include <algorithm>
#include <cmath>

namespace cad2sg::render::detail {

namespace {

struct Face {
    int axis;    ///< 0 x, 1 y, 2 z
    int side;    ///< -1: the min face (outward normal -axis), +1: the max face
    int c[4];    ///< corners (bit 0 = x max, bit 1 = y max, bit 2 = z max), counter-clockwise
                 ///< seen from outside
};
constexpr Face kFaces[6] = {
    {0, -1, {0, 4, 6, 2}}, {0, +1, {1, 3, 7, 5}}, {1, -1, {0, 1, 5, 4}},
    {1, +1, {2, 6, 7, 3}}, {2, -1, {0, 2, 3, 1}}, {2, +1, {4, 5, 7, 6}},
};

double cross2(const glm::dvec2& o, const glm::dvec2& a, const glm::dvec2& b) {
    return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

}  // namespace

bool BoxSilhouette::has_area() const {
    if (hull_n < 3) return false;
    double a2 = 0.0;
    for (int i = 0; i < hull_n; ++i) {
        const glm::dvec2& p = hull[i];
        const glm::dvec2& q = hull[(i + 1) % hull_n];
        a2 += p.x * q.y - p.y * q.x;
    }
    return a2 > 2e-3;
}

bool BoxSilhouette::overlaps(double x0, double y0, double x1, double y1) const {
    if (hull_n < 3) return false;
    if (x1 < lo.x || x0 > hi.x || y1 < lo.y || y0 > hi.y) return false;
    for (int i = 0; i < hull_n; ++i) {
        const glm::dvec2& p = hull[i];
        const glm::dvec2& q = hull[(i + 1) % hull_n];
        const double nx = q.y - p.y, ny = p.x - q.x;  // outward (interior on the left)
        const double dmin = nx * (nx > 0 ? x0 : x1) + ny * (ny > 0 ? y0 : y1) - (nx * p.x + ny * p.y);
        if (dmin > 0.0) return false;
    }
    return true;
}

bool BoxSilhouette::band_extent(double y0, double y1, double& xmin, double& xmax) const {
    if (hull_n < 3 || y1 < lo.y || y0 > hi.y) return false;
    xmin = INFINITY;
    xmax = -INFINITY;
    for (int i = 0; i < hull_n; ++i) {
        const glm::dvec2& p = hull[i];
        const glm::dvec2& q = hull[(i + 1) % hull_n];
        // The part of edge p -> q inside the band: parameters [ta, tb] of p + t (q - p).
        double ta = 0.0, tb = 1.0;
        const double dy = q.y - p.y;
        if (dy == 0.0) {
            if (p.y < y0 || p.y > y1) continue;
        } else {
            double t0 = (y0 - p.y) / dy, t1 = (y1 - p.y) / dy;
            if (t0 > t1) std::swap(t0, t1);
            ta = std::max(ta, t0);
            tb = std::min(tb, t1);
            if (ta > tb) continue;
        }
        const double xa = p.x + ta * (q.x - p.x), xb = p.x + tb * (q.x - p.x);
        xmin = std::min({xmin, xa, xb});
        xmax = std::max({xmax, xa, xb});
    }
    return xmin <= xmax;
}

bool BoxSilhouette::contains(double x0, double y0, double x1, double y1) const {
    if (hull_n < 3) return false;
    for (int i = 0; i < hull_n; ++i) {
        const glm::dvec2& p = hull[i];
        const glm::dvec2& q = hull[(i + 1) % hull_n];
        const double nx = q.y - p.y, ny = p.x - q.x;
        const double dmax = nx * (nx > 0 ? x1 : x0) + ny * (ny > 0 ? y1 : y0) - (nx * p.x + ny * p.y);
        if (!(dmax < 0.0)) return false;
    }
    return true;
}

double BoxSilhouette::lower_bound(double x0, double y0, double x1, double y1) const {
    double lb = zmin;
    for (int k = 0; k < front_n; ++k) {
        const Plane& p = front[k];
        lb = std::max(lb, p.c + p.a * (p.a > 0 ? x0 : x1) + p.b * (p.b > 0 ? y0 : y1));
    }
    return lb;
}

double BoxSilhouette::upper_bound(double x0, double y0, double x1, double y1) const {
    if (!all_front_faces || front_n == 0) return zmax;
    double ub = -INFINITY;
    const double xs[2] = {x0, x1}, ys[2] = {y0, y1};
    for (double x : xs)
        for (double y : ys) {
            double f = -INFINITY;
            for (int k = 0; k < front_n; ++k) f = std::max(f, front[k].at(x, y));
            ub = std::max(ub, f);
        }
    return std::min(ub, zmax);
}

BoxSilhouette make_box_silhouette(const Aabb& box, const glm::dmat4& clip_from_world, int width,
                                  int height) {
    BoxSilhouette s;
    if (box.empty() || width <= 0 || height <= 0) return s;
    // The eye in homogeneous world coordinates: the point that the x, y and w rows of a
    // perspective clip_from_world send to 0.
    const glm::dvec4 eye = glm::inverse(clip_from_world) * glm::dvec4(0, 0, 1, 0);
    if (!(std::abs(eye.w) > 1e-300) || !std::isfinite(eye.w)) return s;
    const double W = width, H = height;
    s.zmin = INFINITY;
    s.zmax = -INFINITY;
    for (int k = 0; k < 8; ++k) {
        const glm::dvec4 p{(k & 1) ? box.max.x : box.min.x, (k & 2) ? box.max.y : box.min.y,
                           (k & 4) ? box.max.z : box.min.z, 1.0};
        const glm::dvec4 c = clip_from_world * p;
        if (!(c.w > 0.0) || !(c.z + c.w > 0.0)) return s;  // at or behind the near plane
        s.corner[k] = {(c.x / c.w * 0.5 + 0.5) * W, (c.y / c.w * 0.5 + 0.5) * H,
                       c.z / c.w * 0.5 + 0.5};
        s.zmin = std::min(s.zmin, s.corner[k].z);
        s.zmax = std::max(s.zmax, s.corner[k].z);
    }
    // Convex hull (Andrew's monotone chain), counter-clockwise, collinear points dropped.
    glm::dvec2 pts[8];
    for (int k = 0; k < 8; ++k) pts[k] = glm::dvec2(s.corner[k]);
    std::sort(pts, pts + 8, [](const glm::dvec2& a, const glm::dvec2& b) {
        return a.x < b.x || (a.x == b.x && a.y < b.y);
    });
    glm::dvec2 h[16];
    int n = 0;
    for (int i = 0; i < 8; ++i) {
        while (n >= 2 && cross2(h[n - 2], h[n - 1], pts[i]) <= 0.0) --n;
        h[n++] = pts[i];
    }
    for (int i = 6, lower = n + 1; i >= 0; --i) {
        while (n >= lower && cross2(h[n - 2], h[n - 1], pts[i]) <= 0.0) --n;
        h[n++] = pts[i];
    }
    s.hull_n = std::max(0, n - 1);  // the last point repeats the first
    for (int i = 0; i < s.hull_n; ++i) s.hull[i] = h[i];
    s.lo = pts[0];
    s.hi = pts[0];
    for (const auto& p : pts) s.lo = glm::min(s.lo, p), s.hi = glm::max(s.hi, p);

    // Front faces: the eye strictly on the outward side of the face's plane.
    s.all_front_faces = true;
    const double bound[2][3] = {{box.min.x, box.min.y, box.min.z}, {box.max.x, box.max.y, box.max.z}};
    const double wsign = eye.w > 0 ? 1.0 : -1.0;
    for (const Face& f : kFaces) {
        const double b = bound[f.side > 0][f.axis];
        if (!(f.side * (eye[f.axis] - b * eye.w) * wsign > 0.0)) continue;
        // The plane through the face's window-space corners, from its better-conditioned half.
        const glm::dvec3 &p0 = s.corner[f.c[0]], &p1 = s.corner[f.c[1]], &p2 = s.corner[f.c[2]],
                         &p3 = s.corner[f.c[3]];
        glm::dvec3 nrm = glm::cross(p1 - p0, p2 - p0);
        const glm::dvec3 n2 = glm::cross(p2 - p0, p3 - p0);
        if (std::abs(n2.z) > std::abs(nrm.z)) nrm = n2;
        if (!(std::abs(nrm.z) > 2e-3) || s.front_n == 3) {  // seen edge-on: no usable plane
            s.all_front_faces = false;
            continue;
        }
        BoxSilhouette::Plane& pl = s.front[s.front_n++];
        pl.a = -nrm.x / nrm.z;
        pl.b = -nrm.y / nrm.z;
        pl.c = p0.z - pl.a * p0.x - pl.b * p0.y;
    }
    s.valid = true;
    return s;
}

}  // namespace cad2sg::render::detail
