// Frustum plane masks, the culling pipeline over the flat arrays, normal cones, paths.
#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <cmath>

#include "cad2sg/graph/errors.h"
#include "cad2sg/render/camera_path.h"
#include "cad2sg/render/cull.h"
#include "cad2sg/render/frustum.h"
#include "cad2sg/render/normal_cone.h"
#include "cad2sg/render/synthetic_scenes.h"
#include "box_raster_reference.h"

using namespace cad2sg;
using namespace cad2sg::render;

namespace {

using testref::simple_camera;  // eye at z = 10 looking at the origin

Aabb box(glm::dvec3 lo, glm::dvec3 hi) {
    Aabb b;
    b.extend(lo);
    b.extend(hi);
    return b;
}

}  // namespace

TEST(Frustum, BoxInsideClearsEveryPlane) {
    const Camera c = simple_camera();
    const Frustum f(projection_matrix(c, 1.0) * view_matrix(c));
    uint32_t mask = Frustum::kAllPlanes;
    EXPECT_TRUE(f.test(box({-1, -1, -1}, {1, 1, 1}), mask));
    EXPECT_EQ(mask, 0u);
}

TEST(Frustum, BoxOutsideOnePlaneIsCulled) {
    const Camera c = simple_camera();
    const Frustum f(projection_matrix(c, 1.0) * view_matrix(c));
    uint32_t mask = Frustum::kAllPlanes;
    EXPECT_FALSE(f.test(box({50, -1, -1}, {52, 1, 1}), mask));
    mask = Frustum::kAllPlanes;
    EXPECT_FALSE(f.test(box({-1, -1, 11}, {1, 1, 12}), mask));  // behind the eye
    mask = Frustum::kAllPlanes;
    EXPECT_FALSE(f.test(box({-1, -1, -200}, {1, 1, -150}), mask));  // beyond far
}

TEST(Frustum, StraddlingBoxKeepsOnlyTheCrossedPlanes) {
    const Camera c = simple_camera();
    const Frustum f(projection_matrix(c, 1.0) * view_matrix(c));
    uint32_t mask = Frustum::kAllPlanes;
    // Crosses the right plane only (x up to 20 at distance 10: tan 30 * 10 = 5.8).
    EXPECT_TRUE(f.test(box({0, -1, -1}, {20, 1, 1}), mask));
    EXPECT_EQ(mask, 1u << Frustum::Right);
}

TEST(Frustum, MaskedPlanesAreNotTested) {
    const Camera c = simple_camera();
    const Frustum f(projection_matrix(c, 1.0) * view_matrix(c));
    uint32_t mask = 0;  // a parent was inside everything
    EXPECT_TRUE(f.test(box({50, -1, -1}, {52, 1, 1}), mask));
}

TEST(CullPipeline, FrustumStageSkipsSubtreesAndStopsTestingInsidePlanes) {
    SceneBuilder b;
    const int mesh = int(b.add_mesh(make_box_mesh({1, 1, 1})));
    const uint32_t left = b.add_node(0, NodeKind::Group, "left");
    for (int k = 0; k < 5; ++k)
        b.add_node(left, NodeKind::Geometry, "l", glm::translate(glm::dmat4(1.0), glm::dvec3(-100 - k, 0, 0)), mesh);
    const uint32_t mid = b.add_node(0, NodeKind::Group, "mid");
    for (int k = 0; k < 3; ++k)
        b.add_node(mid, NodeKind::Geometry, "m", glm::translate(glm::dmat4(1.0), glm::dvec3(k - 1.0, 0, 0)), mesh);
    const Scene s = b.build();
    CullPipeline p = make_pipeline("vfc");
    p.prepare(s);
    Camera c = simple_camera();
    const FrameContext f = FrameContext::make(s, c, 100, 100);
    std::vector<uint32_t> visible;
    CullCounters cc;
    p.cull(f, visible, cc);
    EXPECT_EQ(visible.size(), 3u);
    EXPECT_EQ(cc.culled[0], 1u);          // the whole "left" subtree at once
    EXPECT_EQ(cc.nodes_visited, 1u + 1 + 1 + 3);  // root, left, mid, 3 parts
    for (uint32_t i : visible) EXPECT_EQ(s.name[i], "m");
}

TEST(CullPipeline, ParsesStageListsAndRejectsBadOnes) {
    EXPECT_EQ(make_pipeline("none").size(), 0u);
    EXPECT_EQ(make_pipeline("vfc,backface,contribution:8").name(), "vfc,backface,contribution:8");
    EXPECT_EQ(make_pipeline("contribution").name(), "contribution:4");
    EXPECT_FALSE(make_pipeline("vfc,contribution").conservative());
    EXPECT_TRUE(make_pipeline("vfc,backface").conservative());
    EXPECT_THROW((void)make_pipeline("vfc,occlusion"), UsageError);
    EXPECT_THROW((void)make_pipeline("vfc,vfc"), UsageError);
    EXPECT_THROW((void)make_pipeline("contribution:0"), UsageError);
    EXPECT_THROW((void)make_pipeline("contribution:x"), UsageError);
}

