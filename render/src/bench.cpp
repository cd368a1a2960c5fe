#include "cad2sg/render/bench.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <memory>
#include <system_error>

#include "cad2sg/graph/errors.h"
#include "cad2sg/render/context.h"
#include "cad2sg/render/cull.h"
#include "cad2sg/render/renderer.h"

namespace cad2sg::render {
namespace {

using Clock = std::chrono::steady_clock;
double ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

std::string dir_name(const std::string& cull) {
    std::string s = cull;
    for (char& c : s)
        if (c == ',' || c == ':') c = '_';
    return s;
}

}  // namespace

BenchResult run_bench(const Scene& s, const CameraPath& path, const BenchOptions& opt) {
    BenchResult res;
    res.width = opt.width;
    res.height = opt.height;
    if (opt.frames < 1) throw UsageError("--frames must be at least 1");
    std::vector<CullPipeline> pipelines;
    for (const auto& spec : opt.culls) {
        pipelines.push_back(make_pipeline(spec, opt.gl_face_culling));
        pipelines.back().prepare(s);
    }
    std::unique_ptr<GlContext> ctx;
    std::unique_ptr<Framebuffer> fb;
    std::unique_ptr<SceneRenderer> renderer;
    if (opt.render) {
        ctx = create_headless_context({opt.egl_device});
        res.gl_description = ctx->description();
        fb = std::make_unique<Framebuffer>(opt.width, opt.height);
        fb->bind();
        RenderSettings rs;
        rs.gl_face_culling = opt.gl_face_culling;
        renderer = std::make_unique<SceneRenderer>(s, rs);
    }
    const Aabb bounds = s.empty() ? Aabb{} : s.world_bounds[0];
    CullPipeline reference;  // no stages
    std::vector<uint32_t> visible, ref_visible;
    visible.reserve(s.node_count());
    for (auto& pipeline : pipelines) {
        BenchRun run;
        run.cull = pipeline.name();
        run.stages = pipeline.stage_names();
        run.conservative = pipeline.conservative();
        std::filesystem::path img_dir;
        if (!opt.images_dir.empty() && opt.render) {
            img_dir = opt.images_dir / dir_name(run.cull);
            std::error_code ec;
            std::filesystem::create_directories(img_dir, ec);
            if (ec) throw OutputError(fmt::format("{}: cannot create image directory: {}", img_dir.string(), ec.message()));
        }
        for (int f = -opt.warmup_frames; f < opt.frames; ++f) {
            const int fi = std::max(f, 0);
            const Camera cam = with_clip_planes(path.frame(fi, opt.frames), bounds);
            const FrameContext fc = FrameContext::make(s, cam, opt.width, opt.height);
            FrameStats st;
            st.frame = fi;
            CullCounters cc;
            visible.clear();
            const auto t0 = Clock::now();
            pipeline.cull(fc, visible, cc);
            const auto t1 = Clock::now();
            DrawCounts dc;
            if (renderer) {
                fb->bind();
                dc = renderer->draw_frame(fc, visible);
            } else {
                dc.parts = visible.size();
            }
            const auto t2 = Clock::now();
            if (renderer) gl_finish();
            const auto t3 = Clock::now();
            st.cull_ms = ms(t1 - t0);
            st.draw_ms = ms(t2 - t1);
            st.wall_ms = ms(t3 - t0);
            st.nodes_visited = cc.nodes_visited;
            st.culled = cc.culled;
            st.parts_drawn = dc.parts;
            st.triangles = dc.triangles;
            st.draw_calls = dc.draw_calls;
            if (f < 0) continue;  // warm-up
            if (renderer && (opt.compare_to_none || !img_dir.empty())) {
                const Image img = fb->read();
                if (!img_dir.empty()) write_png(img, img_dir / fmt::format("frame_{:04d}.png", fi));
                if (opt.compare_to_none) {
                    ref_visible.clear();
                    CullCounters rc;
                    reference.cull(fc, ref_visible, rc);
                    renderer->draw_frame(fc, ref_visible);
                    const Image ref = fb->read();
                    st.diff_pixels = count_differing_pixels(img, ref);
                }
            }
            run.frames.push_back(st);
        }
        std::vector<double> wall, cull, fps, parts, tris;
        int64_t diff_sum = 0;
        for (const auto& st : run.frames) {
            wall.push_back(st.wall_ms);
            cull.push_back(st.cull_ms);
            fps.push_back(st.wall_ms > 0 ? 1000.0 / st.wall_ms : 0.0);
            parts.push_back(double(st.parts_drawn));
            tris.push_back(double(st.triangles));
            if (st.diff_pixels >= 0) {
                diff_sum += st.diff_pixels;
                run.max_diff_pixels = std::max(run.max_diff_pixels, st.diff_pixels);
                if (st.diff_pixels > 0) ++run.frames_with_diff;
            }
        }
        if (run.max_diff_pixels >= 0) run.mean_diff_pixels = double(diff_sum) / double(run.frames.size());
        run.wall_ms = summarize(wall);
        run.cull_ms = summarize(cull);
        run.fps = summarize(fps);
        run.parts = summarize(parts);
        run.triangles = summarize(tris);
        spdlog::debug("bench {}: {:.2f} ms mean", run.cull, run.wall_ms.mean);
        res.runs.push_back(std::move(run));
    }
    return res;
}

}  // namespace cad2sg::render
