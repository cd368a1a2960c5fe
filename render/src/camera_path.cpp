#include "cad2sg/render/camera_path.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "cad2sg/graph/errors.h"

namespace cad2sg::render {
namespace {

// Uniform Catmull-Rom between p1 and p2 with non-uniform knot spacing handled by scaling the
// tangents (the cardinal form with finite-difference tangents over the actual times).
glm::dvec3 hermite(const glm::dvec3& p0, const glm::dvec3& p1, const glm::dvec3& p2, const glm::dvec3& p3,
                   double t0, double t1, double t2, double t3, double s) {
    const double h = t2 - t1;
    const glm::dvec3 m1 = (t2 - t0) > 0 ? (p2 - p0) / (t2 - t0) * h : glm::dvec3(0.0);
    const glm::dvec3 m2 = (t3 - t1) > 0 ? (p3 - p1) / (t3 - t1) * h : glm::dvec3(0.0);
    const double s2 = s * s, s3 = s2 * s;
    return (2 * s3 - 3 * s2 + 1) * p1 + (s3 - 2 * s2 + s) * m1 + (-2 * s3 + 3 * s2) * p2 + (s3 - s2) * m2;
}

glm::dvec3 vec3_of(const nlohmann::json& j, const std::string& key, const std::string& file, size_t k) {
    const auto& v = j.at(key);
    if (!v.is_array() || v.size() != 3 || !v[0].is_number() || !v[1].is_number() || !v[2].is_number())
        throw InputError(file, fmt::format("keyframe {}: '{}' must be [x, y, z]", k, key));
    glm::dvec3 r{v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
    if (!std::isfinite(r.x) || !std::isfinite(r.y) || !std::isfinite(r.z))
        throw InputError(file, fmt::format("keyframe {}: '{}' is not finite", k, key));
    return r;
}

struct Frame {
    glm::dvec3 center, size, up, side, fwd;
    double radius;
};

// Scene frame: `up` normalized, two horizontal axes.
Frame scene_frame(const Aabb& b, glm::dvec3 up) {
    Frame f;
    Aabb bb = b;
    if (bb.empty()) {
        bb.extend(glm::dvec3(-1.0));
        bb.extend(glm::dvec3(1.0));
    }
    f.center = bb.center();
    f.size = bb.size();
    f.radius = std::max(0.5 * bb.diagonal(), 1e-6);
    f.up = glm::normalize(up);
    const glm::dvec3 ref = std::abs(f.up.z) < 0.9 ? glm::dvec3(0.0, 0.0, 1.0) : glm::dvec3(1.0, 0.0, 0.0);
    f.side = glm::normalize(glm::cross(f.up, ref));
    f.fwd = glm::cross(f.side, f.up);
    return f;
}

constexpr double kFov = 45.0;

}  // namespace

CameraPath::CameraPath(std::vector<Keyframe> keys) : keys_(std::move(keys)) {
    if (keys_.empty()) keys_.push_back({});
    const bool timed = std::all_of(keys_.begin(), keys_.end(), [](const Keyframe& k) { return k.time >= 0.0; });
    times_.resize(keys_.size());
    for (size_t k = 0; k < keys_.size(); ++k) {
        times_[k] = timed ? keys_[k].time : double(k);
        if (k > 0 && !(times_[k] > times_[k - 1])) times_[k] = times_[k - 1] + 1e-9;
    }
}

Camera CameraPath::sample(double u) const {
    const size_t n = keys_.size();
    if (n == 1) return keys_[0].camera;
    u = std::clamp(u, 0.0, 1.0);
    const double t = times_.front() + u * (times_.back() - times_.front());
    size_t i = std::upper_bound(times_.begin(), times_.end(), t) - times_.begin();
    i = std::clamp<size_t>(i, 1, n - 1) - 1;  // segment [i, i+1]
    const size_t i0 = i > 0 ? i - 1 : i, i3 = i + 2 < n ? i + 2 : i + 1;
    const double t1 = times_[i], t2 = times_[i + 1];
    // End segments: mirror the missing neighbour's time so tangents stay finite.
    const double t0 = i0 == i ? t1 - (t2 - t1) : times_[i0];
    const double t3 = i3 == i + 1 ? t2 + (t2 - t1) : times_[i3];
    const double s = std::clamp((t - t1) / (t2 - t1), 0.0, 1.0);
    const Camera& a = keys_[i].camera;
    const Camera& b = keys_[i + 1].camera;
    Camera c = a;
    c.eye = hermite(keys_[i0].camera.eye, a.eye, b.eye, keys_[i3].camera.eye, t0, t1, t2, t3, s);
    c.target = hermite(keys_[i0].camera.target, a.target, b.target, keys_[i3].camera.target, t0, t1, t2, t3, s);
    const glm::dvec3 up = (1.0 - s) * a.up + s * b.up;
    c.up = glm::length(up) > 1e-12 ? glm::normalize(up) : a.up;
    c.fov_y_deg = (1.0 - s) * a.fov_y_deg + s * b.fov_y_deg;
    c.near_clip = (a.near_clip > 0 && b.near_clip > 0) ? (1.0 - s) * a.near_clip + s * b.near_clip : 0.0;
    c.far_clip = (a.far_clip > 0 && b.far_clip > 0) ? (1.0 - s) * a.far_clip + s * b.far_clip : 0.0;
    return c;
}

Camera CameraPath::frame(int frame, int frames) const {
    return sample(frames > 1 ? double(frame) / double(frames - 1) : 0.0);
}

CameraPath CameraPath::from_json(const std::string& text, const std::string& file) {
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& e) {
        throw InputError(file, fmt::format("camera path is not valid JSON: {}", e.what()));
    }
    if (j.is_object() && j.contains("keyframes")) j = j["keyframes"];
    if (!j.is_array() || j.empty()) throw InputError(file, "camera path must be a non-empty list of keyframes");
    std::vector<Keyframe> keys;
    bool warned_far = false;
    for (size_t k = 0; k < j.size(); ++k) {
        const auto& o = j[k];
        if (!o.is_object() || !o.contains("eye") || !o.contains("target"))
            throw InputError(file, fmt::format("keyframe {}: needs 'eye' and 'target'", k));
        Keyframe kf;
        kf.camera.eye = vec3_of(o, "eye", file, k);
        kf.camera.target = vec3_of(o, "target", file, k);
        if (o.contains("up")) kf.camera.up = vec3_of(o, "up", file, k);
        if (o.contains("fov_y")) {
            if (!o["fov_y"].is_number()) throw InputError(file, fmt::format("keyframe {}: 'fov_y' must be a number", k));
            kf.camera.fov_y_deg = o["fov_y"].get<double>();
            if (!(kf.camera.fov_y_deg > 0.0 && kf.camera.fov_y_deg < 180.0))
                throw InputError(file, fmt::format("keyframe {}: 'fov_y' must be in (0, 180) degrees", k));
        }
        if (o.contains("time")) {
            if (!o["time"].is_number()) throw InputError(file, fmt::format("keyframe {}: 'time' must be a number", k));
            kf.time = o["time"].get<double>();
            if (kf.time < 0.0 || (!keys.empty() && keys.back().time >= 0.0 && kf.time <= keys.back().time))
                throw InputError(file, fmt::format("keyframe {}: times must be >= 0 and increasing", k));
        }
        if (glm::length(kf.camera.target - kf.camera.eye) <= 0.0)
            throw InputError(file, fmt::format("keyframe {}: eye and target coincide", k));
        // The GPU takes the view in 32-bit floats: beyond about 1e12 m nothing is resolved
        // (and past 3.4e38 the matrix is infinite): a blank image, said once.
        constexpr double kFarMetres = 1e12;
        const double far = std::max({std::abs(kf.camera.eye.x), std::abs(kf.camera.eye.y),
                                     std::abs(kf.camera.eye.z), std::abs(kf.camera.target.x),
                                     std::abs(kf.camera.target.y), std::abs(kf.camera.target.z)});
        if (far > kFarMetres && !warned_far) {
            spdlog::warn("{}: keyframe {}: camera {:.3g} m from the origin, beyond what 32-bit "
                         "floats on the GPU resolve: the image will be blank",
                         file, k, far);
            warned_far = true;
        }
        keys.push_back(kf);
    }
    return CameraPath(std::move(keys));
}

CameraPath CameraPath::load(const std::filesystem::path& file) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw InputError(file.string(), "cannot open camera path");
    std::stringstream ss;
    ss << in.rdbuf();
    return from_json(ss.str(), file.string());
}

