// glTF 2.0 animations (spec section 3.11 "Animations") from a cad2sg Animation.
//
// Layout: one glTF animation; per track and animated path one sampler and one channel (and one
// more channel per MSFT_lod copy of the node, sharing the sampler). Key times shared by several
// paths or tracks (a sampled animation: every path keyed at k / fps) are written once and
// shared as one input accessor. A path without keys whose rest value differs from the node's
// written TRS gets a one-key constant sampler, so that a glTF viewer shows the pose the
// Animation does (Animation::apply uses the track's rest value for such a path, glTF the
// node's own TRS).
#include "gltf_animation.h"

#include <fmt/format.h>

#include <cmath>
#include <glm/gtc/quaternion.hpp>
#include <limits>
#include <string>

#include "cad2sg/graph/errors.h"

namespace cad2sg::detail {
namespace {

enum class Path { Translation, Rotation, Scale };
constexpr const char* kPathName[] = {"translation", "rotation", "scale"};

/// The node's written TRS (glTF defaults for what is absent).
struct Trs {
    glm::dvec3 t{0.0};
    glm::dquat r{1.0, 0.0, 0.0, 0.0};
    glm::dvec3 s{1.0};
};
Trs written_trs(const tinygltf::Node& g) {
    Trs out;
    if (g.translation.size() == 3) out.t = {g.translation[0], g.translation[1], g.translation[2]};
    if (g.rotation.size() == 4) out.r = glm::dquat(g.rotation[3], g.rotation[0], g.rotation[1], g.rotation[2]);
    if (g.scale.size() == 3) out.s = {g.scale[0], g.scale[1], g.scale[2]};
    return out;
}

bool near(const glm::dvec4& a, const glm::dvec4& b) {
    const double tol = 1e-12 * std::max({1.0, glm::length(a), glm::length(b)});
    return glm::length(a - b) <= tol;
}

class AnimationWriter {
  public:
    AnimationWriter(tinygltf::Model& m, BufferWriter& buffer, const Scene& s, const AnimationTargets& t)
        : m_(m), buffer_(buffer), s_(s), targets_(t), root_rot_(glm::quat_cast(glm::dmat3(t.root_pre))) {}

    void write(const Animation& anim) {
        tinygltf::Animation ga;
        ga.name = anim.name.empty() ? std::string("animation") : anim.name;
        for (size_t ti = 0; ti < anim.tracks.size(); ++ti) add_track(anim.tracks[ti], ti, ga);
        if (ga.channels.empty()) return;  // glTF requires at least one channel
        tinygltf::Value::Object extras;
        if (anim.fps > 0.0) extras["fps"] = tinygltf::Value(anim.fps);
        if (anim.loop_period > 0.0) extras["loop_period"] = tinygltf::Value(anim.loop_period);
        if (!extras.empty()) ga.extras = tinygltf::Value(std::move(extras));
        m_.animations.push_back(std::move(ga));
    }

  private:
    [[noreturn]] void fail(size_t ti, const std::string& what) const {
        throw OutputError(fmt::format("animation track {}: {}", ti, what));
    }

    void add_track(const NodeTrack& tr, size_t ti, tinygltf::Animation& ga) {
        if (tr.node >= s_.node_count()) fail(ti, fmt::format("node {} does not exist ({} nodes)", tr.node, s_.node_count()));
        const tinygltf::Node& g = m_.nodes[tr.node];
        const std::string who = fmt::format("node {} ('{}')", tr.node, s_.name[tr.node]);
        // The spec forbids animating a node that carries a matrix.
        if (!g.matrix.empty()) fail(ti, who + " has a sheared transform (written as a matrix); glTF cannot animate it");
        if (targets_.rewritten && targets_.rewritten(tr.node))
            fail(ti, who + " draws a quantized mesh (KHR_mesh_quantization rewrites its transform); write without "
                           "--quantize");
        const Trs stat = written_trs(g);
        const bool root = tr.node == 0;
        // Rest values in the glTF frame (the root carries the up rotation in front).
        const glm::dvec3 rest_t = root ? glm::dvec3(targets_.root_pre * glm::dvec4(tr.translation, 1.0)) : tr.translation;
        const glm::dquat rest_r = root ? root_rot_ * tr.rotation : tr.rotation;
        const AnimationKeys* keys[3] = {&tr.translation_keys, &tr.rotation_keys, &tr.scale_keys};
        const glm::dvec4 rest[3] = {glm::dvec4(rest_t, 0.0), {rest_r.x, rest_r.y, rest_r.z, rest_r.w},
                                    glm::dvec4(tr.scale, 0.0)};
        const glm::dvec4 written[3] = {glm::dvec4(stat.t, 0.0), {stat.r.x, stat.r.y, stat.r.z, stat.r.w},
                                       glm::dvec4(stat.s, 0.0)};
        for (int p = 0; p < 3; ++p) {
            const Path path = Path(p);
            int sampler = -1;
            if (!keys[p]->empty()) {
                sampler = add_sampler(*keys[p], path, root, ti, ga);
            } else {
                // glTF keeps q and -q apart only by sign: compare both.
                const bool same = near(rest[p], written[p]) || (path == Path::Rotation && near(rest[p], -written[p]));
                if (same) continue;
                AnimationKeys k;
                k.times = {0.0};
                k.values = {rest[p]};
                sampler = add_sampler(k, path, false, ti, ga);  // already in the glTF frame
            }
            auto channel = [&](int node) {
                tinygltf::AnimationChannel c;
                c.sampler = sampler;
                c.target_node = node;
                c.target_path = kPathName[p];
                ga.channels.push_back(std::move(c));
            };
            channel(int(tr.node));
            if (tr.node < targets_.copies.size())
                for (int copy : targets_.copies[tr.node]) channel(copy);
        }
    }

