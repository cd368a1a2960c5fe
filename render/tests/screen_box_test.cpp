// project_box: boxes in front, behind, crossing the near plane, containing the eye.
#include <gtest/gtest.h>

#include "cad2sg/render/camera.h"
#include "cad2sg/render/screen_box.h"

using namespace cad2sg;
using namespace cad2sg::render;

namespace {

constexpr int W = 200, H = 100;

// Eye at the origin looking down -z, fov 90 degrees vertically, near 1, far 100.
glm::dmat4 clip_from_world() {
    Camera c;
    c.eye = {0, 0, 0};
    c.target = {0, 0, -1};
    c.up = {0, 1, 0};
    c.fov_y_deg = 90.0;
    c.near_clip = 1.0;
    c.far_clip = 100.0;
    return projection_matrix(c, double(W) / H) * view_matrix(c);
}

Aabb box(glm::dvec3 lo, glm::dvec3 hi) {
    Aabb b;
    b.extend(lo);
    b.extend(hi);
    return b;
}

}  // namespace

TEST(ScreenBox, BoxInFrontProjectsToItsRectangle) {
    // A box at z = -10 with half-size 1: at distance 10 with tan(45) = 1 the half screen
    // height is 10 units, so 1 unit = H/20 pixels; the near face (z = -9) is the larger.
    const ScreenBox b = project_box(box({-1, -1, -11}, {1, 1, -9}), clip_from_world(), W, H);
    ASSERT_TRUE(b.visible);
    EXPECT_FALSE(b.crosses_near);
    const double px = (H / 2.0) / 9.0;  // pixels per unit at z = -9
    EXPECT_NEAR(b.min.y, H / 2.0 - px, 1e-9);
    EXPECT_NEAR(b.max.y, H / 2.0 + px, 1e-9);
    EXPECT_NEAR(b.min.x, W / 2.0 - px, 1e-9);  // aspect 2: the same pixels per unit in x
    EXPECT_NEAR(b.max.x, W / 2.0 + px, 1e-9);
    EXPECT_GT(b.min_depth, 0.0);
    EXPECT_LT(b.min_depth, 1.0);
    EXPECT_EQ(b.x0, int(std::floor(b.min.x)));
    EXPECT_EQ(b.x1, int(std::ceil(b.max.x)));
    EXPECT_GT(b.pixel_count(), 0);
}

TEST(ScreenBox, BoxBehindTheEyeIsInvisible) {
    const ScreenBox b = project_box(box({-1, -1, 5}, {1, 1, 7}), clip_from_world(), W, H);
    EXPECT_FALSE(b.visible);
    EXPECT_EQ(b.pixel_count(), 0);
}

TEST(ScreenBox, BoxBetweenEyeAndNearPlaneIsInvisible) {
    const ScreenBox b = project_box(box({-0.2, -0.2, -0.8}, {0.2, 0.2, -0.1}), clip_from_world(), W, H);
    EXPECT_FALSE(b.visible);
}

TEST(ScreenBox, BoxOutsideTheViewportIsInvisible) {
    const ScreenBox b = project_box(box({50, -1, -11}, {52, 1, -9}), clip_from_world(), W, H);
    EXPECT_FALSE(b.visible);
}

TEST(ScreenBox, BoxCrossingTheNearPlaneIsClippedNotInverted) {
    // A thin box from behind the eye to z = -5 slightly to the right of the view axis: its
    // visible part spans from the near-plane crossing (far right) to z = -5.
    const ScreenBox b = project_box(box({0.5, -0.1, -5}, {0.6, 0.1, 3}), clip_from_world(), W, H);
    ASSERT_TRUE(b.visible);
    EXPECT_TRUE(b.crosses_near);
    EXPECT_DOUBLE_EQ(b.min_depth, 0.0);
    // Left edge: x = 0.5 at z = -5 -> ndc 0.1 -> pixel 110; right edge: x = 0.6 at the
    // near plane (z = -1) -> ndc 0.6/2 (aspect) = 0.3 -> pixel 130.
    EXPECT_NEAR(b.min.x, W * (0.5 + 0.5 * 0.5 / 5.0 / 2.0), 1e-6);
    EXPECT_NEAR(b.max.x, W * (0.5 + 0.5 * 0.6 / 1.0 / 2.0), 1e-6);
    // Vertically: y = +-0.1 at the near plane -> ndc +-0.1.
    EXPECT_NEAR(b.min.y, H * (0.5 - 0.05), 1e-6);
    EXPECT_NEAR(b.max.y, H * (0.5 + 0.05), 1e-6);
}

TEST(ScreenBox, BoxCrossingTheNearPlaneFarToTheSideStaysOnItsSide) {
    // Dividing by w <= 0 would mirror the corners behind the eye to the left half.
    const ScreenBox b = project_box(box({2, -0.5, -20}, {3, 0.5, 10}), clip_from_world(), W, H);
    ASSERT_TRUE(b.visible);
    EXPECT_GE(b.min.x, W / 2.0);
}

TEST(ScreenBox, BoxContainingTheEyeCoversTheWholeViewport) {
    const ScreenBox b = project_box(box({-5, -5, -5}, {5, 5, 5}), clip_from_world(), W, H);
    ASSERT_TRUE(b.visible);
    EXPECT_TRUE(b.crosses_near);
    EXPECT_EQ(b.x0, 0);
    EXPECT_EQ(b.y0, 0);
    EXPECT_EQ(b.x1, W);
    EXPECT_EQ(b.y1, H);
    EXPECT_DOUBLE_EQ(b.min_depth, 0.0);
}

TEST(ScreenBox, SmallBoxContainingTheEyeInsideTheNearPlaneIsInvisible) {
    const ScreenBox b = project_box(box({-0.5, -0.5, -0.5}, {0.5, 0.5, 0.5}), clip_from_world(), W, H);
    EXPECT_FALSE(b.visible);
}

TEST(ScreenBox, EmptyBoxIsInvisible) {
    EXPECT_FALSE(project_box(Aabb{}, clip_from_world(), W, H).visible);
}

TEST(ScreenBox, RectangleAlwaysHoldsTheProjectedCorners) {
    // Random boxes in front of the near plane: every corner's pixel lies in the rectangle.
    const glm::dmat4 m = clip_from_world();
    uint32_t seed = 7;
    auto rnd = [&] {
        seed = seed * 1664525u + 1013904223u;
        return double(seed >> 8) / double(1 << 24);
    };
    for (int k = 0; k < 500; ++k) {
        const glm::dvec3 c{rnd() * 20 - 10, rnd() * 20 - 10, -2 - rnd() * 30};
        const glm::dvec3 e{rnd() * 3, rnd() * 3, rnd() * 0.9};
        const ScreenBox b = project_box(box(c - e, c + e), m, W, H);
        for (int i = 0; i < 8; ++i) {
            const glm::dvec4 p = m * glm::dvec4((i & 1) ? c.x + e.x : c.x - e.x, (i & 2) ? c.y + e.y : c.y - e.y,
                                                (i & 4) ? c.z + e.z : c.z - e.z, 1.0);
            const double x = (p.x / p.w * 0.5 + 0.5) * W, y = (p.y / p.w * 0.5 + 0.5) * H;
            if (x < 0 || x > W || y < 0 || y > H) continue;
            ASSERT_TRUE(b.visible);
            EXPECT_LE(b.min.x, x + 1e-9);
            EXPECT_GE(b.max.x, x - 1e-9);
            EXPECT_LE(b.min.y, y + 1e-9);
            EXPECT_GE(b.max.y, y - 1e-9);
        }
    }
}
