#pragma once
/// `--cull auto`'s decision rule (render/src/auto_cull.cpp; issue 15 "Pay only for what the
/// scene needs"): per frame, the plain traversal (immediate stages only, no test) or the
/// occlusion traversal (odt or f2b), chosen from the measured cost of the frames before, in the
/// spirit of the thesis's adaptive max_tests (6.4). Pure state, no GL: unit-tested alone.
///
/// The rule:
///  * the current side's cost estimate follows its own frames (running mean, weight 1/2);
///  * every interval() frames the other side runs once as a probe; its cost against the
///    current side's estimate (adjacent frames, nearly the same view) gives the ratio
///    R = cost(occlusion) / cost(plain), kept as a running mean (weight 1/2) over the probes;
///  * the occlusion side is chosen when R < 1 - kHysteresis, the plain side when
///    R > 1 + kHysteresis; in between the choice stays (noise does not flip it);
///  * the interval starts at kMinInterval, doubles up to kMaxInterval each time a probe
///    confirms the choice and drops back to kMinInterval when the choice changes (long
///    coherent stretches are probed rarely, as max_tests follows the last batch count);
///  * occlusion rate: an occlusion frame in which no test answered occluded and no avoidance
///    stage answered at all (an avoided test may have been an occluded one) paid for its tests and gained nothing: R is raised to 1 + kHysteresis, so the
///    plain side is chosen at once (the next probe measures R again);
///  * the second frame is a probe, so that R is known early.
#include <cstdint>

namespace cad2sg::render {

class AutoCullPolicy {
public:
    enum Side : int { Plain = 0, Occlusion = 1 };
    static constexpr int kMinInterval = 4;       ///< frames between probes right after a change
    static constexpr int kMaxInterval = 32;      ///< ... after long confirmed stretches
    static constexpr double kHysteresis = 0.03;  ///< R must beat 1 by 3 % to change the side

    struct Choice {
        Side side = Plain;
        bool probe = false;  ///< `side` runs once as a probe; current() is the other one
    };
    /// The side of the next frame. `can_occlude` false (no test): always Plain, no probe.
    [[nodiscard]] Choice next(bool can_occlude) const;
    /// The frame chosen by next() cost `cost_ms` (> 0); `found_nothing`: it ran the occlusion
    /// side, no test answered occluded and no avoidance stage answered.
    void learn(Choice c, double cost_ms, bool found_nothing);

    [[nodiscard]] Side current() const { return current_; }
    /// R = cost(occlusion) / cost(plain); -1 before the first probe.
    [[nodiscard]] double ratio() const { return ratio_; }
    [[nodiscard]] int interval() const { return interval_; }

private:
    Side current_ = Plain;
    double est_[2] = {-1.0, -1.0};  ///< cost estimate per side, ms (-1 = not measured)
    double ratio_ = -1.0;
    int interval_ = kMinInterval;
    int since_probe_ = 0;
    int64_t frames_ = 0;
};

}  // namespace cad2sg::render
