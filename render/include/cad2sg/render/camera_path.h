#pragma once
/// Camera paths: keyframes interpolated with Catmull-Rom splines over the keyframe times
/// (eye and target), linear fov and normalized-lerp up; generators for the benchmark paths.
#include <filesystem>
#include <string>
#include <vector>

#include "cad2sg/graph/aabb.h"
#include "cad2sg/render/camera.h"

namespace cad2sg::render {

struct Keyframe {
    Camera camera;
    /// Seconds along the path; negative = not given (keyframes are then evenly spaced).
    double time = -1.0;
};

/// A path through keyframes. JSON form: a list of objects
/// `{"eye":[x,y,z], "target":[x,y,z], "up":[x,y,z], "fov_y":deg, "time":s}` (up, fov_y and
/// time optional), or an object `{"keyframes":[...]}`.
class CameraPath {
public:
    CameraPath() = default;
    explicit CameraPath(std::vector<Keyframe> keys);

    /// Camera at parameter u in [0,1] (clamped). Passes through every keyframe; C1 smooth.
    [[nodiscard]] Camera sample(double u) const;
    /// Camera of frame `frame` of `frames` (first and last keyframes are the ends).
    [[nodiscard]] Camera frame(int frame, int frames) const;
    [[nodiscard]] const std::vector<Keyframe>& keyframes() const { return keys_; }

    /// Parses the JSON form. Throws InputError naming `file` and the problem.
    [[nodiscard]] static CameraPath from_json(const std::string& text, const std::string& file = {});
    [[nodiscard]] static CameraPath load(const std::filesystem::path& file);
    [[nodiscard]] std::string to_json() const;

    /// Once around the scene at 1.2 bounding-sphere radii over the fov: everything stays in view.
    [[nodiscard]] static CameraPath orbit(const Aabb& bounds, const glm::dvec3& up);
    /// From outside the scene into its middle and through it: parts leave the frustum.
    [[nodiscard]] static CameraPath zoom(const Aabb& bounds, const glm::dvec3& up);
    /// Street level (2% of the height above the floor, at most 1.7 m) on a loop through the
    /// scene, looking ahead.
    [[nodiscard]] static CameraPath walk(const Aabb& bounds, const glm::dvec3& up);
    /// "orbit", "zoom", "walk" or a JSON file name. Throws UsageError / InputError.
    [[nodiscard]] static CameraPath from_spec(const std::string& spec, const Aabb& bounds,
                                              const glm::dvec3& up);

private:
    std::vector<Keyframe> keys_;
    std::vector<double> times_;  ///< strictly increasing parameter per key
};

/// A chase camera rigidly attached to a moving node (`bench --path follow`): `world` is the
/// node's world matrix this frame, `local_forward` the direction it moves in its own frame,
/// `center_local` its box centre in its own frame and `radius` its size (metres). The eye sits
/// 2.5 radii behind the centre along the forward direction (flattened against `up`) and 0.9
/// radii above it, looking one radius ahead: the node fills about a third of the view and what
/// it drives towards is in front of it (the thesis's F1 Animation, 6.5, follows its cars).
[[nodiscard]] Camera chase_camera(const glm::dmat4& world, const glm::dvec3& local_forward,
                                  const glm::dvec3& center_local, double radius, const glm::dvec3& up,
                                  double fov_y_deg = 50.0);

}  // namespace cad2sg::render
