#pragma once
/// `--cull auto`'s decision rule (render/src/auto_cull.cpp; issue 15 "Pay only for what the
/// scene needs"): per frame one of up to four sides, chosen from the measured cost of the
/// frames before, in the spirit of the thesis's adaptive max_tests (6.4):
///   Plain     - the pre-order traversal with the immediate stages only (vfc), no test;
///   Occlusion - the occlusion-driven traversal (thesis ch. 6, odt; or front-to-back, `auto:f2b`);
///   Hiz       - two-phase Hi-Z (hiz.cpp; dropped with `auto:nohiz`);
///   Chc       - CHC++ (chc.cpp, Mattausch et al. 2008; dropped with `auto:nohiz` and `auto:nochc`).
/// Pure state, no GL: unit-tested alone.
///
/// The rule:
///  * the current side's cost = the median of its last 3 frames (one frame slowed by a shared
///    machine does not count); the very first frame (one-time costs) is not measured, and no
///    side is probed while the current side has no measured frame;
///  * each other side k is probed when interval(k) frames have passed since its last probe; of
///    several due, the one probed longest ago; a side never probed is due at once (frames 2-7
///    probe odt, hiz and chc++). Its r(k) = cost(probe frame) / cost(current) (adjacent frames,
///    nearly the same view);
///  * a probe is up to two frames in a row. The first frame pays the switch-in: one-time costs
///    of a side never run before (measured on bigcity's walk: Hi-Z's first frame 22 ms, its
///    frames in a fixed run 8-10 ms: the first depth read-back of the context, the first
///    allocations) and, for the sides with kept state (Hi-Z, CHC++), a state resumed from
///    another side's set. So the first frame only rejects k when it found nothing occluded or
///    (k ran before) r >= kRecheck (Hi-Z, CHC++) or r >= 1 - kHysteresis (plain, odt: no
///    switch-in, two frames in a row below the band against noise); otherwise k runs a second
///    frame, whose r decides: the side changes to k when r < 1 - kHysteresis (for Hi-Z and
///    CHC++: the smaller r of the two frames, as a shared machine only adds time to a frame);
///    inside the band the choice stays; a rejected k's interval bound below uses the smaller r
///    of its two frames. (The former rule, two probe frames in a row below the
///    band, rejected on the first frame: one cold Hi-Z frame at r = 1.85 kept auto on odt
///    for 18 frames of bigcity's walk, 2.2x Hi-Z's frame time.) Only a first frame ever with
///    r >= kColdReject rejects a side never run (next probe kMaxInterval frames later);
///  * interval(k) starts at kMinInterval, doubles up to kMaxInterval each time a probe of k
///    confirms the choice, and is at least (r(k) - 1) / kProbeBudget (at most kMaxCostlyInterval):
///    probing a side r times as expensive adds about kProbeBudget to the mean frame time, or
///    (r - 1) / kMaxCostlyInterval beyond that (picker: vfc is 38x odt, probed every 128
///    frames instead of 32: +29 % on the mean, none on the median); when the choice changes,
///    every other side's r is carried over to the new side (r * cost(old) / cost(new)) and it
///    is next probed after the interval that asks for, at least kMinInterval frames later (long
///    coherent stretches are probed rarely, as max_tests follows the last batch count); until
///    the plain side has run after the first kTrustAfter frames (the run's first frames are
///    slow for every side, and only plain runs there), its next probe is at most
///    2 kMinInterval frames away, unless its r >= kSlowStart;
///  * occlusion rate: a frame of the current non-plain side in which no test answered occluded
///    and no avoidance stage answered (an avoided test may have been an occluded one) paid for
///    its tests and gained nothing: the plain side is chosen at once; a probe of a non-plain side
///    that found nothing never counts as beyond the band;
///  * the occlusion-potential gate (OcclusionPotential below): after every plain frame, the share
///    of its parts (every part in the frustum) whose screen box lies, tile by tile, behind nearer
///    parts' boxes. While the current side is plain and that share is below kGateShare, no
///    other side is probed (the due probes wait; the frame runs plain): no test, no GL query
///    object, no pyramid. The measured-cost rule above decides everything else. kGateShare =
///    0.45 from the shares measured on plain frames (800x600, 20 frames each, docs/pay-only.md):
///    where every occlusion side lost to vfc the share stayed at or below 0.33
///    (synthetic:parts:60 orbit, nothing occluded: 0.00-0.23; bigcity from above, every side
///    1.2-3x vfc: 0.31-0.33); where a side won or came within 10 % it was 0.59 or more (city
///    walk 0.59-0.98, bigcity walk 0.89-1.00, picker orbit 0.93-1.00, f1anim 1.00). Its cost:
///    the projection of the frustum's parts (Frame::screen_box) and two passes over their tiles,
///    measured 0.01 ms (60 parts), 0.8 ms (bigcity walk, 5,600 parts: under 1 % of a vfc frame)
///    and 3.4 ms (bigcity from above, 30,000 parts: under 2 %).
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "cad2sg/render/screen_box.h"