std::string CameraPath::to_json() const {
    nlohmann::json j = nlohmann::json::array();
    for (const auto& k : keys_) {
        nlohmann::json o;
        const Camera& c = k.camera;
        o["eye"] = {c.eye.x, c.eye.y, c.eye.z};
        o["target"] = {c.target.x, c.target.y, c.target.z};
        o["up"] = {c.up.x, c.up.y, c.up.z};
        o["fov_y"] = c.fov_y_deg;
        if (k.time >= 0.0) o["time"] = k.time;
        j.push_back(o);
    }
    return j.dump(1);
}

CameraPath CameraPath::orbit(const Aabb& bounds, const glm::dvec3& up) {
    const Frame f = scene_frame(bounds, up);
    // Bounding sphere fits the vertical fov at distance r / sin(fov/2); 1.6x that for margin
    // (the horizontal fov is wider for aspect >= 1).
    const double dist = 1.2 * f.radius / std::sin(glm::radians(kFov * 0.5));
    std::vector<Keyframe> keys;
    const int n = 24;
    const double elev = glm::radians(25.0);
    for (int k = 0; k <= n; ++k) {
        const double a = 2.0 * std::numbers::pi * k / n;
        Keyframe kf;
        kf.camera.eye = f.center + dist * (std::cos(elev) * (std::cos(a) * f.fwd + std::sin(a) * f.side) +
                                           std::sin(elev) * f.up);
        kf.camera.target = f.center;
        kf.camera.up = f.up;
        kf.camera.fov_y_deg = kFov;
        keys.push_back(kf);
    }
    return CameraPath(std::move(keys));
}

