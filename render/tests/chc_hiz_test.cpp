// The pure parts of CHC++ and Hi-Z (chc.h): the multiquery cost model against a brute force
// over every prefix, and the depth pyramid's reduction against a brute-force farthest depth.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "cad2sg/render/chc.h"

using namespace cad2sg::render;

namespace {

double value(std::span<const double> p) {
    double stay = 1.0;
    for (double x : p) stay *= x;
    return double(p.size()) / (1.0 + (1.0 - stay) * double(p.size()));
}

TEST(ChcMultiquery, StayInvisibleProbabilityFollowsThePapersFit) {
    EXPECT_NEAR(chc_stay_invisible_probability(1), 0.99 - 0.7 / std::exp(1.0), 1e-12);
    EXPECT_LT(chc_stay_invisible_probability(1), chc_stay_invisible_probability(2));
    EXPECT_NEAR(chc_stay_invisible_probability(50), 0.99, 1e-9);
}

TEST(ChcMultiquery, EachGroupIsTheBestPrefixByBruteForce) {
    std::mt19937 rng(3);
    std::uniform_int_distribution<int> frames(1, 12);
    for (int trial = 0; trial < 200; ++trial) {
        std::vector<double> p(size_t(1 + trial % 97));
        for (double& x : p) x = chc_stay_invisible_probability(frames(rng));
        std::sort(p.rbegin(), p.rend());
        std::vector<uint32_t> sizes;
        chc_multiquery_sizes(p, sizes, 64);
        EXPECT_EQ(std::accumulate(sizes.begin(), sizes.end(), size_t(0)), p.size());
        size_t k = 0;
        for (uint32_t sz : sizes) {
            ASSERT_GE(sz, 1u);
            ASSERT_LE(sz, 64u);
            const std::span<const double> rest(p.data() + k, p.size() - k);
            double best = -1.0;
            size_t best_n = 0;
            for (size_t n = 1; n <= std::min<size_t>(64, rest.size()); ++n)
                if (value(rest.first(n)) > best) best = value(rest.first(n)), best_n = n;
            EXPECT_EQ(sz, best_n) << "trial " << trial << " at " << k;
            k += sz;
        }
    }
}

TEST(ChcMultiquery, NodesInvisibleLongerFormLargerGroups) {
    std::vector<double> fresh(40, chc_stay_invisible_probability(1)), old(40, chc_stay_invisible_probability(20));
    std::vector<uint32_t> a, b;
    chc_multiquery_sizes(fresh, a);
    chc_multiquery_sizes(old, b);
    EXPECT_LT(a.front(), b.front());
    EXPECT_GT(b.front(), 4u);      // p = 0.99: a group of ~10 pays off
    EXPECT_LE(a.front(), 3u);      // p = 0.73: groups stay small
}

float brute_farthest(const std::vector<float>& d, int w, int x0, int y0, int x1, int y1, bool reversed) {
    float r = reversed ? 1.0f : 0.0f;
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) r = reversed ? std::min(r, d[size_t(y * w + x)]) : std::max(r, d[size_t(y * w + x)]);
    return r;
}

