// `--cull auto` and the passes a scene does not need (issue 15 "Pay only for what the scene
// needs"): AutoCullPolicy's rule on fed costs; auto pixel-identical to --cull none on random
// views, exercising both sides; the zeros (and non-zeros) of FrameStats' pass counters.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <string>

#include "cad2sg/graph/errors.h"

#include "cad2sg/render/auto_cull.h"
#include "cad2sg/render/camera_path.h"
#include "cad2sg/render/context.h"
#include "cad2sg/render/frame_runner.h"
#include "cad2sg/render/image.h"
#include "cad2sg/render/renderer.h"
#include "cad2sg/render/synthetic_scenes.h"
#include "gl_test_support.h"

using namespace cad2sg;
using namespace cad2sg::render;

namespace {

using Side = AutoCullPolicy::Side;

/// Runs `frames` frames of the policy where the sides cost plain / occl / hiz / chc ms (chc
/// < 0: CHC++ costs 3x the most expensive other side, out of the way); returns how many frames
/// ran on each side (index = Side).
std::array<int, 4> play(AutoCullPolicy& p, int frames, double plain, double occl, double hiz, int* probes = nullptr,
                        double chc = -1.0) {
    std::array<int, 4> on{0, 0, 0, 0};
    const double cost[4] = {plain, occl, hiz, chc >= 0.0 ? chc : 3.0 * std::max({plain, occl, hiz})};
    for (int i = 0; i < frames; ++i) {
        const AutoCullPolicy::Choice c = p.next(true);
        ++on[size_t(c.side)];
        if (probes) *probes += c.probe;
        p.learn(c, cost[c.side], false);
    }
    return on;
}

TEST(AutoCullPolicy, StartsPlainProbesEachOtherSideEarlyAndChangesAfterTwoProbesInARow) {
    AutoCullPolicy p;
    const auto c00 = p.next(true);
    EXPECT_EQ(c00.side, Side::Plain);
    EXPECT_FALSE(c00.probe);
    p.learn(c00, 40.0, false);  // the first frame ever (one-time costs): not measured
    const auto c0 = p.next(true);
    EXPECT_EQ(c0.side, Side::Plain);  // no probe before the current side has a measured frame
    EXPECT_FALSE(c0.probe);
    p.learn(c0, 10.0, false);
    const auto c1 = p.next(true);  // odt, never probed
    EXPECT_EQ(c1.side, Side::Occlusion);
    EXPECT_TRUE(c1.probe);
    p.learn(c1, 5.0, false);
    EXPECT_DOUBLE_EQ(p.ratio(Side::Occlusion), 0.5);
    EXPECT_EQ(p.current(), Side::Plain);  // r = 0.5 < 0.95, to be confirmed by the next frame
    const auto c2 = p.next(true);
    EXPECT_EQ(c2.side, Side::Occlusion);
    EXPECT_TRUE(c2.probe);
    p.learn(c2, 5.0, false);
    EXPECT_EQ(p.current(), Side::Occlusion);  // two probes beyond the band: changed
    EXPECT_DOUBLE_EQ(p.ratio(Side::Plain), 2.0);
    const auto c3 = p.next(true);  // hiz, never probed, against odt's cost
    EXPECT_EQ(c3.side, Side::Hiz);
    EXPECT_TRUE(c3.probe);
    p.learn(c3, 2.0, false);
    const auto c4 = p.next(true);
    EXPECT_EQ(c4.side, Side::Hiz);
    p.learn(c4, 2.0, false);
    EXPECT_EQ(p.current(), Side::Hiz);
    // The others' ratios carried over to hiz: odt 5 / 2 = 2.5 (probed in (2.5 - 1) / 0.05 = 30
    // frames), plain 2 * 2.5 = 5; chc++, never run, is due at once.
    EXPECT_DOUBLE_EQ(p.ratio(Side::Occlusion), 2.5);
    EXPECT_EQ(p.interval(Side::Occlusion), 30);
    EXPECT_DOUBLE_EQ(p.ratio(Side::Plain), 5.0);
    // plain would wait (5 - 1) / 0.05 = 80 frames, but it ran only in the run's first frames
    // (not trusted, kTrustAfter): probed again within 2 kMinInterval frames.
    EXPECT_EQ(p.interval(Side::Plain), 2 * AutoCullPolicy::kMinInterval);
    const auto c5 = p.next(true);
    EXPECT_EQ(c5.side, Side::Chc);
    EXPECT_TRUE(c5.probe);
}

TEST(AutoCullPolicy, OneNoisyProbeDoesNotChangeTheSide) {
    AutoCullPolicy p;
    play(p, 40, 10.0, 12.0, 14.0);
    ASSERT_EQ(p.current(), Side::Plain);
    // A probe that looks cheap once (a slow plain frame before it, or noise), then normal again.
    for (int i = 0; i < 80; ++i) {
        const auto c = p.next(true);
        const bool first_probe = c.probe && c.side == Side::Occlusion;
        p.learn(c, c.side == Side::Occlusion ? (first_probe ? 5.0 : 12.0) : (c.side == Side::Hiz ? 14.0 : 10.0), false);
        if (first_probe) {
            // the confirming probe on the next frame measures the usual 12 ms
            const auto c2 = p.next(true);
            EXPECT_TRUE(c2.probe);
            EXPECT_EQ(c2.side, Side::Occlusion);
            p.learn(c2, 12.0, false);
            break;
        }
    }
    EXPECT_EQ(p.current(), Side::Plain);
}

TEST(AutoCullPolicy, PicksTheCheapestOfFourSidesAndProbesTheOthersRarely) {
    const int n = 320;
    for (int best = 0; best < AutoCullPolicy::kSides; ++best) {
        AutoCullPolicy p;
        double cost[4] = {10.0, 12.0, 14.0, 16.0};
        cost[best] = 5.0;
        int probes = 0;
        const auto on = play(p, n, cost[0], cost[1], cost[2], &probes, cost[3]);
        EXPECT_EQ(p.current(), Side(best)) << best;
        // Probes of the three others: a few while the intervals grow 4, 8, 16, 32 (two frames
        // each for a side never run), then 3 in 32.
        EXPECT_LE(probes, 24 + 3 * n / AutoCullPolicy::kMaxInterval) << best;
        EXPECT_GE(on[size_t(best)], n - probes - 2) << best;
    }
}

// Picker orbit (quiet machine, 2026-12-17): auto ran CHC++ (5-6 ms) after Hi-Z's probe had cost
// 7-8 ms; then CHC++'s frames rose to 15-17 ms (its lag where the orbit uncovers many parts) and
// Hi-Z's grown interval kept it unprobed. A side last seen under kUndercut of the current side's
// recent cost is probed at once, and auto changes to it.
TEST(AutoCullPolicy, ASideLastSeenFarCheaperThanTheCurrentSidesRecentFramesIsProbedAtOnce) {
    AutoCullPolicy p(/*with_hiz=*/true, /*with_chc=*/true);
    int frame = 0;
    auto cost_of = [&](Side s) {
        if (s == Side::Plain) return 250.0;
        if (s == Side::Occlusion) return 9.0;
        if (s == Side::Hiz) return 7.5;
        return frame < 40 ? 5.5 : 16.0;  // CHC++ cheap, then costly
    };
    for (; frame < 40; ++frame) {
        const auto c = p.next(true);
        p.learn(c, cost_of(c.side), false);
    }
    ASSERT_EQ(p.current(), Side::Chc);
    ASSERT_GT(p.interval(Side::Hiz), 8);  // Hi-Z confirmed against: probed rarely
    int changed_at = -1;
    for (; frame < 60 && changed_at < 0; ++frame) {
        const auto c = p.next(true);
        p.learn(c, cost_of(c.side), false);
        if (p.current() == Side::Hiz) changed_at = frame;
    }
    // Three costly CHC++ frames lift its median above 7.5 / kUndercut, then a two-frame probe.
    EXPECT_GE(changed_at, 40);
    EXPECT_LE(changed_at, 40 + 3 + 2 + 1);
}

// Bigcity's walk (quiet machine, 2026-12-17): odt ~12 ms, Hi-Z 8-10 ms, but Hi-Z's first frame
// ever cost 22 ms (its first depth read-back). That frame must not reject Hi-Z.
TEST(AutoCullPolicy, ASidesFirstFrameEverDoesNotRejectIt) {
    AutoCullPolicy p(/*with_hiz=*/true, /*with_chc=*/false);
    bool hiz_ran = false;
    for (int i = 0; i < 12 && p.current() != Side::Hiz; ++i) {
        const auto c = p.next(true);
        double cost = c.side == Side::Plain ? 45.0 : 12.0;
        if (c.side == Side::Hiz) cost = hiz_ran ? 8.5 : 22.0;
        hiz_ran = hiz_ran || c.side == Side::Hiz;
        p.learn(c, cost, false);
    }
    EXPECT_EQ(p.current(), Side::Hiz);
    EXPECT_NEAR(p.ratio(Side::Occlusion), 12.0 / 8.5, 1e-9);
}

// Bigcity's walk (quiet machine): CHC++'s first frame ever cost 8x Hi-Z's, its second 2.2x.
// Beyond kColdReject one cold frame rejects a side never run; its next probe comes
// kMaxInterval frames later (a cold frame overstates r).
TEST(AutoCullPolicy, AFirstFrameEverFarBeyondAnyOneTimeCostRejectsTheSide) {
    AutoCullPolicy p;
    int chc_frames = 0, first_chc = -1, second_chc = -1;
    for (int i = 0; i < 60; ++i) {
        const auto c = p.next(true);
        double cost = c.side == Side::Plain ? 40.0 : (c.side == Side::Occlusion ? 12.0 : 9.0);
        if (c.side == Side::Chc) {
            cost = chc_frames == 0 ? 74.0 : 20.0;
            (chc_frames == 0 ? first_chc : second_chc) = i;
            ++chc_frames;
        }
        p.learn(c, cost, false);
        if (second_chc >= 0) break;
    }
    EXPECT_EQ(p.current(), Side::Hiz);
    ASSERT_GE(first_chc, 0);
    ASSERT_GE(second_chc, 0);
    EXPECT_EQ(second_chc - first_chc, AutoCullPolicy::kMaxInterval + 1);  // one frame, then 32 later
}

// A side that ran before pays a switch-in on its probe's first frame (a resumed state: Hi-Z's
// phase 1 draws another side's set): up to kRecheck times the current cost there, the second
// frame decides; beyond kRecheck one frame rejects it.
TEST(AutoCullPolicy, TheSecondFrameOfAProbeDecidesUnlessTheFirstIsFarTooCostly) {
    for (const double first : {1.5, 3.0}) {
        AutoCullPolicy p(/*with_hiz=*/true, /*with_chc=*/false);
        play(p, 60, 10.0, 6.0, 9.0);  // odt, hiz probed and rejected before
        ASSERT_EQ(p.current(), Side::Occlusion);
        bool in_probe = false;
        int hiz_frames = 0;
        for (int i = 0; i < 80 && p.current() == Side::Occlusion; ++i) {
            const auto c = p.next(true);
            double cost = c.side == Side::Plain ? 10.0 : 6.0;
            if (c.side == Side::Hiz) {
                cost = in_probe ? 3.0 : first * 6.0;  // the next frame: half odt's cost
                in_probe = !in_probe;
                ++hiz_frames;
            } else {
                in_probe = false;
            }
            p.learn(c, cost, false);
        }
        if (first < AutoCullPolicy::kRecheck) {
            EXPECT_EQ(p.current(), Side::Hiz) << first;
            EXPECT_EQ(hiz_frames, 2) << first;  // one probe of two frames
        } else {
            EXPECT_EQ(p.current(), Side::Occlusion) << first;  // every probe rejected on its first frame
            EXPECT_GE(hiz_frames, 1) << first;
        }
    }
}

// A shared machine only adds time: one slowed probe frame neither rejects a side with kept state
// whose other probe frame was cheap, nor pushes any side's next probe (r - 1) / kProbeBudget
// frames away (picker under load: Hi-Z's probe frames 17 and 63 ms against odt's 33).
TEST(AutoCullPolicy, OneSlowedFrameOfATwoFrameProbeNeitherRejectsNorBanishesTheSide) {
    AutoCullPolicy p(/*with_hiz=*/true, /*with_chc=*/false);
    play(p, 40, 10.0, 6.0, 9.0);  // odt; hiz probed and rejected before (kept state)
    ASSERT_EQ(p.current(), Side::Occlusion);
    for (int i = 0; i < 80 && p.current() == Side::Occlusion; ++i) {
        const auto c = p.next(true);
        double cost = c.side == Side::Plain ? 10.0 : 6.0;
        if (c.side == Side::Hiz) {
            p.learn(c, 3.0, false);  // first frame: half odt's cost
            const auto c2 = p.next(true);
            ASSERT_EQ(c2.side, Side::Hiz);
            p.learn(c2, 30.0, false);  // second frame slowed 10x by the machine
            break;
        }
        p.learn(c, cost, false);
    }
    EXPECT_EQ(p.current(), Side::Hiz);
    // Hi-Z's cost is that of its cheaper frame: odt (6 ms) is 2x it, not 0.2x.
    EXPECT_DOUBLE_EQ(p.ratio(Side::Occlusion), 2.0);

    AutoCullPolicy q(/*with_hiz=*/false, /*with_chc=*/false);
    play(q, 2, 10.0, 12.0, 12.0);  // plain current and measured, odt due next
    auto c = q.next(true);
    ASSERT_EQ(c.side, Side::Occlusion);
    q.learn(c, 5.0, false);  // below the band
    c = q.next(true);
    ASSERT_EQ(c.side, Side::Occlusion);
    q.learn(c, 50.0, false);  // slowed 5x: odt (no kept state) is not taken on one frame ...
    EXPECT_EQ(q.current(), Side::Plain);
    EXPECT_LE(q.interval(Side::Occlusion), AutoCullPolicy::kMaxInterval);  // ... nor banished
    EXPECT_DOUBLE_EQ(q.ratio(Side::Occlusion), 0.5);
}

// f1anim under load: the run's first frames are slow for every side, and the plain side's cost
// is measured there only (then the probes run). Carried over to the side it changed to, that
// cost must not keep plain unprobed: it is probed again within 2 kMinInterval frames.
TEST(AutoCullPolicy, APlainCostFromTheRunsSlowFirstFramesIsMeasuredAgainSoon) {
    AutoCullPolicy p(/*with_hiz=*/false, /*with_chc=*/false);
    int changed_at = -1, back_at = -1;
    for (int i = 0; i < 80 && back_at < 0; ++i) {
        const auto c = p.next(true);
        const double cost = c.side == Side::Plain ? (i < 2 ? 100.0 : 18.0) : 25.0;
        p.learn(c, cost, false);
        if (changed_at < 0 && p.current() == Side::Occlusion) changed_at = i;
        if (changed_at >= 0 && p.current() == Side::Plain) back_at = i;
    }
    ASSERT_GE(changed_at, 0);
    ASSERT_GE(back_at, 0);
    EXPECT_LE(back_at - changed_at, 2 * AutoCullPolicy::kMinInterval + 2);
}

// The same through two changes (plain -> hiz -> chc++, t62anim under load): plain's slow start
// cost, carried over twice, still does not keep it unprobed.
TEST(AutoCullPolicy, APlainCostFromTheSlowStartCarriedOverTwiceIsMeasuredAgainSoon) {
    AutoCullPolicy p;
    int last_change = -1, plain_probe = -1;
    Side cur = p.current();
    for (int i = 0; i < 80 && plain_probe < 0; ++i) {
        const auto c = p.next(true);
        if (c.probe && c.side == Side::Plain) plain_probe = i;
        const double slow = i < 6 ? 5.0 : 1.0;  // the first frames: every side 5x slower
        const double cost[4] = {18.0 * slow, 60.0 * slow, 30.0 * slow, 24.0 * slow};
        p.learn(c, cost[c.side] * (c.side == Side::Hiz && c.probe ? 0.5 : 1.0), false);
        if (p.current() != cur) last_change = i, cur = p.current();
    }
    ASSERT_GE(last_change, 0);
    ASSERT_GE(plain_probe, 0);
    EXPECT_LE(plain_probe - last_change, 2 * AutoCullPolicy::kMinInterval + 1);
}

// ... but a plain side costlier than any slow start explains (picker: vfc 40x odt) keeps the
// interval its r asks for.
TEST(AutoCullPolicy, AnUntrustedPlainCostFarBeyondTheSlowStartKeepsItsLongInterval) {
    AutoCullPolicy p(/*with_hiz=*/false, /*with_chc=*/false);
    for (int i = 0; i < 4; ++i) {  // plain (unmeasured, measured), odt's two-frame probe
        const auto c = p.next(true);
        p.learn(c, c.side == Side::Plain ? 400.0 : 8.0, false);
    }
    ASSERT_EQ(p.current(), Side::Occlusion);
    EXPECT_GE(p.ratio(Side::Plain), AutoCullPolicy::kSlowStart);
    EXPECT_EQ(p.interval(Side::Plain), AutoCullPolicy::kMaxCostlyInterval);
}

TEST(AutoCullPolicy, ProbesAFarMoreExpensiveSideMoreRarely) {
    // Picker-like: odt 8 ms, plain 38x that, hiz 2x: plain is probed every kMaxCostlyInterval
    // frames once its cost is known, hiz every kMaxInterval.
    AutoCullPolicy p;
    play(p, 200, 300.0, 8.0, 16.0);
    ASSERT_EQ(p.current(), Side::Occlusion);
    EXPECT_EQ(p.interval(Side::Plain), AutoCullPolicy::kMaxCostlyInterval);
    EXPECT_EQ(p.interval(Side::Hiz), AutoCullPolicy::kMaxInterval);
    const auto on = play(p, 2 * AutoCullPolicy::kMaxCostlyInterval, 300.0, 8.0, 16.0);
    EXPECT_LE(on[Side::Plain], 2);
    EXPECT_GE(on[Side::Hiz], 6);
}

TEST(AutoCullPolicy, HysteresisKeepsTheChoiceWhenTheSidesCostTheSame) {
    AutoCullPolicy p;
    // 2 % apart, inside the 5 % band: stays plain although odt and hiz are a hair cheaper.
    play(p, 200, 10.0, 9.8, 9.9);
    EXPECT_EQ(p.current(), Side::Plain);
    EXPECT_NEAR(p.ratio(), 0.98, 1e-9);
}

TEST(AutoCullPolicy, FollowsAChangeOfTheSceneWithinAFewProbes) {
    AutoCullPolicy p;
    play(p, 300, 10.0, 4.0, 6.0);  // occluded stretch: odt
    ASSERT_EQ(p.current(), Side::Occlusion);
    // Now hiz wins (a walk into a dense district): found at its next probe.
    int k = 0;
    for (; k < 3 * AutoCullPolicy::kMaxInterval && p.current() != Side::Hiz; ++k) play(p, 1, 10.0, 4.0, 2.0);
    EXPECT_EQ(p.current(), Side::Hiz);
    EXPECT_LE(k, AutoCullPolicy::kMaxInterval + 2);
    // Then nothing is occluded: plain costs 8 ms, the others 12 ms; the current side's own
    // frames show the change at the next probe of plain, after the interval its carried-over
    // ratio asks for (10 / 4 * 4 / 2 = 5: 80 frames).
    const double plain_r = p.ratio(Side::Plain);
    EXPECT_NEAR(plain_r, 5.0, 1e-9);
    k = 0;
    for (; k < 3 * AutoCullPolicy::kMaxCostlyInterval && p.current() != Side::Plain; ++k) play(p, 1, 8.0, 12.0, 12.0);
    EXPECT_EQ(p.current(), Side::Plain);
    EXPECT_LE(k, int(std::ceil((plain_r - 1.0) / AutoCullPolicy::kProbeBudget)) + 2);
    EXPECT_NEAR(p.ratio(Side::Hiz), 1.5, 1e-9);  // 12 / 8
    EXPECT_EQ(p.interval(Side::Hiz), 10);
}

TEST(AutoCullPolicy, ANonPlainFrameThatFoundNothingSendsItToThePlainSideAtOnce) {
    for (const Side side : {Side::Occlusion, Side::Hiz}) {
        AutoCullPolicy p;
        play(p, 40, 10.0, side == Side::Occlusion ? 5.0 : 7.0, side == Side::Hiz ? 5.0 : 7.0);
        ASSERT_EQ(p.current(), side);
        AutoCullPolicy::Choice c = p.next(true);
        while (c.probe) {  // skip to a frame of the current side
            p.learn(c, 10.0, false);
            c = p.next(true);
        }
        ASSERT_EQ(c.side, side);
        p.learn(c, 4.0, /*found_nothing=*/true);  // cheap, but it culled nothing
        EXPECT_EQ(p.current(), Side::Plain);
        EXPECT_GE(p.ratio(side), 1.0 + AutoCullPolicy::kHysteresis);
    }
    // A probe that found nothing is never beyond the band, however cheap.
    AutoCullPolicy q;
    for (int i = 0; i < 40; ++i) {
        const auto c = q.next(true);
        q.learn(c, c.side == Side::Plain ? 10.0 : 1.0, c.side != Side::Plain);
    }
    EXPECT_EQ(q.current(), Side::Plain);
}

// The occlusion-potential gate: while the current side is plain and the last plain frame found
// no box that nearer boxes could hide, no side is probed; a side never probed is probed on the
// first frame the gate opens; a non-plain current side is not gated (its own frames measure).
TEST(AutoCullPolicy, AClosedGateKeepsThePlainSideWithoutAnyProbe) {
    AutoCullPolicy p;
    for (int i = 0; i < 300; ++i) {
        const auto c = p.next(true, /*occludable=*/false);
        EXPECT_EQ(c.side, Side::Plain) << i;
        EXPECT_FALSE(c.probe) << i;
        p.learn(c, 10.0, false);
    }
    EXPECT_EQ(p.ratio(), -1.0);  // nothing probed
    const auto c = p.next(true, /*occludable=*/true);
    EXPECT_EQ(c.side, Side::Occlusion);  // never probed: due at once
    EXPECT_TRUE(c.probe);

    AutoCullPolicy q;
    play(q, 40, 10.0, 5.0, 7.0);
    ASSERT_EQ(q.current(), Side::Occlusion);
    int probes = 0;
    for (int i = 0; i < 200; ++i) {  // the gate says closed; odt's frames still decide
        const auto d = q.next(true, false);
        probes += d.probe;
        q.learn(d, d.side == Side::Occlusion ? 5.0 : 10.0, false);
    }
    EXPECT_EQ(q.current(), Side::Occlusion);
    EXPECT_GT(probes, 0);
}

TEST(OcclusionPotential, ABoxWhollyBehindANearerOneIsOccludableOneBesideItIsNot) {
    const int w = 640, h = 480;  // 10 x 10 pixel tiles
    auto box = [](double x0, double y0, double x1, double y1, double depth) {
        ScreenBox b;
        b.min = {x0, y0};
        b.max = {x1, y1};
        b.x0 = int(std::floor(x0)), b.y0 = int(std::floor(y0));
        b.x1 = int(std::ceil(x1)), b.y1 = int(std::ceil(y1));
        b.min_depth = depth;
        b.visible = true;
        return b;
    };
    const ScreenBox wall = box(105, 100, 400, 300, 0.3);  // tile column 10 = [100, 110) partly covered
    const ScreenBox behind = box(150, 150, 250, 250, 0.6);    // inside the wall's rectangle, farther
    const ScreenBox in_front = box(150, 150, 250, 250, 0.2);  // same rectangle, nearer than the wall
    const ScreenBox beside = box(420, 150, 500, 250, 0.6);    // next to it
    const ScreenBox edge = box(350, 150, 450, 250, 0.6);      // half behind the wall
    const ScreenBox fringe = box(106, 150, 200, 250, 0.6);  // inside the wall, in its partly covered tile column
    OcclusionPotential g;
    g.reset(w, h);
    g.add_occluder(wall);
    EXPECT_TRUE(g.occludable(behind));
    EXPECT_FALSE(g.occludable(in_front));
    EXPECT_FALSE(g.occludable(beside));
    EXPECT_FALSE(g.occludable(edge));
    EXPECT_FALSE(g.occludable(fringe));  // tiles, not pixels: conservative towards "not occludable"
    EXPECT_FALSE(g.occludable(wall));    // never behind itself
    ScreenBox near_plane = behind;
    near_plane.min_depth = 0.0;  // crosses the near plane: never hidden
    EXPECT_FALSE(g.occludable(near_plane));
    // Two occluders side by side cover what neither covers alone, tile by tile.
    g.reset(w, h);
    g.add_occluder(box(100, 100, 300, 300, 0.3));
    g.add_occluder(box(300, 100, 500, 300, 0.4));
    EXPECT_TRUE(g.occludable(box(250, 150, 350, 250, 0.5)));
    EXPECT_FALSE(g.occludable(box(250, 150, 350, 250, 0.35)));  // nearer than the right one
    // share(): the occluder flags (a transparent part never occludes).
    const std::vector<ScreenBox> boxes = {wall, behind, beside, edge};
    EXPECT_DOUBLE_EQ(g.share(boxes, {}, w, h), 0.25);
    EXPECT_DOUBLE_EQ(g.share(boxes, {0, 1, 1, 1}, w, h), 0.0);
    EXPECT_DOUBLE_EQ(g.share({}, {}, w, h), 0.0);
}

TEST(AutoCullPolicy, WithoutHizOnlyPlainAndOcclusionRun) {
    AutoCullPolicy p(/*with_hiz=*/false, /*with_chc=*/false);
    const auto on = play(p, 200, 10.0, 8.0, 1.0, nullptr, 1.0);
    EXPECT_EQ(on[Side::Hiz], 0);
    EXPECT_EQ(on[Side::Chc], 0);
    EXPECT_EQ(p.current(), Side::Occlusion);
}

TEST(AutoCullPolicy, WithoutATestItAlwaysRunsThePlainSide) {
    AutoCullPolicy p;
    for (int i = 0; i < 10; ++i) {
        const auto c = p.next(false);
        EXPECT_EQ(c.side, Side::Plain);
        EXPECT_FALSE(c.probe);
        p.learn(c, 1.0, false);
    }
}

TEST(CullSpecAuto, AcceptsAutoAndAutoF2bAndRejectsOtherArguments) {
    EXPECT_NO_THROW(validate_cull_spec("vfc,auto"));
    EXPECT_NO_THROW(validate_cull_spec("vfc,auto:f2b,oqany"));
    EXPECT_NO_THROW(validate_cull_spec("vfc,auto:nohiz"));
    EXPECT_NO_THROW(validate_cull_spec("vfc,auto:nochc"));
    EXPECT_THROW(validate_cull_spec("vfc,auto:chc"), UsageError);
    EXPECT_THROW(validate_cull_spec("vfc,auto,odt"), UsageError);  // two traversals
    EXPECT_THROW(validate_cull_spec("vfc,auto", /*render=*/false), UsageError);
}

class PayOnlyGl : public testref::GlSuite<PayOnlyGl> {};

/// Random views from anywhere around and inside the scene box, looking at a random point in it.
std::vector<Camera> random_views(const Scene& s, int n, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const Aabb b = s.world_bounds[0];
    auto in_box = [&](double grow) {
        const glm::dvec3 g = b.size() * grow;
        return b.min - g + (b.size() + 2.0 * g) * glm::dvec3(u(rng), u(rng), u(rng));
    };
    std::vector<Camera> cams;
    for (int k = 0; k < n; ++k) {
        Camera c;
        c.eye = in_box(0.4);
        c.target = in_box(0.0);
        if (glm::length(c.target - c.eye) < 1e-6 * glm::length(b.size())) c.target = c.eye + glm::dvec3(1, 0.1, 0.2);
        c.fov_y_deg = 30.0 + 60.0 * u(rng);
        cams.push_back(with_clip_planes(c, b));
    }
    return cams;
}

/// Every view rendered by --cull none and by `spec`; returns the differing pixels (ties to the
/// draw order not counted) and fills `sides` with the frames auto ran on each side.
int64_t diff_against_none(const Scene& s, const std::string& spec, const std::vector<Camera>& cams, int sides[4]) {
    const int w = 96, h = 72;
    SceneRenderer r(s);
    Framebuffer ref_fb(w, h), fb(w, h);
    FrameRunner none(s, &r, "none"), run(s, &r, spec);
    int64_t diff = 0;
    int frame = 0;
    for (const Camera& cam : cams) {
        FrameContext f = FrameContext::make(s, cam, w, h);
        f.frame = frame++;
        const testref::NoneReference ref = testref::render_none_reference(none, r, ref_fb, f);
        fb.bind();
        const FrameStats st = run.run(f);
        EXPECT_GE(st.auto_side, 0);
        EXPECT_LT(st.auto_side, AutoCullPolicy::kSides);
        if (st.auto_side >= 0 && st.auto_side < AutoCullPolicy::kSides) ++sides[st.auto_side];
        // The plain side begins no GL query object.
        if (st.auto_side == 0) {
            EXPECT_EQ(st.gl_queries, 0u) << "frame " << f.frame;
        }
        diff += count_differing_pixels_except_ties(fb.read(), ref.first, ref.last, nullptr);
    }
    return diff;
}

TEST_F(PayOnlyGl, AutoIsPixelIdenticalToNoCullingOnBothSides) {
    Scene parts = make_parts_scene(200);
    Material glass;
    glass.base_color = {0.4f, 0.8f, 0.5f};
    glass.opacity = 0.5f;
    parts.materials.push_back(glass);
    for (uint32_t i = 0, k = 0; i < parts.node_count(); ++i)
        if (parts.kind[i] == NodeKind::Geometry && parts.mesh[i] >= 0 && ++k % 9 == 0)
            parts.material_override[i] = int32_t(parts.materials.size() - 1);
    const Scene city = make_city_scene(5);
    for (const char* spec : {"vfc,auto", "vfc,auto:f2b,oqany"}) {
        for (int which = 0; which < 2; ++which) {
            const Scene& s = which ? city : parts;
            int sides[4] = {0, 0, 0, 0};
            const int64_t d = diff_against_none(s, spec, random_views(s, 24, 3 + uint32_t(which)), sides);
            EXPECT_EQ(d, 0) << spec << (which ? " city" : " parts");
            // Every side ran (odt, hiz and chc++ at least as the probes of frames 1-6).
            for (int k = 0; k < AutoCullPolicy::kSides; ++k) EXPECT_GT(sides[k], 0) << spec << " side " << k;
        }
    }
}

// The owner's frame times (FrameRunner::frame_done, as bench reports them) drive the choice,
// and auto then adds no glFinish of its own.
TEST_F(PayOnlyGl, AutoLearnsFromTheOwnersFrameTimes) {
    const Scene city = make_city_scene(4);
    SceneRenderer r(city);
    Framebuffer fb(96, 72);
    fb.bind();
    FrameRunner run(city, &r, "vfc,auto");
    const CameraPath walk = CameraPath::walk(city.world_bounds[0], {0, 1, 0});
    std::vector<int> sides;
    for (int i = 0; i < 12; ++i) {
        FrameContext f = FrameContext::make(city, with_clip_planes(walk.frame(i, 12), city.world_bounds[0]), 96, 72);
        f.frame = i;
        const FrameStats st = run.run(f);
        sides.push_back(st.auto_side);
        if (i > 0) {
            EXPECT_EQ(st.finish_ms, 0.0) << "frame " << i;  // timed by the owner
        }
        // Fed costs: plain 40 us, odt 20, hiz 10 (unless a side found nothing occluded); frame 0
        // is timed by auto itself (no owner's time yet): a GL frame and a glFinish, far longer.
        run.frame_done(st.auto_side == 2 ? 0.01 : (st.auto_side == 1 ? 0.02 : 0.04));
    }
    // Frames 0 and 1 plain (frame 0, the first ever, is not measured), 2 a probe of odt, 3 its
    // deciding frame: odt; 4 and 5 the same for hiz (the city's walk hides most blocks, so
    // odt's queries and hiz's pyramid find occluded boxes); 6 chc++ (never run, 4x hiz's cost:
    // kColdReject, rejected on that frame); then hiz: plain (4x hiz) and odt (2x) are next
    // probed 60 and 20 frames after the change.
    const std::vector<int> expect = {0, 0, 1, 1, 2, 2, 3, 2, 2, 2, 2, 2};
    EXPECT_EQ(sides, expect);
}

// A stale hint cannot change the image: on random views (no coherence at all), with hiz (then
// chc++) fed as the cheapest side, it runs most frames and is resumed after each probe with the
// parts another view drew.
TEST_F(PayOnlyGl, HizAndChcResumedWithAnotherViewsPartsArePixelIdentical) {
    const Scene city = make_city_scene(5);
    const std::vector<Camera> cams = random_views(city, 40, 11);
    const int w = 96, h = 72;
    SceneRenderer r(city);
    Framebuffer ref_fb(w, h), fb(w, h);
    for (const int cheap : {int(Side::Hiz), int(Side::Chc)}) {
        FrameRunner none(city, &r, "none"), run(city, &r, "vfc,auto");
        run.frame_done(8.0);  // the owner times every frame from the first: fed costs only
        int64_t diff = 0;
        int prev = -1, resumed = 0, on_cheap = 0;
        for (size_t i = 0; i < cams.size(); ++i) {
            FrameContext f = FrameContext::make(city, cams[i], w, h);
            f.frame = int(i);
            const testref::NoneReference ref = testref::render_none_reference(none, r, ref_fb, f);
            fb.bind();
            const FrameStats st = run.run(f);
            run.frame_done(st.auto_side == cheap ? 1.0 : 8.0);
            diff += count_differing_pixels_except_ties(fb.read(), ref.first, ref.last, nullptr);
            on_cheap += st.auto_side == cheap;
            resumed += st.auto_side == cheap && prev >= 1 && prev != cheap;  // after another culling side
            prev = st.auto_side;
        }
        EXPECT_EQ(diff, 0) << cheap;
        EXPECT_GE(on_cheap, 10) << cheap;
        EXPECT_GE(resumed, 1) << cheap;
    }
}

// Issue 12: odt and chc++ no more than 5 % slower than vfc where nothing is occluded. Their
// work there shrinks to none on most frames: odt's max_tests drops to 0 after a frame whose
// queries found nothing occluded and frames in a row like it make the next ones quiet (no
// test); chc++'s leaves with a long visible history are re-queried every 8-16 frames on every
// 4th run only. Each frame stays pixel-identical to --cull none.
TEST_F(PayOnlyGl, OdtAndChcStopQueryingWhereNothingIsOccluded) {
    const Scene parts = make_parts_scene(60);
    const int w = 96, h = 72;
    const Camera cam =
        with_clip_planes(CameraPath::orbit(parts.world_bounds[0], {0, 1, 0}).sample(0.2), parts.world_bounds[0]);
    SceneRenderer r(parts);
    Framebuffer ref_fb(w, h), fb(w, h);
    FrameRunner none(parts, &r, "none");
    for (const char* spec : {"vfc,odt", "vfc,chc++"}) {
        FrameRunner run(parts, &r, spec);
        int64_t diff = 0, occluded = 0;
        int quiet_late = 0, zero_max_tests = 0, query_frames = 0;
        const int frames = 40;
        for (int i = 0; i < frames; ++i) {
            FrameContext f = FrameContext::make(parts, cam, w, h);
            f.frame = i;
            const testref::NoneReference ref = testref::render_none_reference(none, r, ref_fb, f);
            fb.bind();
            const FrameStats st = run.run(f);
            diff += count_differing_pixels_except_ties(fb.read(), ref.first, ref.last, nullptr);
            occluded += int64_t(st.queries_occluded);
            if (i >= frames / 2) quiet_late += st.gl_queries == 0;
            query_frames += st.gl_queries > 0;
            zero_max_tests += i > 0 && st.max_tests == 0;
            EXPECT_EQ(st.parts_drawn, ref.stats.parts_drawn) << spec << " frame " << i;  // nothing culled
        }
        EXPECT_EQ(diff, 0) << spec;
        ASSERT_EQ(occluded, 0) << spec << ": the view must occlude nothing";
        // Of the last 20 frames at least 3 in 4 begin no query object (odt: 8 of 9 after
        // four quiet frames; chc++: 3 of 4 once every leaf's interval is long).
        EXPECT_GE(quiet_late, 15) << spec;
        if (std::string(spec) == "vfc,odt") {
            EXPECT_GE(zero_max_tests, frames - 2) << spec;
        } else {
            // chc++'s quiet stretches (chc.cpp, kQuietMax): after all-visible answers the
            // re-queries wait 4, 8, then 16 runs: frames 0, 4, 12 and 28 query (gathered on
            // every 4th run instead, 11-12 of the 40 did).
            EXPECT_LE(query_frames, 6) << spec;
        }
    }
}

// The gate on a view where nothing is occluded (the parts spread out, issue 15's "never more
// than 5 % slower than vfc"): auto stays on the plain side from the first frame, probes no
// side, begins no GL query object in any frame, and draws what --cull none draws.
TEST_F(PayOnlyGl, AutoWhereNothingCanBeOccludedBeginsNoQueryObject) {
    const Scene parts = make_parts_scene(60);
    const int w = 96, h = 72;
    const CameraPath orbit = CameraPath::orbit(parts.world_bounds[0], {0, 1, 0});
    SceneRenderer r(parts);
    Framebuffer ref_fb(w, h), fb(w, h);
    FrameRunner none(parts, &r, "none"), run(parts, &r, "vfc,auto"), odt(parts, &r, "vfc,odt");
    int64_t diff = 0;
    uint64_t queries = 0, occluded = 0;
    double share = 0.0;
    const int frames = 20;
    for (int i = 0; i < frames; ++i) {
        FrameContext f = FrameContext::make(parts, with_clip_planes(orbit.frame(i, frames), parts.world_bounds[0]), w, h);
        f.frame = i;
        const testref::NoneReference ref = testref::render_none_reference(none, r, ref_fb, f);
        fb.bind();
        const FrameStats st = run.run(f);
        run.frame_done(2.0);
        diff += count_differing_pixels_except_ties(fb.read(), ref.first, ref.last, nullptr);
        EXPECT_EQ(st.auto_side, 0) << "frame " << i;
        EXPECT_FALSE(st.auto_probe) << "frame " << i;
        queries += st.gl_queries;
        EXPECT_GE(st.auto_occludable, 0.0) << "frame " << i;  // the gate ran on every frame
        share = std::max(share, st.auto_occludable);
        occluded += odt.run(f).queries_occluded;  // the path hides nothing: odt finds nothing
    }
    EXPECT_EQ(diff, 0);
    EXPECT_EQ(queries, 0u);
    EXPECT_LT(share, AutoCullPolicy::kGateShare);
    EXPECT_EQ(occluded, 0u);
}

TEST_F(PayOnlyGl, NoQueryObjectsWithoutAnOcclusionStage) {
    const Scene city = make_city_scene(5);
    SceneRenderer r(city);
    Framebuffer fb(96, 72);
    fb.bind();
    FrameRunner vfc(city, &r, "vfc"), odt(city, &r, "vfc,odt");
    const CameraPath walk = CameraPath::walk(city.world_bounds[0], {0, 1, 0});
    uint64_t odt_queries = 0;
    for (int i = 0; i < 4; ++i) {
        FrameContext f = FrameContext::make(city, with_clip_planes(walk.frame(i, 4), city.world_bounds[0]), 96, 72);
        f.frame = i;
        const FrameStats a = vfc.run(f);
        EXPECT_EQ(a.gl_queries, 0u);
        EXPECT_EQ(a.queries, 0u);
        const FrameStats b = odt.run(f);
        EXPECT_EQ(b.gl_queries, b.queries);  // one hardware query object per odt test
        odt_queries += b.gl_queries;
    }
    EXPECT_GT(odt_queries, 0u);
}

TEST_F(PayOnlyGl, TransparentPassRunsOnlyWhenATransparentPartIsDrawn) {
    Scene s = make_parts_scene(60);
    const Camera cam = with_clip_planes(CameraPath::orbit(s.world_bounds[0], {0, 1, 0}).sample(0.2), s.world_bounds[0]);
    FrameContext f = FrameContext::make(s, cam, 96, 72);
    {
        SceneRenderer r(s);
        Framebuffer fb(96, 72);
        fb.bind();
        FrameRunner none(s, &r, "none");
        const FrameStats st = none.run(f);
        EXPECT_GT(st.parts_drawn, 0u);
        EXPECT_EQ(st.transparent_passes, 0u);
    }
    Material glass;
    glass.base_color = {0.4f, 0.8f, 0.5f};
    glass.opacity = 0.5f;
    s.materials.push_back(glass);
    for (uint32_t i = 0; i < s.node_count(); ++i)
        if (s.kind[i] == NodeKind::Geometry && s.mesh[i] >= 0) {
            s.material_override[i] = int32_t(s.materials.size() - 1);
            break;
        }
    SceneRenderer r(s);
    Framebuffer fb(96, 72);
    fb.bind();
    FrameRunner none(s, &r, "none");
    f = FrameContext::make(s, cam, 96, 72);
    EXPECT_EQ(none.run(f).transparent_passes, 1u);
}

}  // namespace