TEST(CullPipeline, ContributionStageDropsTinyParts) {
    SceneBuilder b;
    const int big = int(b.add_mesh(make_box_mesh({4, 4, 4})));
    const int tiny = int(b.add_mesh(make_box_mesh({0.001, 0.001, 0.001})));
    b.add_node(0, NodeKind::Geometry, "big", glm::dmat4(1.0), big);
    b.add_node(0, NodeKind::Geometry, "tiny", glm::translate(glm::dmat4(1.0), glm::dvec3(3, 3, 0)), tiny);
    const Scene s = b.build();
    CullPipeline p = make_pipeline("contribution:4");
    p.prepare(s);
    const FrameContext f = FrameContext::make(s, simple_camera(), 100, 100);
    std::vector<uint32_t> visible;
    CullCounters cc;
    p.cull(f, visible, cc);
    ASSERT_EQ(visible.size(), 1u);
    EXPECT_EQ(s.name[visible[0]], "big");
    EXPECT_EQ(cc.culled[0], 1u);
}

TEST(NormalCone, QuadSeenFromBehindIsBackfacing) {
    const Mesh q = make_quad_mesh(2, 2);  // faces +z
    const NormalCone c = compute_normal_cone(q);
    ASSERT_TRUE(c.valid);
    EXPECT_TRUE(cone_backfacing(c, {0, 0, -5}));
    EXPECT_TRUE(cone_backfacing(c, {3, 1, -5}));
    EXPECT_FALSE(cone_backfacing(c, {0, 0, 5}));
    // Behind the plane but beside the quad: still behind every face plane; near the plane
    // the conservative sphere test refuses.
    EXPECT_FALSE(cone_backfacing(c, {10, 0, -0.01}));
}

TEST(NormalCone, ClosedMeshesHaveNoUsefulCone) {
    EXPECT_FALSE(compute_normal_cone(make_box_mesh({1, 1, 1})).valid);
    EXPECT_FALSE(compute_normal_cone(make_sphere_mesh(1, 12)).valid);
}

TEST(NormalCone, ConeTestNeverCullsAFrontFacingTriangle) {
    // A bent strip of triangles (normals within ~40 degrees): for random eyes, whenever the
    // cone test culls, every triangle is back-facing.
    Mesh m;
    for (int k = 0; k <= 6; ++k) {
        const double a = (k - 3) * 0.12;
        m.positions.push_back(glm::vec3(float(std::sin(a) * 3), float(-1), float(std::cos(a) * 3 - 3)));
        m.positions.push_back(glm::vec3(float(std::sin(a) * 3), float(1), float(std::cos(a) * 3 - 3)));
    }
    for (uint32_t k = 0; k < 6; ++k) {
        const uint32_t a = 2 * k;
        m.indices.insert(m.indices.end(), {a, a + 2, a + 1, a + 1, a + 2, a + 3});
    }
    m.compute_bounds();
    m.ensure_primitive();
    const NormalCone c = compute_normal_cone(m);
    ASSERT_TRUE(c.valid);
    uint32_t seed = 3;
    auto rnd = [&] {
        seed = seed * 1664525u + 1013904223u;
        return double(seed >> 8) / double(1 << 24) * 20 - 10;
    };
    int culled = 0;
    for (int k = 0; k < 5000; ++k) {
        const glm::dvec3 eye{rnd(), rnd(), rnd()};
        if (!cone_backfacing(c, eye)) continue;
        ++culled;
        for (size_t t = 0; t < m.indices.size(); t += 3) {
            const glm::dvec3 a = m.positions[m.indices[t]], b2 = m.positions[m.indices[t + 1]],
                             d = m.positions[m.indices[t + 2]];
            EXPECT_LT(glm::dot(glm::cross(b2 - a, d - a), eye - a), 0.0);
        }
    }
    EXPECT_GT(culled, 100);
}

TEST(CameraPath, PassesThroughKeyframesAndIsSmooth) {
    const std::string json = R"([
        {"eye":[0,0,10], "target":[0,0,0]},
        {"eye":[10,0,0], "target":[0,0,0], "fov_y": 60},
        {"eye":[0,0,-10], "target":[0,0,0], "up":[0,1,0]}])";
    const CameraPath p = CameraPath::from_json(json, "test.json");
    EXPECT_EQ(p.keyframes().size(), 3u);
    EXPECT_NEAR(glm::length(p.sample(0.0).eye - glm::dvec3(0, 0, 10)), 0.0, 1e-12);
    EXPECT_NEAR(glm::length(p.sample(0.5).eye - glm::dvec3(10, 0, 0)), 0.0, 1e-12);
    EXPECT_NEAR(glm::length(p.sample(1.0).eye - glm::dvec3(0, 0, -10)), 0.0, 1e-12);
    EXPECT_NEAR(p.sample(0.5).fov_y_deg, 60.0, 1e-12);
    // C1 at the middle keyframe: one-sided differences agree.
    const double h = 1e-6;
    const glm::dvec3 d1 = (p.sample(0.5) .eye - p.sample(0.5 - h).eye) / h;
    const glm::dvec3 d2 = (p.sample(0.5 + h).eye - p.sample(0.5).eye) / h;
    EXPECT_LT(glm::length(d1 - d2), 1e-3 * glm::length(d1));
    // Round trip through JSON.
    const CameraPath q = CameraPath::from_json(p.to_json());
    EXPECT_NEAR(glm::length(q.sample(0.3).eye - p.sample(0.3).eye), 0.0, 1e-9);
}

