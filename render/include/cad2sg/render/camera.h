#pragma once
/// A perspective camera in world coordinates (double precision, metres).
#include <glm/glm.hpp>

#include "cad2sg/graph/aabb.h"

namespace cad2sg::render {

/// `near_clip`/`far_clip` of 0 are chosen per frame from the scene bounds (fit_clip_planes).
struct Camera {
    glm::dvec3 eye{0.0, 0.0, 1.0};
    glm::dvec3 target{0.0};
    glm::dvec3 up{0.0, 1.0, 0.0};
    double fov_y_deg = 45.0;
    double near_clip = 0.0;
    double far_clip = 0.0;
};

/// World -> eye space (right-handed, looking down -z). Orthonormal; never degenerate: an
/// `up` parallel to the view direction is replaced by another axis.
[[nodiscard]] glm::dmat4 view_matrix(const Camera& c);
/// The rotation part of view_matrix only: world directions -> eye space. Camera-relative
/// rendering uses `view_rotation(c) * translate(world_point - c.eye)`, computed in double.
[[nodiscard]] glm::dmat4 view_rotation(const Camera& c);
/// OpenGL perspective projection (clip z in [-w, w]).
[[nodiscard]] glm::dmat4 projection_matrix(const Camera& c, double aspect);
/// Sets near/far clip planes that hold `scene` when they are 0: far reaches the farthest
/// corner, near is the distance to the box (eye outside) but at least far * 2e-4.
[[nodiscard]] Camera with_clip_planes(Camera c, const Aabb& scene);

}  // namespace cad2sg::render
