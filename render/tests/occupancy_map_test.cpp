// OccupancyMap (thesis 5.2 / 6.3): tile math at the window edges and on tile borders, empty,
// off-screen and 1-pixel boxes, batch claims, and a per-pixel brute-force reference.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "cad2sg/render/camera.h"
#include "cad2sg/render/occupancy_map.h"

using namespace cad2sg;
using namespace cad2sg::render;

namespace {

ScreenBox pixels(int x0, int y0, int x1, int y1) {
    ScreenBox b;
    b.x0 = x0, b.y0 = y0, b.x1 = x1, b.y1 = y1;
    b.min = {x0, y0};
    b.max = {x1, y1};
    b.visible = x1 > x0 && y1 > y0;
    return b;
}

}  // namespace

TEST(OccupancyMap, TileGridOfTheThesisResolution) {
    OccupancyMap m(1140, 755);
    EXPECT_EQ(m.tile_width(), 9);    // ceil(1140 / 128)
    EXPECT_EQ(m.tile_height(), 12);  // ceil(755 / 64)
    EXPECT_EQ(m.used_columns(), 127);
    EXPECT_EQ(m.used_rows(), 63);
    EXPECT_EQ(m.count_set(), 0);
    EXPECT_EQ(sizeof(m.words()), 1024u);
}

TEST(OccupancyMap, TileGridOfAnExactMultipleUsesEveryTile) {
    OccupancyMap m(1024, 768);
    EXPECT_EQ(m.tile_width(), 8);
    EXPECT_EQ(m.tile_height(), 12);
    EXPECT_EQ(m.used_columns(), 128);
    EXPECT_EQ(m.used_rows(), 64);
    m.set(pixels(0, 0, 1024, 768));
    EXPECT_EQ(m.count_set(), OccupancyMap::kColumns * OccupancyMap::kRows);
}

TEST(OccupancyMap, TinyWindowHasOnePixelTiles) {
    OccupancyMap m(3, 2);
    EXPECT_EQ(m.tile_width(), 1);
    EXPECT_EQ(m.tile_height(), 1);
    EXPECT_EQ(m.used_columns(), 3);
    EXPECT_EQ(m.used_rows(), 2);
    m.set(pixels(0, 0, 3, 2));
    EXPECT_EQ(m.count_set(), 6);
}

TEST(OccupancyMap, PixelAtTheTopRightWindowCornerSetsThePartialEdgeTile) {
    OccupancyMap m(1140, 755);
    m.set(pixels(1139, 754, 1140, 755));
    EXPECT_EQ(m.count_set(), 1);
    EXPECT_TRUE(m.tile(126, 62));  // 1139 / 9 = 126, 754 / 12 = 62
    EXPECT_FALSE(m.tile(127, 63));
    EXPECT_FALSE(m.touches_unset(pixels(1139, 754, 1140, 755)));
    // The partial edge tile holds pixels 1134..1139 x 744..754: all of them are covered by it.
    EXPECT_FALSE(m.touches_unset(pixels(1134, 744, 1140, 755)));
    EXPECT_TRUE(m.touches_unset(pixels(1133, 744, 1140, 755)));
}

TEST(OccupancyMap, RangesPastTheWindowAreClampedAndNeverReachUnusedTiles) {
    OccupancyMap m(1140, 755);
    m.set(pixels(1100, 700, 5000, 5000));
    EXPECT_FALSE(m.tile(127, 10));
    for (int r = 0; r < OccupancyMap::kRows; ++r) EXPECT_FALSE(m.tile(127, r));
    for (int c = 0; c < OccupancyMap::kColumns; ++c) EXPECT_FALSE(m.tile(c, 63));
    EXPECT_FALSE(m.touches_unset(pixels(1100, 700, 5000, 5000)));
    m.set(pixels(-50, -50, 3, 3));
    EXPECT_TRUE(m.tile(0, 0));
    EXPECT_EQ(m.count_set(), (1139 / 9 - 1100 / 9 + 1) * (754 / 12 - 700 / 12 + 1) + 1);
}