namespace cad2sg::render {

/// The occlusion-potential gate of `--cull auto` (issue 15): a cheap CPU estimate, from the
/// screen boxes of the parts in the frustum (what a plain frame draws), of whether an occlusion
/// test could find anything occluded at all. A part can only be culled by occlusion when its
/// screen box lies wholly behind nearer parts; where no box does (the parts spread out, a view
/// into the open) every test answers visible and every side but the plain one only pays.
///
/// Tile grid: kColumns x kRows tiles of ceil(W / kColumns) x ceil(H / kRows) pixels (800x600:
/// 13 x 13 pixel tiles, 62 x 47 used), from the bottom-left pixel as ScreenBox. Per tile the
/// nearest window depth (ScreenBox::min_depth) of the occluder boxes that cover the whole tile.
/// A box is **occludable** when every tile it touches is covered by an occluder box whose nearest
/// depth is strictly nearer than the box's own nearest depth (a box crossing the near plane,
/// depth 0, never is). Necessary for occlusion by the boxes' rectangles (not sufficient: a box
/// is larger than its part, and "nearest point nearer" is not "in front"), so the estimate errs
/// towards probing; coarse tiles err the other way only for boxes whose border tiles are partly
/// uncovered. share() = occludable boxes / boxes. Cost: the tiles the boxes touch (two passes),
/// plus the caller's projection of each box (Frame::screen_box, cached per frame).
class OcclusionPotential {
public:
    static constexpr int kColumns = 64;
    static constexpr int kRows = 48;
    /// Starts a frame of a `width` x `height` viewport: no occluder.
    void reset(int width, int height);
    /// Adds the screen box of an opaque part as an occluder (transparent parts never occlude).
    void add_occluder(const ScreenBox& b);
    /// True when `b` lies wholly, tile by tile, behind nearer occluders (see the class comment).
    [[nodiscard]] bool occludable(const ScreenBox& b) const;
    /// The share of `boxes` (invisible ones skipped) that are occludable, with every box marked
    /// in `occluder` (same length; empty = all) added as an occluder first; 0 without a box.
    [[nodiscard]] double share(const std::vector<ScreenBox>& boxes, const std::vector<uint8_t>& occluder,
                               int width, int height);

private:
    int width_ = 0, height_ = 0, tw_ = 1, th_ = 1, cols_ = 0, rows_ = 0;
    std::vector<double> nearest_;  ///< per tile: nearest depth of an occluder covering it; 2 = none
};

class AutoCullPolicy {
public:
    enum Side : int { Plain = 0, Occlusion = 1, Hiz = 2, Chc = 3 };
    static constexpr int kSides = 4;
    static constexpr int kMinInterval = 4;         ///< frames between probes of a side right after a change
    static constexpr int kMaxInterval = 32;        ///< ... after long confirmed stretches
    static constexpr int kMaxCostlyInterval = 128; ///< ... of a side far more expensive (see kProbeBudget)
    static constexpr double kProbeBudget = 0.05;   ///< interval >= (r - 1) / kProbeBudget
    static constexpr double kHysteresis = 0.05;    ///< r must beat 1 by 5 % to change the side
    /// A probe's first frame (switch-in) with r below this gets a second frame that decides.
    static constexpr double kRecheck = 2.0;
    /// The first frame ever of a side with r at or above this rejects it at once (its one-time
    /// costs were measured at up to 2.6x its later frames; bigcity's walk: CHC++'s first frame
    /// 8x Hi-Z's, its second still 2.2x), and it is next probed kMaxInterval frames later (a cold
    /// frame overstates r: not the (r - 1) / kProbeBudget bound).
    static constexpr double kColdReject = 4.0;
    /// The run's first frames (slow for every side): a plain cost measured only there is not
    /// trusted (see the rule above).
    static constexpr int64_t kTrustAfter = 2 * kMinInterval;
    /// ... unless plain's r reaches this: beyond the slow start's 3-15x (picker: vfc 40x odt).
    static constexpr double kSlowStart = 16.0;
    /// A side whose last seen cost (its probe's cheaper frame, or its own recent frames when auto
    /// left it) is under this share of the current side's recent cost is probed at once, not
    /// after its interval (at most every kMinInterval frames): the current side got costlier
    /// than another already was (picker orbit: the fixed CHC++ run's frames 9-11 cost 14-17 ms
    /// where Hi-Z's probe had cost 7-8, and Hi-Z's grown interval kept auto on CHC++).
    static constexpr double kUndercut = 0.6;

