#include "cad2sg/render/camera.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

namespace cad2sg::render {
namespace {

// An up vector not parallel to the view direction `f` (unit).
glm::dvec3 safe_up(const glm::dvec3& f, glm::dvec3 up) {
    if (glm::length(up) < 1e-300) up = {0.0, 1.0, 0.0};
    up = glm::normalize(up);
    if (std::abs(glm::dot(f, up)) > 0.999999) {
        up = std::abs(f.y) < 0.9 ? glm::dvec3(0.0, 1.0, 0.0) : glm::dvec3(0.0, 0.0, 1.0);
    }
    return up;
}

}  // namespace

glm::dmat4 view_rotation(const Camera& c) {
    glm::dvec3 f = c.target - c.eye;
    const double len = glm::length(f);
    f = len > 0.0 ? f / len : glm::dvec3(0.0, 0.0, -1.0);
    const glm::dvec3 s = glm::normalize(glm::cross(f, safe_up(f, c.up)));
    const glm::dvec3 u = glm::cross(s, f);
    glm::dmat4 m(1.0);
    m[0][0] = s.x; m[1][0] = s.y; m[2][0] = s.z;
    m[0][1] = u.x; m[1][1] = u.y; m[2][1] = u.z;
    m[0][2] = -f.x; m[1][2] = -f.y; m[2][2] = -f.z;
    return m;
}

glm::dmat4 view_matrix(const Camera& c) {
    return view_rotation(c) * glm::translate(glm::dmat4(1.0), -c.eye);
}

namespace {

// The near and far distances both projections use (defaults for unset planes).
void clip_range(const Camera& c, double& n, double& f) {
    n = c.near_clip > 0.0 ? c.near_clip : 0.01;
    f = c.far_clip > n ? c.far_clip : n * 1e4;
}

}  // namespace

glm::dmat4 projection_matrix(const Camera& c, double aspect) {
    double n = 0, f = 0;
    clip_range(c, n, f);
    return glm::perspective(glm::radians(c.fov_y_deg), aspect, n, f);
}

glm::dmat4 reversed_z_projection(const Camera& c, double aspect) {
    double n = 0, f = 0;
    clip_range(c, n, f);
    glm::dmat4 p = glm::perspective(glm::radians(c.fov_y_deg), aspect, n, f);  // x, y, w rows
    // Row z (column-major p[col][row]): z_clip = A z_e + B, A = n / (f - n), B = n f / (f - n).
    p[2][2] = n / (f - n);
    p[3][2] = n * f / (f - n);
    return p;
}

namespace {

// Far plane: twice the distance of the farthest corner of `scene`. Reverse-Z's depth
// 1 - d = A (z_e + f) / |z_e| is computed in float as A z_e + B: near the far plane the two
// terms cancel and the relative error grows as f / (f - |z_e|); with f at twice the scene's
// reach, every part keeps an error below 2^-23 of n / |z_e| (with x 1.01: 100 x worse).
double fit_far(const Camera& c, const Aabb& scene) {
    double far2 = 0.0;
    for (int k = 0; k < 8; ++k) {
        const glm::dvec3 p{(k & 1) ? scene.max.x : scene.min.x, (k & 2) ? scene.max.y : scene.min.y,
                           (k & 4) ? scene.max.z : scene.min.z};
        far2 = std::max(far2, glm::dot(p - c.eye, p - c.eye));
    }
    return std::max(std::sqrt(far2) * 2.0, 1e-6);
}

double box_distance(const glm::dvec3& eye, const Aabb& b) { return glm::length(glm::clamp(eye, b.min, b.max) - eye); }

}  // namespace

Camera with_clip_planes(Camera c, const Aabb& scene) {
    if (c.near_clip > 0.0 && c.far_clip > c.near_clip) return c;
    if (scene.empty()) {
        c.near_clip = 0.01;
        c.far_clip = 1000.0;
        return c;
    }
    c.far_clip = fit_far(c, scene);
    c.near_clip = std::max(box_distance(c.eye, scene) * 0.95, c.far_clip * kMinNearFarRatio);
    return c;
}

Camera with_clip_planes(Camera c, const Scene& s) {
    if (c.near_clip > 0.0 && c.far_clip > c.near_clip) return c;
    if (s.empty() || s.world_bounds[0].empty()) return with_clip_planes(c, Aabb{});
    c.far_clip = fit_far(c, s.world_bounds[0]);
    double nearest = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < s.node_count(); ++i) {
        if (s.mesh[i] < 0 || s.world_bounds[i].empty()) continue;
        nearest = std::min(nearest, box_distance(c.eye, s.world_bounds[i]));
    }
    if (!std::isfinite(nearest)) nearest = box_distance(c.eye, s.world_bounds[0]);
    c.near_clip = std::clamp(nearest * 0.95, c.far_clip * kMinNearFarRatio, c.far_clip * 0.5);
    return c;
}

}  // namespace cad2sg::render