TEST(CameraPath, RejectsBadFilesWithTheFileName) {
    try {
        (void)CameraPath::from_json(R"([{"eye":[0,0], "target":[0,0,0]}])", "bad.json");
        FAIL();
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("bad.json: keyframe 0: 'eye' must be [x, y, z]"), std::string::npos)
            << e.what();
    }
    EXPECT_THROW((void)CameraPath::from_json("{", "x.json"), InputError);
    EXPECT_THROW((void)CameraPath::from_json("[]", "x.json"), InputError);
    EXPECT_THROW((void)CameraPath::from_spec("spiral", Aabb{}, {0, 1, 0}), UsageError);
}

TEST(CameraPath, OrbitKeepsTheWholeSceneInView) {
    const Scene s = make_parts_scene(64);
    const CameraPath p = CameraPath::orbit(s.world_bounds[0], {0, 1, 0});
    CullPipeline vfc = make_pipeline("vfc");
    vfc.prepare(s);
    for (int k = 0; k < 20; ++k) {
        const Camera c = with_clip_planes(p.frame(k, 20), s.world_bounds[0]);
        const FrameContext f = FrameContext::make(s, c, 256, 192);
        std::vector<uint32_t> v;
        CullCounters cc;
        vfc.cull(f, v, cc);
        EXPECT_EQ(v.size(), 64u) << "frame " << k;
    }
}

// bench --path follow: the chase camera rides with the node - behind it along its (flattened)
// direction of travel, above it, looking ahead - whatever the node's rotation and pitch.
TEST(CameraPath, ChaseCameraStaysBehindAndAboveTheMovingNode) {
    const glm::dvec3 up(0, 0, 1), fwd_local(-1, 0, 0), centre_local(2.5, 0, 0);
    for (double yaw : {0.0, 0.7, 2.0, -2.9}) {
        for (double pitch : {0.0, 0.3}) {
            glm::dmat4 w = glm::translate(glm::dmat4(1.0), glm::dvec3(100, -40, 3));
            w = glm::rotate(w, yaw, up);
            w = glm::rotate(w, pitch, glm::dvec3(0, 1, 0));
            const Camera c = chase_camera(w, fwd_local, centre_local, 2.0, up);
            const glm::dvec3 centre(w * glm::dvec4(centre_local, 1.0));
            glm::dvec3 f = glm::dmat3(w) * fwd_local;
            f = glm::normalize(f - glm::dot(f, up) * up);
            EXPECT_NEAR(glm::dot(centre - c.eye, f), 5.0, 1e-9) << yaw;   // 2.5 radii behind
            EXPECT_NEAR(glm::dot(c.eye - centre, up), 1.8, 1e-9) << yaw;  // 0.9 radii above
            EXPECT_NEAR(glm::length(c.target - (centre + 2.0 * f)), 0.0, 1e-9) << yaw;
            EXPECT_EQ(c.up, up);
        }
    }
    // Moving straight up (nothing left after flattening) or a bad radius: still a camera.
    const Camera v = chase_camera(glm::dmat4(1.0), up, glm::dvec3(0), std::nan(""), up);
    EXPECT_TRUE(std::isfinite(v.eye.x) && std::isfinite(v.eye.y) && std::isfinite(v.eye.z));
    EXPECT_GT(glm::length(v.target - v.eye), 0.0);
}

TEST(CameraPath, ZoomEndsWithPartsOutsideTheFrustum) {
    const Scene s = make_parts_scene(216);
    const CameraPath p = CameraPath::zoom(s.world_bounds[0], {0, 1, 0});
    CullPipeline vfc = make_pipeline("vfc");
    vfc.prepare(s);
    std::vector<size_t> counts;
    for (int k : {0, 19}) {
        const Camera c = with_clip_planes(p.frame(k, 20), s.world_bounds[0]);
        const FrameContext f = FrameContext::make(s, c, 256, 192);
        std::vector<uint32_t> v;
        CullCounters cc;
        vfc.cull(f, v, cc);
        counts.push_back(v.size());
    }
    EXPECT_EQ(counts[0], 216u);
    EXPECT_LT(counts[1], 150u);
}