CameraPath CameraPath::zoom(const Aabb& bounds, const glm::dvec3& up) {
    const Frame f = scene_frame(bounds, up);
    const double dist = 1.4 * f.radius / std::sin(glm::radians(kFov * 0.5));
    const glm::dvec3 dir = glm::normalize(0.8 * f.fwd + 0.35 * f.side + 0.45 * f.up);
    std::vector<Keyframe> keys;
    // From outside (everything in view) to just past the centre, looking at a point beyond it.
    const double stops[] = {1.0, 0.7, 0.45, 0.25, 0.1, 0.0, -0.1};
    for (double s : stops) {
        Keyframe kf;
        kf.camera.eye = f.center + dir * (dist * s);
        kf.camera.target = f.center - dir * f.radius * 0.5 + f.side * (0.05 * f.radius * (1.0 - s));
        kf.camera.up = f.up;
        kf.camera.fov_y_deg = kFov;
        keys.push_back(kf);
    }
    return CameraPath(std::move(keys));
}

CameraPath CameraPath::walk(const Aabb& bounds, const glm::dvec3& up) {
    const Frame f = scene_frame(bounds, up);
    const double height = std::abs(glm::dot(f.size, f.up));
    const double ex = std::abs(glm::dot(f.size, f.fwd)), ey = std::abs(glm::dot(f.size, f.side));
    const double eye_h = std::min(0.02 * height + 0.01 * std::min(ex, ey), 1.7);
    const glm::dvec3 floor_c = f.center - f.up * (0.5 * height) + f.up * eye_h;
    std::vector<Keyframe> keys;
    const int n = 16;
    for (int k = 0; k <= n; ++k) {
        const double a = 2.0 * std::numbers::pi * k / n;
        const double a2 = a + 0.25;
        // An ellipse at 30% of the extents, a little wobble so streets are crossed at angles.
        const auto at = [&](double t) {
            const double w = 1.0 + 0.15 * std::sin(3.0 * t);
            return floor_c + (0.3 * w * ex * std::cos(t)) * f.fwd + (0.3 * w * ey * std::sin(t)) * f.side;
        };
        Keyframe kf;
        kf.camera.eye = at(a);
        kf.camera.target = at(a2);
        kf.camera.up = f.up;
        kf.camera.fov_y_deg = 60.0;
        keys.push_back(kf);
    }
    return CameraPath(std::move(keys));
}

CameraPath CameraPath::from_spec(const std::string& spec, const Aabb& bounds, const glm::dvec3& up) {
    if (spec == "orbit") return orbit(bounds, up);
    if (spec == "zoom") return zoom(bounds, up);
    if (spec == "walk") return walk(bounds, up);
    if (spec.size() > 5 && spec.ends_with(".json")) return load(spec);
    throw UsageError(fmt::format("--path {}: expected orbit, zoom, walk or a .json keyframe file", spec));
}

Camera chase_camera(const glm::dmat4& world, const glm::dvec3& local_forward, const glm::dvec3& center_local,
                    double radius, const glm::dvec3& up, double fov_y_deg) {
    const glm::dvec3 u = glm::length(up) > 0.0 ? glm::normalize(up) : glm::dvec3(0.0, 1.0, 0.0);
    const glm::dvec3 c = glm::dvec3(world * glm::dvec4(center_local, 1.0));
    glm::dvec3 f = glm::dmat3(world) * local_forward;
    f -= glm::dot(f, u) * u;  // flattened: the camera does not pitch with the node
    if (!(glm::length(f) > 1e-12)) {  // moving straight along up (or no motion): any side
        f = std::abs(u.x) < 0.9 ? glm::cross(u, glm::dvec3(1.0, 0.0, 0.0)) : glm::cross(u, glm::dvec3(0.0, 0.0, 1.0));
    }
    f = glm::normalize(f);
    const double r = std::isfinite(radius) && radius > 0.0 ? radius : 1.0;
    Camera cam;
    cam.eye = c - 2.5 * r * f + 0.9 * r * u;
    cam.target = c + r * f;
    cam.up = u;
    cam.fov_y_deg = fov_y_deg;
    return cam;
}

}  // namespace cad2sg::render