TEST(OccupancyMap, BoxesOnTileBordersTouchOnlyTheirOwnTiles) {
    OccupancyMap m(1024, 768);  // 8 x 12 tiles
    // Pixels [8, 16) x [12, 24) are exactly tile (1, 1).
    m.set(pixels(8, 12, 16, 24));
    EXPECT_EQ(m.count_set(), 1);
    EXPECT_TRUE(m.tile(1, 1));
    // One pixel more on any side reaches a neighbour.
    EXPECT_FALSE(m.touches_unset(pixels(8, 12, 16, 24)));
    EXPECT_TRUE(m.touches_unset(pixels(7, 12, 16, 24)));
    EXPECT_TRUE(m.touches_unset(pixels(8, 11, 16, 24)));
    EXPECT_TRUE(m.touches_unset(pixels(8, 12, 17, 24)));
    EXPECT_TRUE(m.touches_unset(pixels(8, 12, 16, 25)));
    // Word borders: tiles 31 and 32 are in different words of one row.
    m.clear();
    m.set(pixels(31 * 8, 0, 33 * 8, 12));
    EXPECT_TRUE(m.tile(31, 0));
    EXPECT_TRUE(m.tile(32, 0));
    EXPECT_EQ(m.count_set(), 2);
    EXPECT_EQ(m.words()[0], 1u << 31);
    EXPECT_EQ(m.words()[1], 1u);
}

TEST(OccupancyMap, EmptyAndOffscreenBoxesTouchNothing) {
    OccupancyMap m(640, 480);
    ScreenBox invisible;  // default: not visible
    m.set(invisible);
    m.set(pixels(10, 10, 10, 20));   // zero width
    m.set(pixels(700, 10, 800, 20));  // right of the window
    m.set(pixels(-30, -30, 0, 0));   // below-left
    EXPECT_EQ(m.count_set(), 0);
    EXPECT_FALSE(m.touches_unset(invisible));
    EXPECT_FALSE(m.all_set(invisible));
    EXPECT_FALSE(m.claim_if_free(invisible));
    EXPECT_FALSE(m.touches_unset(pixels(700, 10, 800, 20)));
}

TEST(OccupancyMap, OnePixelBoxSetsOneTile) {
    OccupancyMap m(640, 480);  // 5 x 8 tiles
    m.set(pixels(637, 0, 638, 1));
    EXPECT_EQ(m.count_set(), 1);
    EXPECT_TRUE(m.tile(127, 0));
    EXPECT_TRUE(m.all_set(pixels(635, 0, 640, 8)));
    EXPECT_TRUE(m.touches_unset(pixels(634, 0, 640, 8)));
}

TEST(OccupancyMap, ProjectedBoxOfADrawnPartCoversItself) {
    Camera c;
    c.eye = {0, 0, 5};
    c.target = {0, 0, 0};
    c.near_clip = 0.1;
    c.far_clip = 50;
    const glm::dmat4 m4 = projection_matrix(c, 800.0 / 600.0) * view_matrix(c);
    Aabb part;
    part.extend(glm::dvec3(-0.3, -0.2, -0.1));
    part.extend(glm::dvec3(0.4, 0.25, 0.2));
    const ScreenBox b = project_box(part, m4, 800, 600);
    ASSERT_TRUE(b.visible);
    OccupancyMap m(800, 600);
    EXPECT_TRUE(m.touches_unset(b));
    m.set(b);
    EXPECT_FALSE(m.touches_unset(b));
    EXPECT_TRUE(m.all_set(b));
    // A box behind it with a smaller footprint is a candidate for a query, not drawn at once.
    Aabb behind;
    behind.extend(glm::dvec3(-0.1, -0.05, -3));
    behind.extend(glm::dvec3(0.1, 0.05, -2.5));
    EXPECT_FALSE(m.touches_unset(project_box(behind, m4, 800, 600)));
}