    struct Choice {
        Side side = Plain;
        bool probe = false;  ///< `side` runs once as a probe; current() is another one
    };
    /// `with_hiz` false: no Hi-Z side (`auto:nohiz`); `with_chc` false: no CHC++ side
    /// (`auto:nohiz` and `auto:nochc`).
    explicit AutoCullPolicy(bool with_hiz = true, bool with_chc = true);

    /// The occlusion-potential gate: the least OcclusionPotential::share of the last plain
    /// frame for which a plain current side probes another side (see the rule above).
    static constexpr double kGateShare = 0.45;

    /// The side of the next frame. `can_occlude` false (no test): always Plain, no probe.
    /// `occludable` false (the gate: the last plain frame's occludable share was below
    /// kGateShare): while the current side is Plain, no other side is probed.
    [[nodiscard]] Choice next(bool can_occlude, bool occludable = true) const;
    /// The frame chosen by next() cost `cost_ms` (> 0); `found_nothing`: it ran a non-plain side
    /// and no test answered occluded and no avoidance stage answered.
    void learn(Choice c, double cost_ms, bool found_nothing);

    [[nodiscard]] Side current() const { return current_; }
    [[nodiscard]] bool enabled(Side k) const { return enabled_[std::size_t(k)]; }
    /// r(k) = cost(k) / cost(current side) from k's last probe; -1 before it (or k = current).
    [[nodiscard]] double ratio(Side k) const { return k == current_ ? -1.0 : ratio_[std::size_t(k)]; }
    /// The smallest r(k) of the other sides (the best alternative); -1 before any probe.
    [[nodiscard]] double ratio() const;
    [[nodiscard]] int interval(Side k) const { return interval_[std::size_t(k)]; }

private:
    [[nodiscard]] double current_cost() const;  ///< -1 = not measured yet
    void change_to(Side k, double cost_ms);
    void confirm_choice(size_t k);  ///< a probe of k did not beat the current side: probe k more rarely
    /// The least probe interval of a side r times the current side's cost: (r - 1) / kProbeBudget,
    /// at most kMaxCostlyInterval; 0 for r <= 1 (no bound).
    static int costly_interval(double r);
    void cap_untrusted_plain();  ///< plain's next probe within 2 kMinInterval until plain_trusted_

    std::array<bool, kSides> enabled_{};
    Side current_ = Plain;
    double recent_[3] = {0.0, 0.0, 0.0};  ///< the current side's last frames' costs, ms (ring)
    int recent_n_ = 0;                    ///< frames in recent_ (ring position = n % 3)
    bool plain_trusted_ = false;          ///< plain ran after the first kTrustAfter frames
    int second_ = -1;                     ///< this side's probe runs its second (deciding) frame next
    double first_r_ = -1.0;               ///< r of that probe's first frame
    double first_cost_ = -1.0;            ///< ... and its cost, ms
    std::array<double, kSides> ratio_{};
    std::array<int, kSides> interval_{};
    std::array<int64_t, kSides> last_probe_{};  ///< frame of the side's last probe (or of leaving it)
    std::array<double, kSides> seen_cost_{};    ///< ms, see kUndercut; -1 = none (or it found nothing)
    int64_t frames_ = 0;
};

}  // namespace cad2sg::render
