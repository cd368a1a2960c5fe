#pragma once
/// A perspective camera in world coordinates (double precision, metres).
#include <glm/glm.hpp>

#include "cad2sg/graph/aabb.h"
#include "cad2sg/graph/scene.h"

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
/// Depth conventions (issue 15, docs/hard-cases.md).
///  * CPU side (this function, FrameContext::projection / clip_from_world, Frustum, ScreenBox,
///    the software tests): the OpenGL default, clip z in [-w, w], window depth
///    d = 0 at the near plane, 1 at the far plane.
///  * GPU side (reversed_z_projection, SceneRenderer with depth_reversed()): reverse-Z, clip z
///    in [0, w] (glClipControl GL_ZERO_TO_ONE) with window depth 1 - d: 1 at the near plane,
///    0 at the far plane, into a 32-bit float depth buffer cleared to 0 with GL_GREATER.
///    x, y and w of both matrices are the same, so both rasterize and clip alike.
[[nodiscard]] glm::dmat4 projection_matrix(const Camera& c, double aspect);
/// The reverse-Z projection of `c` (same near/far as projection_matrix): clip z = n (f + z_e) /
/// (f - n), w = -z_e, so window depth = n (f - |z_e|) / ((f - n) |z_e|) = 1 - d. A float depth
/// buffer then keeps ~24 significant bits of n/|z_e| at every distance (Reed 2015, "Depth
/// precision visualized"; Lapidous & Jiao 1999), so a tiny near plane costs the far scene
/// nothing, where a 24-bit fixed-point buffer resolves only |z_e|^2 / (n 2^24) metres.
[[nodiscard]] glm::dmat4 reversed_z_projection(const Camera& c, double aspect);
/// The smallest near / far ratio with_clip_planes chooses (reverse-Z float depth keeps its
/// relative precision down to it; a 1 km scene keeps parts from about 1.5e-6 m).
inline constexpr double kMinNearFarRatio = 1e-9;
/// Sets near/far clip planes that hold `scene` when they are 0: far is twice the distance of
/// the farthest corner (camera.cpp says why), near is 0.95 x the distance to the box (eye outside), at least
/// far * kMinNearFarRatio.
[[nodiscard]] Camera with_clip_planes(Camera c, const Aabb& scene);
/// As above, but near is fitted to the nearest *part* (Geometry node with a mesh) of `s`:
/// 0.95 x the distance from the eye to the nearest part's world box, so a 1e-5 m part in front
/// of the eye inside a 1 km scene is drawn, and near stays as far out as the parts allow (the
/// CPU depth tests' fixed margins stay small against the depth differences they compare).
/// O(parts), no recursion. Far is fitted to s.world_bounds[0] as above.
[[nodiscard]] Camera with_clip_planes(Camera c, const Scene& s);

}  // namespace cad2sg::render
