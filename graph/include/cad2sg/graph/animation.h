#pragma once
/// Node animation: per animated node, keyframed translation / rotation / scale of its local
/// frame (the glTF 2.0 animation model: one sampler per path, step or linear interpolation,
/// spherical-linear for rotations). Sampling writes the new local matrices through a
/// DirtyPathUpdater, so only the animated subtrees and their ancestors are recomputed.
///
/// Times are in seconds, strictly increasing and finite per key list; an animation loops over
/// [0, duration]. Before its first key a track holds its first value, after its last the last.
#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "cad2sg/graph/scene_update.h"

namespace cad2sg {

enum class Interpolation : uint8_t { Step, Linear };

/// Keys of one TRS path: `values` holds xyz (translation, scale) or xyzw (rotation quaternion).
struct AnimationKeys {
    std::vector<double> times;
    std::vector<glm::dvec4> values;
    Interpolation interpolation = Interpolation::Linear;
    [[nodiscard]] bool empty() const { return times.empty(); }
};

struct NodeTrack {
    uint32_t node = 0;
    /// The node's rest pose (used for paths without keys).
    glm::dvec3 translation{0.0};
    glm::dquat rotation{1.0, 0.0, 0.0, 0.0};
    glm::dvec3 scale{1.0};
    AnimationKeys translation_keys, rotation_keys, scale_keys;
};

struct Animation {
    std::string name;
    std::vector<NodeTrack> tracks;
    /// Frames per second of the source when it was sampled at fixed steps (0 = keyframed).
    double fps = 0.0;
    /// The time after which the animation repeats; 0 = duration(). A sampled animation of N
    /// frames repeats after N / fps (its last frame is followed by its first).
    double loop_period = 0.0;

    /// The last key time over all tracks (0 for an empty animation).
    [[nodiscard]] double duration() const;
    /// loop_period if set, else duration().
    [[nodiscard]] double period() const { return loop_period > 0.0 ? loop_period : duration(); }
    [[nodiscard]] bool empty() const { return tracks.empty(); }
    /// Checks node ids against `s`, times increasing and finite, values finite, key and value
    /// counts equal; returns one line per problem (empty = valid).
    [[nodiscard]] std::vector<std::string> validate(const Scene& s) const;
    /// Sets every track's local matrix at time `t` (seconds; wrapped into [0, period)).
    void apply(double t, DirtyPathUpdater& updater) const;
};

/// The local matrix T * R * S of a pose.
[[nodiscard]] glm::dmat4 compose_trs(const glm::dvec3& t, const glm::dquat& r, const glm::dvec3& s);
/// Splits an affine matrix without shear into T, R, S. Returns false (outputs unspecified) when
/// `m` is not such a matrix within `tolerance` (relative), e.g. it has shear or perspective.
[[nodiscard]] bool decompose_trs(const glm::dmat4& m, glm::dvec3& t, glm::dquat& r, glm::dvec3& s,
                                 double tolerance = 1e-9);

}  // namespace cad2sg
