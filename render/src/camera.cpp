#include "cad2sg/render/camera.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>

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

glm::dmat4 projection_matrix(const Camera& c, double aspect) {
    const double n = c.near_clip > 0.0 ? c.near_clip : 0.01;
    const double f = c.far_clip > n ? c.far_clip : n * 1e4;
    return glm::perspective(glm::radians(c.fov_y_deg), aspect, n, f);
}

Camera with_clip_planes(Camera c, const Aabb& scene) {
    if (c.near_clip > 0.0 && c.far_clip > c.near_clip) return c;
    if (scene.empty()) {
        c.near_clip = 0.01;
        c.far_clip = 1000.0;
        return c;
    }
    double far2 = 0.0;
    for (int k = 0; k < 8; ++k) {
        const glm::dvec3 p{(k & 1) ? scene.max.x : scene.min.x, (k & 2) ? scene.max.y : scene.min.y,
                           (k & 4) ? scene.max.z : scene.min.z};
        far2 = std::max(far2, glm::dot(p - c.eye, p - c.eye));
    }
    const double far_d = std::max(std::sqrt(far2) * 1.01, 1e-6);
    const glm::dvec3 nearest = glm::clamp(c.eye, scene.min, scene.max);
    const double dist = glm::length(nearest - c.eye);
    c.far_clip = far_d;
    c.near_clip = std::max(dist * 0.95, far_d * 2e-4);
    return c;
}

}  // namespace cad2sg::render