// The pyramid never answers nearer than the brute-force farthest depth of the rectangle
// (conservative), and its levels are the exact reduction of the level below.
TEST(DepthPyramid, FarthestIsAConservativeBoundOfTheRectangle) {
    std::mt19937 rng(9);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (const bool reversed : {false, true}) {
        for (const auto& [w, h] : {std::pair{160, 120}, std::pair{37, 23}, std::pair{1, 9}, std::pair{64, 64}}) {
            std::vector<float> d(size_t(w * h));
            for (float& x : d) x = u(rng);
            DepthPyramid p;
            p.build(d, w, h, DepthConvention{reversed});
            EXPECT_EQ(p.level_width(p.levels() - 1), 1);
            EXPECT_EQ(p.level_height(p.levels() - 1), 1);
            EXPECT_EQ(p.at(p.levels() - 1, 0, 0), brute_farthest(d, w, 0, 0, w, h, reversed));
            for (int l = 1; l < p.levels(); ++l)
                for (int y = 0; y < p.level_height(l); ++y)
                    for (int x = 0; x < p.level_width(l); ++x) {
                        float e = reversed ? 1.0f : 0.0f;
                        for (int dy = 0; dy < 2; ++dy)
                            for (int dx = 0; dx < 2; ++dx) {
                                const int sx = std::min(2 * x + dx, p.level_width(l - 1) - 1);
                                const int sy = std::min(2 * y + dy, p.level_height(l - 1) - 1);
                                e = reversed ? std::min(e, p.at(l - 1, sx, sy)) : std::max(e, p.at(l - 1, sx, sy));
                            }
                        ASSERT_EQ(p.at(l, x, y), e);
                    }
            std::uniform_int_distribution<int> ux(0, w - 1), uy(0, h - 1);
            int tight = 0;
            for (int k = 0; k < 500; ++k) {
                int x0 = ux(rng), x1 = ux(rng), y0 = uy(rng), y1 = uy(rng);
                if (x0 > x1) std::swap(x0, x1);
                if (y0 > y1) std::swap(y0, y1);
                ++x1, ++y1;
                const float exact = brute_farthest(d, w, x0, y0, x1, y1, reversed);
                const float got = p.farthest(x0, y0, x1, y1);
                if (reversed)
                    EXPECT_LE(got, exact);
                else
                    EXPECT_GE(got, exact);
                tight += got == exact;
            }
            EXPECT_GT(tight, 0);
        }
    }
}

TEST(DepthPyramid, SinglePixelRectanglesAreExact) {
    std::vector<float> d = {0.1f, 0.9f, 0.5f, 0.3f, 0.7f, 0.2f};
    DepthPyramid p;
    p.build(d, 3, 2, DepthConvention{});
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 3; ++x) EXPECT_EQ(p.farthest(x, y, x + 1, y + 1), d[size_t(y * 3 + x)]);
    EXPECT_EQ(p.farthest(0, 0, 3, 2), 0.9f);
    EXPECT_EQ(p.farthest(-5, -5, 100, 100), 0.9f);  // clamped to the buffer
}

TEST(DepthConvention, ComparisonAndReductionFlipWithReverseZ) {
    const DepthConvention usual{false}, rev{true};
    EXPECT_EQ(usual.farther(0.2f, 0.7f), 0.7f);
    EXPECT_EQ(rev.farther(0.2f, 0.7f), 0.2f);
    EXPECT_TRUE(usual.hidden(0.8, 0.5f));
    EXPECT_FALSE(usual.hidden(0.5, 0.5f));  // a tie is not hidden (margin)
    EXPECT_TRUE(rev.hidden(0.2, 0.5f));
    EXPECT_FALSE(rev.hidden(0.5, 0.5f));
    EXPECT_FALSE(usual.hidden(0.5 + DepthConvention::kMargin / 2, 0.5f));
    // Reverse-Z: far depths are tiny (near / z); the margin is relative, so a part behind a
    // far wall is still hidden, and one within the float error of the wall is not.
    EXPECT_TRUE(rev.hidden(0.5e-7, 1e-7f));
    EXPECT_FALSE(rev.hidden(1e-7 * (1.0 - DepthConvention::kRelativeMargin / 2), 1e-7f));
    // Box depths come from the CPU's classic clip matrix (-1 = near); with reverse-Z the GL's
    // window depth of the same point is 1 minus the classic one (same near and far planes).
    EXPECT_DOUBLE_EQ(usual.window_depth(-1.0), 0.0);
    EXPECT_DOUBLE_EQ(rev.window_depth(-1.0), 1.0);
    EXPECT_DOUBLE_EQ(rev.window_depth(0.5), 0.25);
    EXPECT_DOUBLE_EQ(rev.nearer(rev.window_depth(-0.5), rev.window_depth(0.5)), rev.window_depth(-0.5));
}

}  // namespace
