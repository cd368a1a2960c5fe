// TemporalCoherence (thesis 5.4): skip windows, their deterministic 2..4 spread, the
// aggressive mode's occupancy-map guard, counters.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "cad2sg/render/temporal_coherence.h"

using namespace cad2sg::render;
using A = TemporalCoherence::Answer;

TEST(TemporalCoherence, VisibleNodeSkipsItsQueryForItsWindowThenIsQueriedAgain) {
    TemporalCoherence tc(false, 10);
    EXPECT_EQ(tc.peek(3, 100, false), A::Query);  // nothing known
    tc.record(3, 100, true);
    const int d = TemporalCoherence::skip_frames(3, 100);
    ASSERT_GE(d, 2);
    ASSERT_LE(d, 4);
    EXPECT_EQ(tc.peek(3, 100, false), A::Query);  // not in the frame it was tested
    for (int f = 101; f <= 100 + d; ++f) EXPECT_EQ(tc.peek(3, f, false), A::Visible) << f;
    EXPECT_EQ(tc.peek(3, 101 + d, false), A::Query);
    EXPECT_EQ(tc.peek(4, 101, false), A::Query);  // other nodes unaffected
    EXPECT_EQ(tc.peek(3, 99, false), A::Query);   // an earlier frame (path restarted)
    EXPECT_EQ(tc.peek(999, 101, false), A::Query);  // out of range: no state
}

TEST(TemporalCoherence, ConservativeModeNeverAssumesOccluded) {
    TemporalCoherence tc(false, 4);
    tc.record(1, 10, false);
    for (int f = 10; f < 16; ++f) {
        EXPECT_EQ(tc.peek(1, f, true), A::Query);
        EXPECT_EQ(tc.peek(1, f, false), A::Query);
    }
}

TEST(TemporalCoherence, AggressiveModeKeepsOccludedTwoFramesOnlyOverOccupiedTiles) {
    TemporalCoherence tc(true, 4);
    tc.record(2, 50, false);
    EXPECT_EQ(tc.peek(2, 51, true), A::Occluded);
    EXPECT_EQ(tc.peek(2, 52, true), A::Occluded);
    EXPECT_EQ(tc.peek(2, 53, true), A::Query);   // the window is over
    EXPECT_EQ(tc.peek(2, 51, false), A::Query);  // the box reaches an empty tile: query it
    // A new result replaces the old one.
    tc.record(2, 52, true);
    EXPECT_EQ(tc.peek(2, 53, true), A::Visible);
    tc.record(2, 53, false);
    EXPECT_EQ(tc.peek(2, 54, true), A::Occluded);
}

TEST(TemporalCoherence, ConsultCountsTheSavedQueries) {
    TemporalCoherence tc(true, 4);
    tc.record(0, 1, true);
    tc.record(1, 1, false);
    EXPECT_EQ(tc.consult(0, 2, false), A::Visible);
    EXPECT_EQ(tc.consult(1, 2, true), A::Occluded);
    EXPECT_EQ(tc.consult(1, 2, false), A::Query);
    EXPECT_EQ(tc.consult(3, 2, true), A::Query);
    EXPECT_EQ(tc.saved_visible(), 1u);
    EXPECT_EQ(tc.saved_occluded(), 1u);
    tc.reset_counters();
    EXPECT_EQ(tc.saved_visible() + tc.saved_occluded(), 0u);
}

TEST(TemporalCoherence, SkipFramesAreDeterministicAndUseTheWholeRange) {
    int hist[5] = {0, 0, 0, 0, 0};
    for (uint32_t n = 0; n < 3000; ++n) {
        const int d = TemporalCoherence::skip_frames(n, 7);
        ASSERT_EQ(d, TemporalCoherence::skip_frames(n, 7));
        ASSERT_GE(d, 2);
        ASSERT_LE(d, 4);
        ++hist[d];
    }
    for (int d = 2; d <= 4; ++d) EXPECT_NEAR(hist[d], 1000, 120) << d;
    // The same node gets different windows in different frames.
    int differ = 0;
    for (int f = 0; f < 100; ++f) differ += TemporalCoherence::skip_frames(5, f) != TemporalCoherence::skip_frames(5, f + 1);
    EXPECT_GT(differ, 40);
}

TEST(TemporalCoherence, QueriesOfAlwaysVisibleNodesSpreadOverFrames) {
    // Every node is visible every frame and starts with a query in frame 0 (the worst bunching).
    // With windows spread over 2..4 the load evens out near 1 / (1 + E[d]) = 1/4 per frame;
    // a constant window would query every node in one frame of every d + 1.
    const uint32_t N = 2000;
    TemporalCoherence tc(false, N);
    std::vector<int> per_frame;
    for (int f = 0; f < 60; ++f) {
        int queries = 0;
        for (uint32_t n = 0; n < N; ++n)
            if (tc.consult(n, f, false) == A::Query) {
                ++queries;
                tc.record(n, f, true);
            }
        per_frame.push_back(queries);
    }
    EXPECT_EQ(per_frame[0], int(N));
    for (int f = 20; f < 60; ++f) {
        EXPECT_GT(per_frame[f], int(N) * 15 / 100) << "frame " << f;
        EXPECT_LT(per_frame[f], int(N) * 35 / 100) << "frame " << f;
    }
    EXPECT_GT(tc.saved_visible(), uint64_t(N) * 60 * 6 / 10);
}