    int add_sampler(const AnimationKeys& k, Path path, bool root, size_t ti, tinygltf::Animation& ga) {
        if (k.times.size() != k.values.size())
            fail(ti, fmt::format("{}: {} times but {} values", kPathName[int(path)], k.times.size(), k.values.size()));
        tinygltf::AnimationSampler smp;
        smp.input = input_accessor(k.times, ti);
        smp.output = output_accessor(k, path, root, ti);
        smp.interpolation = k.interpolation == Interpolation::Step ? "STEP" : "LINEAR";
        ga.samplers.push_back(std::move(smp));
        return int(ga.samplers.size() - 1);
    }

    /// Times as floats, strictly increasing (the spec's rule, checked again after rounding).
    int input_accessor(const std::vector<double>& times, size_t ti) {
        for (auto it = inputs_.rbegin(); it != inputs_.rend() && it - inputs_.rbegin() < 8; ++it)
            if (it->first == times) return it->second;
        std::vector<float> f(times.size());
        for (size_t i = 0; i < times.size(); ++i) {
            if (!std::isfinite(times[i]) || times[i] < 0.0)
                fail(ti, fmt::format("key {} has time {} (must be finite and >= 0)", i, times[i]));
            f[i] = float(times[i]);
            if (i > 0 && !(f[i] > f[i - 1]))
                fail(ti, fmt::format("key times {} and {} s are not increasing as floats", times[i - 1], times[i]));
        }
        const int view = buffer_.add_view(f.data(), f.size() * sizeof(float), 0);
        const int acc = add_accessor(m_, view, 0, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_SCALAR, f.size(),
                                     {double(f.front())}, {double(f.back())});
        inputs_.emplace_back(times, acc);
        return acc;
    }

    int output_accessor(const AnimationKeys& k, Path path, bool root, size_t ti) {
        const int comps = path == Path::Rotation ? 4 : 3;
        std::vector<float> f;
        f.reserve(k.values.size() * size_t(comps));
        for (size_t i = 0; i < k.values.size(); ++i) {
            glm::dvec4 v = k.values[i];
            if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z) || !std::isfinite(v.w))
                fail(ti, fmt::format("{} key {} is not finite", kPathName[int(path)], i));
            if (path == Path::Translation && root) v = glm::dvec4(glm::dvec3(targets_.root_pre * glm::dvec4(glm::dvec3(v), 1.0)), 0.0);
            if (path == Path::Rotation) {
                glm::dquat q(v.w, v.x, v.y, v.z);
                if (!(glm::length(q) > 0.0)) fail(ti, fmt::format("rotation key {} is a zero quaternion", i));
                q = glm::normalize(root ? root_rot_ * q : q);  // the validator wants unit length
                v = {q.x, q.y, q.z, q.w};
            }
            for (int c = 0; c < comps; ++c) f.push_back(float(v[c]));
        }
        const int view = buffer_.add_view(f.data(), f.size() * sizeof(float), 0);
        return add_accessor(m_, view, 0, TINYGLTF_COMPONENT_TYPE_FLOAT,
                            comps == 4 ? TINYGLTF_TYPE_VEC4 : TINYGLTF_TYPE_VEC3, k.values.size());
    }

    tinygltf::Model& m_;
    BufferWriter& buffer_;
    const Scene& s_;
    const AnimationTargets& targets_;
    glm::dquat root_rot_;
    std::vector<std::pair<std::vector<double>, int>> inputs_;  ///< times -> input accessor
};

}  // namespace

void add_animation(tinygltf::Model& m, BufferWriter& buffer, const Scene& s, const Animation& anim,
                   const AnimationTargets& targets) {
    if (anim.tracks.empty()) return;
    AnimationWriter(m, buffer, s, targets).write(anim);
}

}  // namespace cad2sg::detail
