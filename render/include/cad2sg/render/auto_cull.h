#pragma once
/// `--cull auto`'s decision rule (render/src/auto_cull.cpp; issue 15 "Pay only for what the
/// scene needs"): per frame, the plain traversal (immediate stages only, no test) or the
/// occlusion traversal (odt or f2b), chosen from the measured cost of the frames before, in the
/// spirit of the thesis's adaptive max_tests (6.4). Pure state, no GL: unit-tested alone.
///
/// The rule:
///  * the current side's cost = the median of its last 3 frames (one frame slowed by a shared
///    machine does not count);
///  * every interval() frames the other side runs once as a probe; its cost against the
///    current side's (adjacent frames, nearly the same view) gives the ratio
///    r = cost(occlusion) / cost(plain) of that probe; ratio() is their running mean (weight 1/2);
///  * the side changes when two probes in a row have r beyond the band: r < 1 - kHysteresis
///    to go to the occlusion side, r > 1 + kHysteresis to leave it (a probe beyond the band is
///    confirmed by a second probe on the next frame); inside the band the choice stays;
///  * the interval starts at kMinInterval, doubles up to kMaxInterval each time a probe
///    confirms the choice and drops back to kMinInterval when the choice changes (long
///    coherent stretches are probed rarely, as max_tests follows the last batch count);
///  * occlusion rate: an occlusion frame in which no test answered occluded and no avoidance
///    stage answered at all (an avoided test may have been an occluded one) paid for its tests
///    and gained nothing: the plain side is chosen at once (ratio() is raised to at least
///    1 + kHysteresis; the next probe measures again);
///  * the second frame is a probe, so that r is known early.
#include <cstdint>

namespace cad2sg::render {

class AutoCullPolicy {
public:
    enum Side : int { Plain = 0, Occlusion = 1 };
    static constexpr int kMinInterval = 4;       ///< frames between probes right after a change
    static constexpr int kMaxInterval = 32;      ///< ... after long confirmed stretches
    static constexpr double kHysteresis = 0.05;  ///< r must beat 1 by 5 % to change the side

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
    [[nodiscard]] double current_cost() const;  ///< -1 = not measured yet

    Side current_ = Plain;
    double recent_[3] = {0.0, 0.0, 0.0};  ///< the current side's last frames' costs, ms (ring)
    int recent_n_ = 0;                    ///< frames in recent_ (ring position = n % 3)
    bool confirm_ = false;                ///< the last probe was beyond the band: probe again
    double ratio_ = -1.0;
    int interval_ = kMinInterval;
    int since_probe_ = 0;
    int64_t frames_ = 0;
};

}  // namespace cad2sg::render