TEST(OccupancyMap, ClaimIfFreeKeepsTheBoxesOfABatchDisjoint) {
    OccupancyMap m(1140, 755);
    EXPECT_TRUE(m.claim_if_free(pixels(0, 0, 100, 100)));
    const int after_first = m.count_set();
    EXPECT_FALSE(m.claim_if_free(pixels(99, 99, 200, 200)));  // shares a tile
    EXPECT_EQ(m.count_set(), after_first);                    // a refused claim sets nothing
    // Pixel 100 is in the last tile of the first box (tiles of 9 pixels: 99..107): refused too.
    EXPECT_FALSE(m.claim_if_free(pixels(100, 0, 150, 50)));
    EXPECT_TRUE(m.claim_if_free(pixels(108, 0, 150, 50)));
    m.clear();
    EXPECT_EQ(m.count_set(), 0);
    EXPECT_TRUE(m.claim_if_free(pixels(99, 99, 200, 200)));
}

TEST(OccupancyMap, AgreesWithAPerPixelReferenceOnRandomBoxes) {
    std::mt19937 rng(12);
    const int sizes[][2] = {{1140, 755}, {800, 600}, {97, 61}, {1920, 1080}, {5, 300}};
    for (const auto& wh : sizes) {
        const int W = wh[0], H = wh[1];
        OccupancyMap m(W, H);
        const int tw = (W + 127) / 128, th = (H + 63) / 64;
        // Reference: the tile of every pixel, and per tile whether any set box covered one of
        // its pixels.
        std::vector<char> tile_set(128 * 64, 0);
        auto random_box = [&] {
            std::uniform_int_distribution<int> px(-W / 4, W + W / 4), py(-H / 4, H + H / 4);
            std::uniform_int_distribution<int> len(0, 40);
            const int x0 = px(rng), y0 = py(rng);
            const bool small = rng() % 2;
            const int x1 = x0 + (small ? len(rng) : int(rng() % unsigned(W))),
                      y1 = y0 + (small ? len(rng) : int(rng() % unsigned(H)));
            return pixels(x0, y0, x1, y1);
        };
        auto ref_touches_unset = [&](const ScreenBox& b) {
            for (int y = std::max(b.y0, 0); y < std::min(b.y1, H); ++y)
                for (int x = std::max(b.x0, 0); x < std::min(b.x1, W); ++x)
                    if (!tile_set[(y / th) * 128 + x / tw]) return true;
            return false;
        };
        auto ref_set = [&](const ScreenBox& b) {
            for (int y = std::max(b.y0, 0); y < std::min(b.y1, H); ++y)
                for (int x = std::max(b.x0, 0); x < std::min(b.x1, W); ++x)
                    tile_set[(y / th) * 128 + x / tw] = 1;
        };
        int answered_unset = 0, answered_set = 0;
        for (int round = 0; round < 4; ++round) {
            m.clear();
            std::fill(tile_set.begin(), tile_set.end(), 0);
            for (int k = 0; k < 60; ++k) {
                const ScreenBox b = random_box();
                const bool ref = ref_touches_unset(b);
                ASSERT_EQ(m.touches_unset(b), ref) << W << "x" << H << " box " << b.x0 << ","
                                                   << b.y0 << "-" << b.x1 << "," << b.y1;
                (ref ? answered_unset : answered_set)++;
                if (rng() % 3 == 0) {
                    // claim: succeeds iff no tile the box touches is set
                    bool any_set = false, any_pixel = false;
                    for (int y = std::max(b.y0, 0); y < std::min(b.y1, H); ++y)
                        for (int x = std::max(b.x0, 0); x < std::min(b.x1, W); ++x)
                            any_pixel = true, any_set |= tile_set[(y / th) * 128 + x / tw] != 0;
                    const bool claimed = m.claim_if_free(b);
                    ASSERT_EQ(claimed, any_pixel && !any_set);
                    if (claimed) ref_set(b);
                } else {
                    m.set(b);
                    ref_set(b);
                }
                int ref_count = 0;
                for (char t : tile_set) ref_count += t;
                ASSERT_EQ(m.count_set(), ref_count);
            }
        }
        // Both answers occurred: the comparison exercised both branches.
        EXPECT_GT(answered_unset, 10) << W << "x" << H;
        EXPECT_GT(answered_set, 10) << W << "x" << H;
    }
}
