// The frame runner and the occlusion techniques on it: `--cull` parsing, pixel-exactness of
// every conservative technique against --cull none on random views (inside boxes, across the
// near plane, far from the origin), the query-box inflation, the oracle against a slow
// per-part reference, and the aggressive oq:N's error bound.
#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <random>

#include "cad2sg/graph/errors.h"
#include "cad2sg/render/camera_path.h"
#include "cad2sg/render/context.h"
#include "cad2sg/render/frame_runner.h"
#include "cad2sg/render/oracle.h"
#include "cad2sg/render/renderer.h"
#include "cad2sg/render/synthetic_scenes.h"
#include "gl_test_support.h"

using namespace cad2sg;
using namespace cad2sg::render;

namespace {

TEST(CullSpec, AcceptsValidCombinationsAndRejectsInvalidOnes) {
    EXPECT_NO_THROW(validate_cull_spec("none"));
    EXPECT_NO_THROW(validate_cull_spec("vfc,backface,oq"));
    EXPECT_NO_THROW(validate_cull_spec("vfc,oq:16"));
    EXPECT_NO_THROW(validate_cull_spec("vfc,oqany"));
    EXPECT_NO_THROW(validate_cull_spec("vfc,stencil"));
    EXPECT_NO_THROW(validate_cull_spec("vfc,oracle"));
    EXPECT_NO_THROW(validate_cull_spec("vfc,f2b"));
    EXPECT_NO_THROW(validate_cull_spec("vfc,zread"));
    EXPECT_NO_THROW(validate_cull_spec("vfc,odt"));
    EXPECT_NO_THROW(validate_cull_spec("vfc,odt,oqany"));
    EXPECT_NO_THROW(validate_cull_spec("vfc,chc++"));
    EXPECT_NO_THROW(validate_cull_spec("vfc,backface,chc++,oqany"));
    EXPECT_NO_THROW(validate_cull_spec("vfc,hiz"));
    EXPECT_NO_THROW(validate_cull_spec("vfc,hiz:gpu"));
    EXPECT_NO_THROW(validate_cull_spec("hiz:readback"));
    EXPECT_THROW(validate_cull_spec("hiz:fast"), UsageError);
    EXPECT_THROW(validate_cull_spec("hiz,oq"), UsageError);       // hiz tests with its pyramid
    EXPECT_THROW(validate_cull_spec("chc++,odt"), UsageError);    // two traversals
    EXPECT_THROW(validate_cull_spec("chc++:2"), UsageError);
    EXPECT_NO_THROW(validate_cull_spec("vfc,chc++:sync"));
    EXPECT_THROW(validate_cull_spec("vfc,hiz", false), UsageError);  // needs GL
    EXPECT_THROW(validate_cull_spec("odt,oracle"), UsageError);   // two traversals
    EXPECT_NO_THROW(validate_cull_spec("vfc", false));
    EXPECT_THROW(validate_cull_spec("vfc,oq", false), UsageError);       // needs GL
    EXPECT_THROW(validate_cull_spec("oq,oqany"), UsageError);            // two tests
    EXPECT_THROW(validate_cull_spec("oracle,oq"), UsageError);           // the oracle tests nothing
    EXPECT_THROW(validate_cull_spec("oq:-1"), UsageError);
    EXPECT_THROW(validate_cull_spec("oq:"), UsageError);
    EXPECT_THROW(validate_cull_spec("oqany:3"), UsageError);
    EXPECT_THROW(validate_cull_spec("vfc,vfc"), UsageError);
    EXPECT_THROW(validate_cull_spec("occlusion"), UsageError);
    EXPECT_THROW(validate_cull_spec("contribution:0"), UsageError);
    EXPECT_NE(cull_spec_help().find("oqany"), std::string::npos);
}

TEST(CullSpec, RunnerNamesAreNormalized) {
    const Scene s = make_parts_scene(8);
    FrameRunner a(s, nullptr, "vfc,backface");
    EXPECT_EQ(a.name(), "vfc,backface");
    EXPECT_EQ(a.traversal_name(), "preorder");
    EXPECT_TRUE(a.conservative());
    FrameRunner b(s, nullptr, "none");
    EXPECT_EQ(b.name(), "none");
    FrameRunner c(s, nullptr, "contribution");
    EXPECT_FALSE(c.conservative());
}

TEST(FrameRunner, CullOnlyRunDrawsWhatThePipelineKeeps) {
    const Scene s = make_parts_scene(200);
    const Camera cam = with_clip_planes(CameraPath::orbit(s.world_bounds[0], {0, 1, 0}).sample(0.3), s.world_bounds[0]);
    const FrameContext f = FrameContext::make(s, cam, 320, 240);
    CullPipeline p = make_pipeline("vfc");
    p.prepare(s);
    std::vector<uint32_t> expect;
    CullCounters cc;
    p.cull(f, expect, cc);
    FrameRunner r(s, nullptr, "vfc");
    const FrameStats st = r.run(f);
    EXPECT_EQ(r.drawn(), expect);
    EXPECT_EQ(st.parts_drawn, expect.size());
    EXPECT_EQ(st.nodes_visited, cc.nodes_visited);
    EXPECT_EQ(st.culled, cc.culled);
}

class RunnerGl : public testref::GlSuite<RunnerGl> {};

/// Random cameras: anywhere in (and around) the scene box, inside part boxes, and just in
/// front of / behind a part's box face so the box crosses the near plane.
std::vector<Camera> random_views(const Scene& s, int n, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const Aabb b = s.world_bounds[0];
    const glm::dvec3 size = b.size();
    std::vector<uint32_t> parts;
    for (uint32_t i = 0; i < s.node_count(); ++i)
        if (s.kind[i] == NodeKind::Geometry && s.mesh[i] >= 0) parts.push_back(i);
    std::vector<Camera> cams;
    for (int k = 0; k < n; ++k) {
        Camera c;
        const int mode = k % 3;
        auto in_box = [&](const Aabb& a, double grow) {
            const glm::dvec3 g = a.size() * grow;
            return a.min - g + (a.size() + 2.0 * g) * glm::dvec3(u(rng), u(rng), u(rng));
        };
        if (mode == 0) {
            c.eye = in_box(b, 0.3);
        } else {
            const Aabb& pb = s.world_bounds[parts[size_t(u(rng) * double(parts.size())) % parts.size()]];
            c.eye = in_box(pb, mode == 1 ? 0.0 : 0.02);
            if (mode == 2) {  // onto a face of the box, a hair outside or inside
                const int axis = int(u(rng) * 3.0) % 3;
                c.eye[axis] = (u(rng) < 0.5 ? pb.min[axis] : pb.max[axis]) + (u(rng) - 0.5) * 1e-3 * (size[axis] + 1e-9);
            }
        }
        c.target = in_box(b, 0.0);
        if (glm::length(c.target - c.eye) < 1e-6 * glm::length(size)) c.target = c.eye + glm::dvec3(1, 0.1, 0.2);
        c.fov_y_deg = 30.0 + 60.0 * u(rng);
        cams.push_back(with_clip_planes(c, b));
    }
    return cams;
}

struct ExactnessReport {
    int views = 0;
    int64_t diff = 0;
    int differing_views = 0;
    uint64_t queries = 0, occluded = 0;
    uint64_t parts_none = 0, parts = 0;
    uint64_t missed = 0;  ///< parts the oracle calls visible that the technique did not draw
    int64_t ties = 0;     ///< reference pixels at exact depth ties (not compared)
};

/// Every view: --cull none into its own framebuffer, then `spec` into another; counts the
/// pixels that differ.
ExactnessReport compare_with_none(const Scene& s, const std::string& spec, const std::vector<Camera>& cams, int w,
                                  int h) {
    SceneRenderer r(s);
    Framebuffer ref_fb(w, h), fb(w, h);
    FrameRunner none(s, &r, "none"), run(s, &r, spec);
    VisibilityOracle oracle(r, w, h);
    std::vector<uint32_t> all, vis;
    for (uint32_t i = 0; i < s.node_count(); ++i)
        if (s.kind[i] == NodeKind::Geometry && s.mesh[i] >= 0) all.push_back(i);
    std::vector<uint8_t> drawn(s.node_count());
    ExactnessReport rep;
    int frame = 0;
    for (const Camera& cam : cams) {
        FrameContext f = FrameContext::make(s, cam, w, h);
        f.frame = frame++;
        const testref::NoneReference ref = testref::render_none_reference(none, r, ref_fb, f);
        rep.parts_none += ref.stats.parts_drawn;
        fb.bind();
        const FrameStats st = run.run(f);
        const Image img = fb.read();
        int64_t ties = 0;
        const int64_t d = count_differing_pixels_except_ties(img, ref.first, ref.last, &ties);
        rep.ties += ties;
        vis.clear();
        oracle.compute(f, all, vis);
        std::fill(drawn.begin(), drawn.end(), 0);
        for (uint32_t p : run.drawn()) drawn[p] = 1;
        uint64_t missed = 0;
        for (uint32_t p : vis) missed += !drawn[p];
        rep.missed += missed;
        if (d > 0 && std::getenv("CAD2SG_DEBUG_EXACT"))
            std::printf("  view %d: %lld px differ, %llu visible parts missed, eye (%g %g %g) near %g\n", f.frame,
                        (long long)d, (unsigned long long)missed, cam.eye.x, cam.eye.y, cam.eye.z, cam.near_clip);
        rep.diff += d;
        rep.differing_views += d > 0;
        rep.queries += st.queries;
        rep.occluded += st.queries_occluded;
        rep.parts += st.parts_drawn;
        ++rep.views;
    }
    return rep;
}

/// A parts scene with a few transparent parts (never occluders) and one far from the origin.
Scene test_scene(int parts) {
    Scene s = make_parts_scene(parts);
    Material glass;
    glass.name = "glass";
    glass.base_color = {0.4f, 0.8f, 0.5f};
    glass.opacity = 0.5f;
    s.materials.push_back(glass);
    int k = 0;
    for (uint32_t i = 0; i < s.node_count(); ++i)
        if (s.kind[i] == NodeKind::Geometry && s.mesh[i] >= 0 && ++k % 11 == 0)
            s.material_override[i] = int32_t(s.materials.size() - 1);
    return s;
}

TEST_F(RunnerGl, ConservativeTechniquesArePixelIdenticalToNoCulling) {
    const Scene parts = test_scene(300);
    const Scene city = make_city_scene(5);
    const std::vector<Camera> vp = random_views(parts, 48, 7), vc = random_views(city, 48, 11);
    for (const char* spec : {"oq", "vfc,backface,oqany", "vfc,stencil", "vfc,zread", "vfc,odt", "vfc,backface,odt,oqany",
                             "vfc,f2b", "vfc,backface,oracle", "vfc,oq,om,sdb", "vfc,backface,oqany,tc,sdb:4",
                             "vfc,chc++", "vfc,backface,chc++,oqany", "chc++:sync,stencil", "vfc,chc++:sync", "vfc,hiz", "hiz",
                             "vfc,hiz:gpu", "vfc,oracle:box"}) {
        for (int which = 0; which < 2; ++which) {
            const Scene& s = which ? city : parts;
            const ExactnessReport r = compare_with_none(s, spec, which ? vc : vp, 80, 60);
            std::printf("%-22s %s: %d views, %lld px differ (%d views; %lld tie px), %llu queries (%llu occluded), "
                        "parts %llu/%llu\n",
                        spec, which ? "city " : "parts", r.views, (long long)r.diff, r.differing_views, (long long)r.ties,
                        (unsigned long long)r.queries, (unsigned long long)r.occluded, (unsigned long long)r.parts,
                        (unsigned long long)r.parts_none);
            EXPECT_EQ(r.diff, 0) << spec << (which ? " city" : " parts");
            EXPECT_EQ(r.missed, 0u) << spec << (which ? " city" : " parts");
        }
    }
}

// Oriented query boxes (Frame::query_obb): a thin rod turned 45 degrees right behind a wall
// turned the same way. The rod's world AABB is a 3.5 m square that shows around the narrow
// wall; its own box under its world matrix does not. oq tests the oriented box: the rod is
// culled, and the image is the one of --cull none.
TEST_F(RunnerGl, OrientedQueryBoxHidesARotatedPartItsWorldBoxWouldNot) {
    SceneBuilder b("obb");
    const int wall = int(b.add_mesh(make_box_mesh({7.0, 0.8, 0.2})));
    const int rod = int(b.add_mesh(make_box_mesh({5.0, 0.1, 0.1})));
    const glm::dmat4 turn = glm::rotate(glm::dmat4(1.0), std::numbers::pi / 4.0, glm::dvec3(0, 0, 1));
    b.add_node(0, NodeKind::Geometry, "wall", turn, wall);
    const uint32_t rod_node =
        b.add_node(0, NodeKind::Geometry, "rod", glm::translate(glm::dmat4(1.0), glm::dvec3(0, 0, -1)) * turn, rod);
    const Scene s = b.build("synthetic:obb");
    Camera cam;
    cam.eye = {0, 0, 10};
    cam.target = {0, 0, 0};
    cam.up = {0, 1, 0};
    cam.fov_y_deg = 40;
    cam = with_clip_planes(cam, s.world_bounds[0]);
    SceneRenderer r(s);
    Framebuffer fb(160, 120);
    fb.bind();
    FrameContext f = FrameContext::make(s, cam, 160, 120);
    FrameRunner oq(s, &r, "vfc,oq");
    const FrameStats st = oq.run(f);
    EXPECT_EQ(st.parts_drawn, 1u);  // the wall only
    EXPECT_GE(st.queries_occluded, 1u);
    // The rod's world AABB, tested against the same depth (the wall drawn), shows.
    const Aabb q = inflate_query_box(s.world_bounds[rod_node], cam.eye, 0.0, cam.fov_y_deg, 120);
    const QueryTicket t = r.query_boxes(f, std::span<const Aabb>(&q, 1), QueryKind::SamplesPassed);
    EXPECT_GT(r.query_result(t), 0u);
    const ExactnessReport e = compare_with_none(s, "vfc,oq", {cam}, 160, 120);
    EXPECT_EQ(e.diff, 0);
    EXPECT_EQ(e.missed, 0u);
}

TEST_F(RunnerGl, QueriesCullSomethingOnAnOccludedScene) {
    // The city from street level: most buildings hide behind the first rows.
    const Scene city = make_city_scene(6);
    const CameraPath walk = CameraPath::walk(city.world_bounds[0], {0, 1, 0});
    std::vector<Camera> cams;
    for (int i = 0; i < 6; ++i) cams.push_back(with_clip_planes(walk.frame(i, 6), city.world_bounds[0]));
    const ExactnessReport r = compare_with_none(city, "vfc,oq", cams, 160, 120);
    EXPECT_EQ(r.diff, 0);
    EXPECT_GT(r.occluded, 0u);
    EXPECT_LT(r.parts, r.parts_none);
}

// The box bound (oracle:box) lies between the exact set and any query method's: a box that
// shows against the final depth shows against the partial depth a front-to-back oq walk
// tests it with (and a hidden parent hides its children's boxes, which it holds), and every
// part that shows has a box that shows.
TEST_F(RunnerGl, OracleBoxBoundLiesBetweenTheOracleAndOcclusionQueries) {
    const Scene city = make_city_scene(6);
    const CameraPath walk = CameraPath::walk(city.world_bounds[0], {0, 1, 0});
    SceneRenderer r(city);
    Framebuffer fb(160, 120);
    fb.bind();
    FrameRunner oracle(city, &r, "vfc,oracle"), box(city, &r, "vfc,oracle:box"),
        oq(city, &r, "vfc,oq");
    uint64_t exact_sum = 0, box_sum = 0, oq_sum = 0;
    for (int i = 0; i < 6; ++i) {
        FrameContext f = FrameContext::make(
            city, with_clip_planes(walk.frame(i, 6), city.world_bounds[0]), 160, 120);
        f.frame = i;
        const uint64_t e = oracle.run(f).parts_drawn, b = box.run(f).parts_drawn,
                       q = oq.run(f).parts_drawn;
        EXPECT_LE(e, b) << "frame " << i;
        EXPECT_LE(b, q) << "frame " << i;
        exact_sum += e;
        box_sum += b;
        oq_sum += q;
    }
    EXPECT_LT(exact_sum, box_sum);  // boxes cost parts on a city walk (facades hide parts of boxes)
    EXPECT_GT(exact_sum, 0u);
}

// CHC++ and two-phase Hi-Z keep last frame's visibility: on coherent camera paths (a walk
// through the city and an orbit of the parts, small steps) that state is used, must still give
// the image of --cull none on every frame, and must cull (fewer parts drawn). A jump back to
// the path's start (temporal coherence broken) is included.
TEST_F(RunnerGl, ChcAndHizArePixelIdenticalOnCoherentPathsAndCull) {
    const Scene city = make_city_scene(6);
    const Scene parts = test_scene(300);
    const CameraPath walk = CameraPath::walk(city.world_bounds[0], {0, 1, 0});
    const CameraPath orbit = CameraPath::orbit(parts.world_bounds[0], {0, 1, 0});
    std::vector<Camera> cw, co;
    for (int i = 0; i < 30; ++i) {
        const int k = i < 24 ? i : i - 24;  // the last 6 frames jump back to the start
        cw.push_back(with_clip_planes(walk.frame(k, 60), city.world_bounds[0]));
        co.push_back(with_clip_planes(orbit.frame(k, 60), parts.world_bounds[0]));
    }
    for (const char* spec : {"vfc,chc++", "vfc,chc++:sync", "vfc,hiz", "vfc,hiz:gpu"}) {
        const ExactnessReport w = compare_with_none(city, spec, cw, 160, 120);
        const ExactnessReport o = compare_with_none(parts, spec, co, 160, 120);
        std::printf("%-10s city walk: %lld px differ, %llu queries (%llu occluded), parts %llu/%llu; parts orbit: "
                    "%lld px differ, parts %llu/%llu\n",
                    spec, (long long)w.diff, (unsigned long long)w.queries, (unsigned long long)w.occluded,
                    (unsigned long long)w.parts, (unsigned long long)w.parts_none, (long long)o.diff,
                    (unsigned long long)o.parts, (unsigned long long)o.parts_none);
        EXPECT_EQ(w.diff, 0) << spec;
        EXPECT_EQ(w.missed, 0u) << spec;
        EXPECT_EQ(o.diff, 0) << spec;
        EXPECT_EQ(o.missed, 0u) << spec;
        EXPECT_GT(w.occluded, 0u) << spec;
        EXPECT_LT(w.parts, w.parts_none) << spec;
    }
}

// CHC++'s re-query of visible leaves grows with their visible history (chc.cpp): on a still
// view, a leaf found visible in frame 0 (from the i-queue) is asked again in frame 1, then it
// skips min(visible results in a row, 2-4) frames; so frame 1 queries every leaf frame 0 found
// visible, and later frames far fewer. The v-queue batches those queries: the image stays the
// one of --cull none on every frame.
TEST_F(RunnerGl, ChcRequeryIntervalGrowsWithTheVisibleHistory) {
    const Scene city = make_city_scene(6);
    const CameraPath walk = CameraPath::walk(city.world_bounds[0], {0, 1, 0});
    const Camera cam = with_clip_planes(walk.frame(3, 8), city.world_bounds[0]);
    std::vector<Camera> still(14, cam);
    SceneRenderer r(city);
    Framebuffer fb(160, 120);
    fb.bind();
    FrameRunner chc(city, &r, "vfc,chc++:sync");
    std::vector<uint64_t> queries, drawn;
    for (int i = 0; i < int(still.size()); ++i) {
        FrameContext f = FrameContext::make(city, still[size_t(i)], 160, 120);
        f.frame = i;
        const FrameStats st = chc.run(f);
        queries.push_back(st.queries);
        drawn.push_back(st.parts_drawn);
    }
    ASSERT_GT(drawn[0], 4u);
    // Frame 1 re-asks every part frame 0 drew (all found visible by a query: no history yet),
    // and the invisible nodes again.
    EXPECT_GE(queries[1], drawn[0]);
    // Frames 10-13: each visible leaf is asked again after 1, 2, 3-4, 5-8, then 8-16 frames.
    const uint64_t late = queries[10] + queries[11] + queries[12] + queries[13];
    EXPECT_LT(late, 4 * queries[1] * 3 / 4);
    const ExactnessReport e = compare_with_none(city, "vfc,chc++", still, 160, 120);
    EXPECT_EQ(e.diff, 0);
    EXPECT_EQ(e.missed, 0u);
}

// Two-phase Hi-Z re-tests a part with the same visible history rule (hiz.cpp): a part found
// visible in frame 0 (phase 2, cold start) is tested again in frame 1 instead of joining
// phase 1 untested; later it skips up to 3-5 frames, so later frames test far fewer boxes.
TEST_F(RunnerGl, HizRetestsANewlyVisiblePartOnTheNextFrame) {
    const Scene city = make_city_scene(6);
    const CameraPath walk = CameraPath::walk(city.world_bounds[0], {0, 1, 0});
    const Camera cam = with_clip_planes(walk.frame(3, 8), city.world_bounds[0]);
    SceneRenderer r(city);
    Framebuffer fb(160, 120);
    fb.bind();
    FrameRunner hiz(city, &r, "vfc,hiz");
    std::vector<uint64_t> tests, drawn;
    for (int i = 0; i < 14; ++i) {
        FrameContext f = FrameContext::make(city, cam, 160, 120);
        f.frame = i;
        const FrameStats st = hiz.run(f);
        tests.push_back(st.queries);
        drawn.push_back(st.parts_drawn);
    }
    ASSERT_GT(drawn[0], 4u);
    EXPECT_GE(tests[1], drawn[0]);  // every part of frame 0 tested again
    const uint64_t late = tests[10] + tests[11] + tests[12] + tests[13];
    EXPECT_LT(late, 4 * tests[1] * 3 / 4);
    const ExactnessReport e = compare_with_none(city, "vfc,hiz", std::vector<Camera>(14, cam), 160, 120);
    EXPECT_EQ(e.diff, 0);
    EXPECT_EQ(e.missed, 0u);
}

// Listing 6.3: max_tests of a frame is 7/10 of the previous frame's batch count (at least 1;
// 0 when the previous frame's queries found nothing occluded), starting at 3; the queries of
// every batch are counted.
TEST_F(RunnerGl, OdtCarriesMaxTestsToTheNextFrame) {
    const Scene city = make_city_scene(6);
    const CameraPath walk = CameraPath::walk(city.world_bounds[0], {0, 1, 0});
    SceneRenderer r(city);
    Framebuffer fb(160, 120);
    fb.bind();
    FrameRunner odt(city, &r, "vfc,odt");
    int64_t expect = 3;
    uint64_t batches = 0, occluded = 0;
    for (int i = 0; i < 8; ++i) {
        FrameContext f = FrameContext::make(city, with_clip_planes(walk.frame(i, 8), city.world_bounds[0]), 160, 120);
        f.frame = i;
        const FrameStats st = odt.run(f);
        EXPECT_EQ(st.max_tests, expect) << "frame " << i;
        EXPECT_GE(st.batches, 1u);
        EXPECT_EQ(st.queries, st.queries_visible + st.queries_occluded);
        // 0 after a frame whose queries found nothing occluded (stage 2 skipped, odt.cpp).
        expect = st.queries > 0 && st.queries_occluded == 0 ? 0 : std::max<int64_t>(1, (7 * int64_t(st.batches)) / 10);
        batches += st.batches;
        occluded += st.queries_occluded;
    }
    EXPECT_GT(occluded, 0u);
    EXPECT_GT(batches, 8u);
}

// The inflation of inflate_query_box: for random parts (mirrored, thin, far from the origin,
// seen at grazing angles), every pixel the part covers passes the query box's depth test
// against the part's own depth.
TEST_F(RunnerGl, QueryBoxInflationCoversEveryPixelOfThePart) {
    for (const double offset : {0.0, 1e5}) {
        Scene s = make_parts_scene(60, 3);
        for (uint32_t i = 0; i < s.node_count(); ++i) s.local[i][3] += glm::dvec4(offset, -offset, offset, 0.0) * double(i == 0);
        s.update_world();
        SceneRenderer r(s);
        const int w = 128, h = 96;
        Framebuffer fb(w, h);
        fb.bind();
        const std::vector<Camera> cams = random_views(s, 40, 5);
        int64_t checked = 0, missing = 0;
        int64_t checked_obb = 0, missing_obb = 0;
        std::vector<uint8_t> mask, mask_obb;
        std::vector<uint32_t> one(1);
        for (size_t k = 0; k < cams.size(); ++k) {
            const FrameContext f = FrameContext::make(s, cams[k], w, h);
            r.begin_frame(f);
            (void)r.end_frame(f);
            const Image empty = fb.read();
            for (uint32_t p = 1; p < s.node_count(); ++p) {
                if (s.kind[p] != NodeKind::Geometry || s.mesh[p] < 0 || (p + k) % 4) continue;
                const Aabb q = inflate_query_box(s.world_bounds[p], f.camera.eye, 0.0, f.camera.fov_y_deg, h);
                const ScreenBox sb = project_box(q, f.clip_from_world, w, h);
                if (!sb.visible || sb.crosses_near) continue;  // no query is drawn there
                one[0] = p;
                r.begin_frame(f);
                (void)r.draw_parts(f, one);
                (void)r.end_frame(f);
                const Image img = fb.read();
                (void)r.stencil_box_pixels(f, q, 0, 0, w, h, &mask);
                // The part's oriented query box (its own box under its world matrix; the parts
                // are turned at random) must cover the same pixels.
                OrientedBox ob;
                const bool has_obb = inflate_query_obb(s.local_bounds[p], s.world[p], f.camera.eye, 0.0,
                                                       f.camera.fov_y_deg, h, ob);
                if (has_obb) (void)r.stencil_box_pixels(f, ob, 0, 0, w, h, &mask_obb);
                for (int y = 0; y < h; ++y)
                    for (int x = 0; x < w; ++x) {
                        const size_t pi = (size_t(h - 1 - y) * size_t(w) + size_t(x)) * 4;  // img rows top-down
                        const bool covered = !std::equal(img.rgba.begin() + std::ptrdiff_t(pi),
                                                         img.rgba.begin() + std::ptrdiff_t(pi + 4),
                                                         empty.rgba.begin() + std::ptrdiff_t(pi));
                        if (!covered) continue;
                        ++checked;
                        if (!mask[size_t(y) * size_t(w) + size_t(x)]) ++missing;
                        if (has_obb) {
                            ++checked_obb;
                            if (!mask_obb[size_t(y) * size_t(w) + size_t(x)]) ++missing_obb;
                        }
                    }
            }
        }
        std::printf("offset %g: %lld covered pixels checked, %lld not under the query box\n", offset,
                    (long long)checked, (long long)missing);
        std::printf("offset %g: %lld covered pixels checked, %lld not under the oriented query box\n", offset,
                    (long long)checked_obb, (long long)missing_obb);
        EXPECT_GT(checked, 1000);
        EXPECT_EQ(missing, 0);
        EXPECT_GT(checked_obb, 1000);
        EXPECT_EQ(missing_obb, 0);
    }
}

// The oracle's set against a slow per-part reference: a part is visible exactly when the
// image without it differs from the full image (every part has its own colour here).
TEST_F(RunnerGl, OracleSetMatchesSlowPerPartReference) {
    Scene s = make_parts_scene(80, 9);
    std::vector<uint32_t> parts;
    for (uint32_t i = 0; i < s.node_count(); ++i)
        if (s.kind[i] == NodeKind::Geometry && s.mesh[i] >= 0) {
            Material m;
            m.name = "p" + std::to_string(i);
            m.base_color = {float((i * 37) % 255) / 255.f, float((i * 91) % 255) / 255.f, float((i * 53) % 255) / 255.f};
            m.double_sided = true;
            s.materials.push_back(m);
            s.material_override[i] = int32_t(s.materials.size() - 1);
            parts.push_back(i);
        }
    SceneRenderer r(s);
    const int w = 96, h = 72;
    Framebuffer fb(w, h);
    VisibilityOracle oracle(r, w, h);
    const std::vector<Camera> cams = random_views(s, 8, 21);
    int mismatches = 0, visible_total = 0;
    for (const Camera& cam : cams) {
        const FrameContext f = FrameContext::make(s, cam, w, h);
        fb.bind();
        (void)r.draw_frame(f, parts);
        const Image full = fb.read();
        std::vector<uint32_t> vis;
        oracle.compute(f, parts, vis);
        std::vector<uint8_t> in(s.node_count(), 0);
        for (uint32_t p : vis) in[p] = 1;
        visible_total += int(vis.size());
        for (uint32_t p : parts) {
            std::vector<uint32_t> others;
            for (uint32_t q : parts)
                if (q != p) others.push_back(q);
            fb.bind();
            (void)r.draw_frame(f, others);
            const bool shows = count_differing_pixels(fb.read(), full) > 0;
            if (shows != bool(in[p])) ++mismatches;
        }
    }
    EXPECT_GT(visible_total, 0);
    EXPECT_EQ(mismatches, 0);
}

// oq:N calls a box occluded when at most N of its samples pass. A pixel that differs from
// the reference shows, there, a part that was not drawn; its culled ancestor's box passed the
// depth test at that pixel when queried (the depth then was at least the final one). So the
// differing pixels of a frame are at most N times its occluded queries: the bound pinned here.
TEST_F(RunnerGl, AggressiveQueryThresholdStaysUnderItsBound) {
    const Scene city = make_city_scene(5);
    const std::vector<Camera> cams = random_views(city, 30, 3);
    const int n = 8;
    const ExactnessReport r = compare_with_none(city, "vfc,oq:8", cams, 128, 96);
    std::printf("oq:%d: %lld px differ over %d views, bound %llu\n", n, (long long)r.diff, r.views,
                (unsigned long long)(n * r.occluded));
    EXPECT_LE(uint64_t(r.diff), uint64_t(n) * r.occluded);
    EXPECT_GT(r.occluded, 0u);
}

// tc:aggressive (thesis 5.4) may drop parts that became visible during their two assumed-occluded
// frames; the occupancy-map pre-test keeps large boxes in front. Measured on this walk through
// the synthetic city at 128 x 96: 42 % fewer queries than tc, 13,188 pixels differ over 24
// views (4.3 % of the pixels, 30 visible parts missed): far from the thesis's "small reduction
// in image quality", because the map's bits are set from drawn parts' rectangles, which cover
// much more than the parts. Pinned under 8 % of the pixels (the stated bound), and tc on the
// same path pixel-identical.
TEST_F(RunnerGl, AggressiveTemporalCoherenceStaysUnderItsBound) {
    const Scene city = make_city_scene(5);
    const CameraPath walk = CameraPath::walk(city.world_bounds[0], {0, 1, 0});
    std::vector<Camera> cams;
    const int n = 24;
    for (int i = 0; i < n; ++i) cams.push_back(with_clip_planes(walk.frame(i, 4 * n), city.world_bounds[0]));
    const ExactnessReport conservative = compare_with_none(city, "vfc,oq,tc", cams, 128, 96);
    const ExactnessReport aggressive = compare_with_none(city, "vfc,oq,tc:aggressive", cams, 128, 96);
    std::printf("tc: %llu queries, %lld px differ; tc:aggressive: %llu queries, %lld px differ over %d views, "
                "%llu visible parts missed\n",
                (unsigned long long)conservative.queries, (long long)conservative.diff,
                (unsigned long long)aggressive.queries, (long long)aggressive.diff, aggressive.views,
                (unsigned long long)aggressive.missed);
    EXPECT_EQ(conservative.diff, 0);
    EXPECT_LE(aggressive.queries, conservative.queries);
    EXPECT_LT(aggressive.queries, conservative.queries);
    EXPECT_LE(aggressive.diff, int64_t(0.08 * 128 * 96 * aggressive.views));
}

}  // namespace
