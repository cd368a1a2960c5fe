// The CPU Hi-Z pyramid's build paths (chc.h's DepthPyramid, hiz.cpp): the vectorized reduction
// against a plain reference of the clamped 2x2 farthest reduction, and the incremental rebuild
// (DepthPyramid::update, hiz.cpp's rebuilds after phase-2 draws) against a full build of the
// same buffer, bit for bit, in both depth conventions.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "cad2sg/render/chc.h"

using namespace cad2sg::render;

namespace {

/// Level l + 1 texel (x, y) = the farthest of level l's (2x .. min(2x + 1, w - 1), 2y ..
/// min(2y + 1, h - 1)): the reduction written out plainly, level by level.
std::vector<std::vector<float>> reference_levels(const std::vector<float>& depth, int w, int h, DepthConvention dc) {
    std::vector<std::vector<float>> levels{depth};
    while (w > 1 || h > 1) {
        const int lw = (w + 1) / 2, lh = (h + 1) / 2;
        const std::vector<float>& b = levels.back();
        std::vector<float> l(size_t(lw) * size_t(lh));
        for (int y = 0; y < lh; ++y)
            for (int x = 0; x < lw; ++x) {
                float r = b[size_t(2 * y) * size_t(w) + size_t(2 * x)];
                for (int yy = 2 * y; yy <= std::min(2 * y + 1, h - 1); ++yy)
                    for (int xx = 2 * x; xx <= std::min(2 * x + 1, w - 1); ++xx)
                        r = dc.farther(r, b[size_t(yy) * size_t(w) + size_t(xx)]);
                l[size_t(y) * size_t(lw) + size_t(x)] = r;
            }
        levels.push_back(std::move(l));
        w = lw;
        h = lh;
    }
    return levels;
}

void expect_levels(const DepthPyramid& p, const std::vector<std::vector<float>>& want, const char* what) {
    ASSERT_EQ(p.levels(), int(want.size())) << what;
    for (int l = 0; l < p.levels(); ++l)
        for (int y = 0; y < p.level_height(l); ++y)
            for (int x = 0; x < p.level_width(l); ++x)
                ASSERT_EQ(p.at(l, x, y), want[size_t(l)][size_t(y) * size_t(p.level_width(l)) + size_t(x)])
                    << what << " level " << l << " texel " << x << "," << y;
}

/// What a draw does to a depth buffer: inside a rectangle, every pixel gets the nearer of its
/// depth and the drawn one (depth only gets nearer during a frame).
void draw_rect(std::vector<float>& d, int w, int x0, int y0, int x1, int y1, DepthConvention dc, std::mt19937& rng) {
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    const float base = u(rng);
    for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
            const float v = std::clamp(base + 0.01f * u(rng), 0.0f, 1.0f);
            float& p = d[size_t(y) * size_t(w) + size_t(x)];
            p = float(dc.nearer(p, v));
        }
}

TEST(HizPyramid, BuildEqualsThePlainReductionOnOddSizes) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (const bool reversed : {false, true}) {
        const DepthConvention dc{reversed};
        DepthPyramid p;
        for (const auto& [w, h] : {std::pair{800, 600}, {37, 23}, {1, 9}, {9, 1}, {1, 1}, {33, 65}, {2, 3}, {37, 23}}) {
            std::vector<float> d(size_t(w) * size_t(h));
            for (float& x : d) x = u(rng);
            p.build(d, w, h, dc);  // the same object across sizes: its storage is reused
            expect_levels(p, reference_levels(d, w, h, dc), reversed ? "reversed" : "classic");
        }
    }
}

// Random draws of random rectangles, each followed by an incremental rebuild over exactly the
// drawn rectangle (sometimes grown by a pixel, clamped, or reaching past the buffer as a screen
// box may): after every one the levels equal a full build of the same buffer.
TEST(HizPyramid, IncrementalRebuildEqualsAFullBuildAfterRandomDraws) {
    std::mt19937 rng(12);
    for (const bool reversed : {false, true}) {
        const DepthConvention dc{reversed};
        for (const auto& [w, h] : {std::pair{160, 120}, {37, 23}, {1, 9}, {9, 1}, {33, 65}}) {
            std::vector<float> d(size_t(w) * size_t(h), dc.farthest());
            DepthPyramid inc;
            inc.build(d, w, h, dc);
            std::uniform_int_distribution<int> ux(-3, w + 2), uy(-3, h + 2);
            for (int k = 0; k < 40; ++k) {
                int x0 = ux(rng), x1 = ux(rng), y0 = uy(rng), y1 = uy(rng);
                if (x0 > x1) std::swap(x0, x1);
                if (y0 > y1) std::swap(y0, y1);
                ++x1;
                ++y1;
                const int cx0 = std::max(0, x0), cy0 = std::max(0, y0), cx1 = std::min(w, x1), cy1 = std::min(h, y1);
                if (cx1 > cx0 && cy1 > cy0) draw_rect(d, w, cx0, cy0, cx1, cy1, dc, rng);
                // The rectangle's depth as a read-back gives it (pixels outside the buffer: any value).
                std::vector<float> rect(size_t(x1 - x0) * size_t(y1 - y0), 0.5f);
                for (int y = cy0; y < cy1; ++y)
                    for (int x = cx0; x < cx1; ++x)
                        rect[size_t(y - y0) * size_t(x1 - x0) + size_t(x - x0)] = d[size_t(y) * size_t(w) + size_t(x)];
                inc.update(x0, y0, x1, y1, rect);
                DepthPyramid full;
                full.build(d, w, h, dc);
                ASSERT_EQ(inc.levels(), full.levels());
                for (int l = 0; l < full.levels(); ++l)
                    for (int y = 0; y < full.level_height(l); ++y)
                        for (int x = 0; x < full.level_width(l); ++x)
                            ASSERT_EQ(inc.at(l, x, y), full.at(l, x, y))
                                << (reversed ? "reversed " : "classic ") << w << "x" << h << " draw " << k << " level "
                                << l << " texel " << x << "," << y;
            }
        }
    }
}

// begin_build + reduce (the read-back straight into level 0) is build().
TEST(HizPyramid, BuildInPlaceEqualsBuild) {
    std::mt19937 rng(13);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    const DepthConvention dc{true};
    std::vector<float> d(size_t(81) * 47);
    for (float& x : d) x = u(rng);
    DepthPyramid a, b;
    a.build(d, 81, 47, dc);
    const std::span<float> l0 = b.begin_build(81, 47, dc);
    ASSERT_EQ(l0.size(), d.size());
    std::copy(d.begin(), d.end(), l0.begin());
    b.reduce();
    expect_levels(b, reference_levels(d, 81, 47, dc), "in place");
    expect_levels(a, reference_levels(d, 81, 47, dc), "build");
}

}  // namespace
