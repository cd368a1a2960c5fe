#include "cad2sg/graph/animation.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace cad2sg {
namespace {

/// The value of `k` at time `t` (k not empty).
glm::dvec4 sample(const AnimationKeys& k, double t, bool is_rotation) {
    const auto& ts = k.times;
    if (t <= ts.front()) return k.values.front();
    if (t >= ts.back()) return k.values.back();
    const size_t hi = size_t(std::upper_bound(ts.begin(), ts.end(), t) - ts.begin());
    const size_t lo = hi - 1;
    if (k.interpolation == Interpolation::Step) return k.values[lo];
    const double u = (t - ts[lo]) / (ts[hi] - ts[lo]);
    const glm::dvec4 a = k.values[lo], b = k.values[hi];
    if (!is_rotation) return a + (b - a) * u;
    const glm::dquat qa(a.w, a.x, a.y, a.z), qb(b.w, b.x, b.y, b.z);
    const glm::dquat q = glm::slerp(qa, qb, u);  // takes the short way
    return {q.x, q.y, q.z, q.w};
}

bool finite(const glm::dvec4& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) && std::isfinite(v.w);
}

void check_keys(const AnimationKeys& k, const std::string& what, std::vector<std::string>& out) {
    if (k.times.size() != k.values.size()) {
        out.push_back(fmt::format("{}: {} times but {} values", what, k.times.size(), k.values.size()));
        return;
    }
    for (size_t i = 0; i < k.times.size(); ++i) {
        if (!std::isfinite(k.times[i]) || k.times[i] < 0.0)
            out.push_back(fmt::format("{}: key {} has time {} (must be finite and >= 0)", what, i, k.times[i]));
        else if (i > 0 && !(k.times[i] > k.times[i - 1]))
            out.push_back(fmt::format("{}: key times are not increasing at key {}", what, i));
        if (!finite(k.values[i])) out.push_back(fmt::format("{}: key {} is not a finite value", what, i));
        if (out.size() > 20) return;
    }
}

}  // namespace

glm::dmat4 compose_trs(const glm::dvec3& t, const glm::dquat& r, const glm::dvec3& s) {
    glm::dmat4 m = glm::mat4_cast(glm::normalize(r));
    m[0] *= s.x;
    m[1] *= s.y;
    m[2] *= s.z;
    m[3] = glm::dvec4(t, 1.0);
    return m;
}

bool decompose_trs(const glm::dmat4& m, glm::dvec3& t, glm::dquat& r, glm::dvec3& s, double tolerance) {
    if (std::abs(m[0][3]) > tolerance || std::abs(m[1][3]) > tolerance || std::abs(m[2][3]) > tolerance ||
        std::abs(m[3][3] - 1.0) > tolerance)
        return false;
    t = glm::dvec3(m[3]);
    glm::dmat3 a(m);
    s = {glm::length(a[0]), glm::length(a[1]), glm::length(a[2])};
    if (!(s.x > 0.0 && s.y > 0.0 && s.z > 0.0)) return false;
    if (glm::determinant(a) < 0.0) s.x = -s.x;  // a mirror: carried by one negative scale
    const glm::dmat3 rot(a[0] / s.x, a[1] / s.y, a[2] / s.z);
    r = glm::normalize(glm::quat_cast(rot));
    // Accept only what recomposes to the input (no shear).
    const glm::dmat4 back = compose_trs(t, r, s);
    const double scale = std::max({1.0, std::abs(s.x), std::abs(s.y), std::abs(s.z), glm::length(t)});
    for (int c = 0; c < 4; ++c)
        for (int k = 0; k < 4; ++k)
            if (std::abs(back[c][k] - m[c][k]) > tolerance * scale) return false;
    return true;
}

double Animation::duration() const {
    double d = 0.0;
    for (const auto& tr : tracks)
        for (const AnimationKeys* k : {&tr.translation_keys, &tr.rotation_keys, &tr.scale_keys})
            if (!k->empty()) d = std::max(d, k->times.back());
    return d;
}

std::vector<std::string> Animation::validate(const Scene& s) const {
    std::vector<std::string> out;
    for (size_t i = 0; i < tracks.size() && out.size() <= 20; ++i) {
        const NodeTrack& tr = tracks[i];
        const std::string what = fmt::format("animation '{}' track {}", name, i);
        if (tr.node >= s.node_count()) {
            out.push_back(fmt::format("{}: node {} out of range ({} nodes)", what, tr.node, s.node_count()));
            continue;
        }
        check_keys(tr.translation_keys, what + " translation", out);
        check_keys(tr.rotation_keys, what + " rotation", out);
        check_keys(tr.scale_keys, what + " scale", out);
    }
    return out;
}

void Animation::apply(double t, DirtyPathUpdater& updater) const {
    if (tracks.empty()) return;
    const double d = period();
    if (d > 0.0 && std::isfinite(t)) {
        t = std::fmod(t, d);
        if (t < 0.0) t += d;
    } else {
        t = 0.0;
    }
    for (const NodeTrack& tr : tracks) {
        glm::dvec3 tt = tr.translation, ss = tr.scale;
        glm::dquat rr = tr.rotation;
        if (!tr.translation_keys.empty()) tt = glm::dvec3(sample(tr.translation_keys, t, false));
        if (!tr.scale_keys.empty()) ss = glm::dvec3(sample(tr.scale_keys, t, false));
        if (!tr.rotation_keys.empty()) {
            const glm::dvec4 q = sample(tr.rotation_keys, t, true);
            rr = glm::dquat(q.w, q.x, q.y, q.z);
        }
        updater.set_local(tr.node, compose_trs(tt, rr, ss));
    }
}

}  // namespace cad2sg
