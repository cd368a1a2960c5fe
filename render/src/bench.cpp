#include "cad2sg/render/bench.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <system_error>

#include "cad2sg/graph/errors.h"
#include "cad2sg/render/context.h"
#include "cad2sg/render/frame_runner.h"
#include "cad2sg/render/oracle.h"
#include "cad2sg/render/renderer.h"

namespace cad2sg::render {
namespace {

using Clock = std::chrono::steady_clock;
double ms(Clock::duration d) { return std::chrono::duration<double, std::milli>(d).count(); }

std::string dir_name(const std::string& cull) {
    std::string s = cull;
    for (char& c : s)
        if (c == ',' || c == ':' || c == '+') c = '_';
    return s;
}

double median_of_last(const std::vector<double>& v, size_t from, size_t count) {
    std::vector<double> w(v.begin() + std::ptrdiff_t(from), v.begin() + std::ptrdiff_t(from + count));
    std::sort(w.begin(), w.end());
    return w[w.size() / 2];
}

/// One configuration with its own runner and framebuffer.
struct Config {
    std::unique_ptr<FrameRunner> runner;
    std::unique_ptr<Framebuffer> fb;
    BenchRun run;
    std::filesystem::path img_dir;
    std::vector<double> warm_ms;
};

}  // namespace

namespace {

/// `moving` is `s` itself when `anim` is given (then null otherwise).
BenchResult bench_impl(const Scene& s, Scene* moving, const Animation* anim, const CameraPath& path,
                       const BenchOptions& opt) {
    BenchResult res;
    res.width = opt.width;
    res.height = opt.height;
    if (opt.frames < 1 || opt.frames > BenchOptions::kMaxFrames)
        throw UsageError(fmt::format("--frames must be in [1, {}] (got {})", BenchOptions::kMaxFrames, opt.frames));
    if (opt.warmup_frames < -1 || opt.warmup_frames > BenchOptions::kMaxFrames)
        throw UsageError(fmt::format("--warmup must be auto or in [0, {}]", BenchOptions::kMaxFrames));
    for (const auto& spec : opt.culls) validate_cull_spec(spec, opt.render);

    std::unique_ptr<GlContext> ctx;
    std::unique_ptr<SceneRenderer> renderer;
    std::unique_ptr<Framebuffer> ref_fb;
    std::unique_ptr<VisibilityOracle> oracle;
    if (opt.render) {
        ctx = create_headless_context({opt.egl_device});
        res.gl_description = ctx->description();
        RenderSettings rs;
        rs.gl_face_culling = opt.gl_face_culling;
        renderer = std::make_unique<SceneRenderer>(s, rs);
        if (opt.compare_to_none) {
            ref_fb = std::make_unique<Framebuffer>(opt.width, opt.height);
            oracle = std::make_unique<VisibilityOracle>(*renderer, opt.width, opt.height);
        }
    }
    std::vector<Config> cfgs;
    for (const auto& spec : opt.culls) {
        Config c;
        c.runner = std::make_unique<FrameRunner>(s, renderer.get(), spec, opt.gl_face_culling);
        if (renderer) c.fb = std::make_unique<Framebuffer>(opt.width, opt.height);
        c.run.cull = c.runner->name();
        c.run.stages = c.runner->stage_names();
        c.run.avoidance = c.runner->avoidance_names();
        c.run.traversal = c.runner->traversal_name();
        c.run.test = c.runner->test_name();
        c.run.conservative = c.runner->conservative();
        if (!opt.images_dir.empty() && opt.render) {
            c.img_dir = opt.images_dir / dir_name(c.run.cull);
            std::error_code ec;
            std::filesystem::create_directories(c.img_dir, ec);
            if (ec)
                throw OutputError(
                    fmt::format("{}: cannot create image directory: {}", c.img_dir.string(), ec.message()));
        }
        c.run.frames.reserve(size_t(opt.frames));
        cfgs.push_back(std::move(c));
    }
    std::unique_ptr<FrameRunner> reference;
    if (ref_fb) reference = std::make_unique<FrameRunner>(s, renderer.get(), "none", opt.gl_face_culling);

    // A moving scene: pose(fi) samples the animation for path frame fi and updates only what
    // moved; every runner's world caches follow. Static scenes skip it (0 nodes updated).
    std::unique_ptr<DirtyPathUpdater> updater;
    if (moving && anim) {
        if (const auto problems = anim->validate(s); !problems.empty()) throw UsageError(problems.front());
        updater = std::make_unique<DirtyPathUpdater>(*moving);
    }
    const double anim_fps = opt.animation_fps > 0.0 ? opt.animation_fps : (anim && anim->fps > 0.0 ? anim->fps : 30.0);
    uint64_t nodes_updated = 0;
    uint32_t update_passes = 0;  // 1 when the update pass ran for the current path frame
    auto pose = [&](int fi) {
        nodes_updated = 0;
        update_passes = 0;
        if (!updater) return;  // a static scene runs no update pass
        update_passes = 1;
        anim->apply(double(fi) / anim_fps, *updater);
        nodes_updated = updater->update().total();
        const auto& roots = updater->last_roots();
        if (roots.empty()) return;
        const auto& anc = updater->last_ancestors();
        for (Config& c : cfgs) c.runner->scene_moved(roots, anc);
        if (reference) reference->scene_moved(roots, anc);
    };

    // `--path follow`: the chase camera's node frame. Its forward direction (in its own frame)
    // is the way its origin moves at time 0; its radius and box centre are taken at frame 0.
    glm::dvec3 follow_forward(1.0, 0.0, 0.0), follow_center(0.0);
    double follow_radius = 1.0;
    const bool follow = opt.follow_node >= 0;
    if (follow) {
        if (!updater) throw UsageError("--path follow needs an animation (the scene does not move)");
        if (size_t(opt.follow_node) >= s.node_count())
            throw UsageError(fmt::format("--path follow: node {} is not in the scene", opt.follow_node));
        const uint32_t node = uint32_t(opt.follow_node);
        pose(0);
        const glm::dmat4 w0 = s.world[node];
        const Aabb b0 = s.world_bounds[node];
        const glm::dvec3 c0 = b0.empty() ? glm::dvec3(w0[3]) : 0.5 * (b0.min + b0.max);
        follow_radius = b0.empty() ? 1.0 : 0.5 * glm::length(b0.max - b0.min);
        follow_center = glm::dvec3(glm::inverse(w0) * glm::dvec4(c0, 1.0));
        // The tangent at time 0: the origin's motion over 1/1000 of the loop (a chord over
        // path frames would cut the corners of a curved track).
        const double dt = std::max(anim->period(), 1e-3) * 1e-3;
        anim->apply(dt, *updater);
        (void)updater->update();
        const glm::dvec3 d = glm::dvec3(s.world[node][3]) - glm::dvec3(w0[3]);
        if (glm::length(d) > 0.0 && std::isfinite(glm::length(d)))
            follow_forward = glm::normalize(glm::inverse(glm::dmat3(w0)) * d);
        pose(0);
    }

    // Renders frame `fi` with configuration `c`; returns its stats (wall time to glFinish,
    // less the oracle's id pass, which is timed apart).
    auto render_one = [&](Config& c, const FrameContext& fc) {
        if (c.fb) c.fb->bind();
        const auto t0 = Clock::now();
        FrameStats st = c.runner->run(fc);
        st.nodes_updated = nodes_updated;
        st.update_passes = update_passes;
        if (renderer) gl_finish();
        st.wall_ms = std::max(1e-6, ms(Clock::now() - t0) - st.oracle_ms);
        c.runner->frame_done(st.wall_ms);
        return st;
    };
    auto frame_context = [&](int fi) {
        pose(fi);
        // Near fitted to the nearest part (camera.h); the scene moves with pose(fi).
        const Camera cam = with_clip_planes(
            follow ? chase_camera(s.world[size_t(opt.follow_node)], follow_forward, follow_center, follow_radius,
                                  opt.follow_up)
                   : path.frame(fi, opt.frames),
            s);
        FrameContext fc = FrameContext::make(s, cam, opt.width, opt.height);
        fc.frame = fi;
        return fc;
    };

    // --- Warm-up (untimed): rounds over the first path frames.
    const auto warm_start = Clock::now();
    int rounds = 0;
    for (;;) {
        if (opt.warmup_frames >= 0 && rounds >= opt.warmup_frames) break;
        if (opt.warmup_frames < 0 && rounds >= 10) {
            bool settled = true;
            for (Config& c : cfgs) {
                const size_t n = c.warm_ms.size();
                const double a = median_of_last(c.warm_ms, n - 5, 5), b = median_of_last(c.warm_ms, n - 10, 5);
                if (std::abs(a - b) > 0.05 * std::max(a, b)) settled = false;
            }
            if (settled || rounds >= 60 || ms(Clock::now() - warm_start) > 3000.0) break;
        }
        const FrameContext fc = frame_context(rounds % opt.frames);
        for (Config& c : cfgs) c.warm_ms.push_back(render_one(c, fc).wall_ms);
        ++rounds;
    }
    res.warmup_rounds = rounds;

    // --- Timed frames.
    std::vector<uint32_t> all_parts, oracle_set;
    std::vector<uint8_t> in_oracle(s.node_count(), 0), drawn_flag(s.node_count(), 0);
    if (oracle)
        for (uint32_t i = 0; i < s.node_count(); ++i)
            if (s.kind[i] == NodeKind::Geometry && s.mesh[i] >= 0) all_parts.push_back(i);
    Image ref_last;  // the reference with ties to the last drawn: tie pixels are not compared
    auto measure = [&](Config& c, const FrameContext& fc, const Image* ref) {
        FrameStats st = render_one(c, fc);
        if (renderer && (ref || !c.img_dir.empty())) {
            const Image img = c.fb->read();
            if (!c.img_dir.empty()) write_png(img, c.img_dir / fmt::format("frame_{:04d}.png", fc.frame));
            if (ref) {
                int64_t ties = 0;
                st.diff_pixels = count_differing_pixels_except_ties(img, *ref, ref_last, &ties);
                st.tie_pixels = ties;
                int64_t wasted = 0, missed = 0;
                for (uint32_t p : c.runner->drawn()) {
                    drawn_flag[p] = 1;
                    if (!in_oracle[p]) ++wasted;
                }
                for (uint32_t p : oracle_set)
                    if (!drawn_flag[p]) ++missed;
                for (uint32_t p : c.runner->drawn()) drawn_flag[p] = 0;
                st.parts_wasted = wasted;
                st.parts_missed = missed;
            }
        }
        c.run.frames.push_back(std::move(st));
    };
    const int total = opt.interleave ? opt.frames : opt.frames * int(cfgs.size());
    int done = 0;
    auto reference_of = [&](const FrameContext& fc, Image& ref) {
        if (!ref_fb) return false;
        ref_fb->bind();
        renderer->set_ties_to_last(true);
        (void)reference->run(fc);
        ref_last = ref_fb->read();
        renderer->set_ties_to_last(false);
        (void)reference->run(fc);
        ref = ref_fb->read();
        for (uint32_t p : oracle_set) in_oracle[p] = 0;
        oracle_set.clear();
        oracle->compute(fc, all_parts, oracle_set);
        for (uint32_t p : oracle_set) in_oracle[p] = 1;
        return true;
    };
    if (opt.interleave) {
        for (int fi = 0; fi < opt.frames; ++fi) {
            const FrameContext fc = frame_context(fi);
            Image ref;
            const bool have_ref = reference_of(fc, ref);
            // Rotate the starting configuration so none always runs first after the reference.
            for (size_t k = 0; k < cfgs.size(); ++k)
                measure(cfgs[(k + size_t(fi)) % cfgs.size()], fc, have_ref ? &ref : nullptr);
            if (opt.progress) opt.progress(++done, total);
        }
    } else {
        for (Config& c : cfgs)
            for (int fi = 0; fi < opt.frames; ++fi) {
                const FrameContext fc = frame_context(fi);
                Image ref;
                const bool have_ref = reference_of(fc, ref);
                measure(c, fc, have_ref ? &ref : nullptr);
                if (opt.progress) opt.progress(++done, total);
            }
    }

    for (Config& c : cfgs) {
        BenchRun& run = c.run;
        std::vector<double> wall, cull, fps, parts, tris, q, qo, wait, batches, orc, glq;
        std::vector<std::vector<double>> saved(run.avoidance.size());
        int64_t diff_sum = 0, wasted_sum = 0, missed_sum = 0;
        bool have_oracle = false;
        for (const auto& st : run.frames) {
            wall.push_back(st.wall_ms);
            cull.push_back(st.cull_ms);
            fps.push_back(st.wall_ms > 0 ? 1000.0 / st.wall_ms : 0.0);
            parts.push_back(double(st.parts_drawn));
            tris.push_back(double(st.triangles));
            q.push_back(double(st.queries));
            qo.push_back(double(st.queries_occluded));
            wait.push_back(st.query_wait_ms);
            batches.push_back(double(st.batches));
            orc.push_back(st.oracle_ms);
            glq.push_back(double(st.gl_queries));
            run.transparent_passes += st.transparent_passes;
            run.update_passes += st.update_passes;
            if (st.auto_side >= 0) {
                run.auto_occlusion_frames = std::max<int64_t>(run.auto_occlusion_frames, 0) + (st.auto_side > 0 ? 1 : 0);
                run.auto_hiz_frames = std::max<int64_t>(run.auto_hiz_frames, 0) + (st.auto_side == 2 ? 1 : 0);
                run.auto_chc_frames = std::max<int64_t>(run.auto_chc_frames, 0) + (st.auto_side == 3 ? 1 : 0);
                run.auto_probes = std::max<int64_t>(run.auto_probes, 0) + (st.auto_probe ? 1 : 0);
            }
            for (size_t k = 0; k < saved.size() && k < st.saved.size(); ++k) saved[k].push_back(double(st.saved[k]));
            if (st.diff_pixels >= 0) {
                diff_sum += st.diff_pixels;
                run.max_diff_pixels = std::max(run.max_diff_pixels, st.diff_pixels);
                if (st.diff_pixels > 0) ++run.frames_with_diff;
            }
            if (st.parts_wasted >= 0) {
                have_oracle = true;
                wasted_sum += st.parts_wasted;
                missed_sum += st.parts_missed;
                run.max_missed = std::max(run.max_missed, st.parts_missed);
            }
        }
        const double nf = double(run.frames.size());
        if (run.max_diff_pixels >= 0) run.mean_diff_pixels = double(diff_sum) / nf;
        if (have_oracle) {
            run.mean_wasted = double(wasted_sum) / nf;
            run.mean_missed = double(missed_sum) / nf;
        }
        run.wall_ms = summarize(wall);
        run.cull_ms = summarize(cull);
        run.fps = summarize(fps);
        run.parts = summarize(parts);
        run.triangles = summarize(tris);
        run.queries = summarize(q);
        run.queries_occluded = summarize(qo);
        run.query_wait_ms = summarize(wait);
        run.batches = summarize(batches);
        run.oracle_ms = summarize(orc);
        run.gl_queries = summarize(glq);
        for (const auto& v : saved) run.saved.push_back(summarize(v));
        spdlog::debug("bench {}: {:.2f} ms median", run.cull, run.wall_ms.median);
        res.runs.push_back(std::move(run));
    }
    return res;
}

}  // namespace

BenchResult run_bench(const Scene& s, const CameraPath& path, const BenchOptions& opt) {
    return bench_impl(s, nullptr, nullptr, path, opt);
}

BenchResult run_bench(Scene& s, const CameraPath& path, const BenchOptions& opt, const Animation& anim) {
    return bench_impl(s, &s, &anim, path, opt);
}

}  // namespace cad2sg::render
