// `cad2sg bench FILE --path P --frames N --cull LIST ...`: renders a scene headless along a
// camera path with a culling pipeline and reports per-frame statistics (render/bench.h).
#ifdef CAD2SG_HAVE_RENDER
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <charconv>
#include <iostream>
#include <optional>

#include "cad2sg/importers/animation_json.h"
#include "cad2sg/importers/importer.h"
#include "cad2sg/render/bench.h"
#include "cad2sg/render/cull.h"
#include "cad2sg/render/frame_runner.h"
#include "cad2sg/render/errors.h"
#include "cad2sg/render/synthetic_scenes.h"
#include "command.h"
#include "render_options.h"

namespace cad2sg::cli {

Scene load_render_scene(const std::string& file, ImportOptions& opt, CLI::App& cmd, Animation* file_animation) {
    if (file.starts_with("synthetic:")) return render::make_synthetic_scene(file.substr(10));
    finish_import_options(opt, cmd);
    ImportReport rep;
    Scene s = import_file(file, opt, rep);
    log_import_warnings(rep);
    if (file_animation) *file_animation = std::move(rep.animation);
    return s;
}

std::optional<Animation> choose_animation(const std::string& file, const std::string& explicit_file,
                                          bool no_animation, Animation&& file_animation, const Scene& s,
                                          std::string& source) {
    source.clear();
    if (!explicit_file.empty()) {
        source = explicit_file;
        return load_animation_json(explicit_file, s);
    }
    if (no_animation || file.starts_with("synthetic:")) return std::nullopt;
    if (!file_animation.empty()) {
        source = file + " (its own animation)";
        return std::move(file_animation);
    }
    const auto sibling = sibling_animation_file(file);
    if (sibling.empty()) return std::nullopt;
    source = sibling.string();
    return load_animation_json(sibling, s);
}

void parse_size(const std::string& s, int& w, int& h) {
    const size_t x = s.find('x');
    auto num = [&](std::string_view t, int& out) {
        auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
        return ec == std::errc() && p == t.data() + t.size() && out > 0 && out <= 16384;
    };
    if (x == std::string::npos || !num(std::string_view(s).substr(0, x), w) ||
        !num(std::string_view(s).substr(x + 1), h))
        throw UsageError(fmt::format("--size {}: expected WxH, e.g. 1024x768 (1..16384 each)", s));
}

glm::dvec3 resolve_up(const std::string& s, const Scene& scene) {
    if (s == "auto") return scene.up_axis == UpAxis::Z ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0);
    return parse_up(s);
}

glm::dvec3 parse_up(const std::string& s) {
    const bool neg = !s.empty() && s[0] == '-';
    const std::string a = (neg || (!s.empty() && s[0] == '+')) ? s.substr(1) : s;
    glm::dvec3 v(0.0);
    if (a == "x") v.x = 1;
    else if (a == "y") v.y = 1;
    else if (a == "z") v.z = 1;
    else throw UsageError(fmt::format("--up {}: expected x, y or z (optionally signed)", s));
    return neg ? -v : v;
}

namespace {

struct BenchArgs {
    std::string file;
    std::string path = "orbit";
    int frames = 100;
    std::vector<std::string> culls;
    std::string json_out;
    std::string images;
    std::string compare_to;
    std::string size = "1024x768";
    std::string up = "auto";
    int egl_device = -1;
    std::string warmup = "auto";
    bool sequential = false;
    bool no_render = false;
    bool no_face_culling = false;
    bool per_frame = false;
    std::string save_path;
    std::string animation;
    bool no_animation = false;
    double animation_fps = 0.0;
    ImportOptions opt;
};

int parse_warmup(const std::string& w) {
    if (w == "auto") return -1;
    int n = 0;
    auto [p, ec] = std::from_chars(w.data(), w.data() + w.size(), n);
    if (ec != std::errc() || p != w.data() + w.size() || n < 0 || n > render::BenchOptions::kMaxFrames)
        throw UsageError(fmt::format("--warmup {}: expected auto or a count in [0, {}]", w,
                                     render::BenchOptions::kMaxFrames));
    return n;
}

int run_bench_cmd(BenchArgs& a, CLI::App& cmd) {
    render::BenchOptions bo;
    parse_size(a.size, bo.width, bo.height);
    if (a.frames < 1 || a.frames > render::BenchOptions::kMaxFrames)
        throw UsageError(fmt::format("--frames {}: must be in [1, {}]", a.frames, render::BenchOptions::kMaxFrames));
    if (!a.compare_to.empty() && a.compare_to != "none")
        throw UsageError(fmt::format("--compare-to {}: only 'none' (the no-culling reference) is supported", a.compare_to));
    bo.frames = a.frames;
    bo.warmup_frames = parse_warmup(a.warmup);
    bo.interleave = !a.sequential;
    bo.egl_device = a.egl_device;
    bo.culls = a.culls.empty() ? std::vector<std::string>{"vfc"} : a.culls;
    bo.compare_to_none = a.compare_to == "none";
    bo.images_dir = a.images;
    bo.render = !a.no_render;
    bo.gl_face_culling = !a.no_face_culling;
    if (bo.compare_to_none && !bo.render) throw UsageError("--compare-to needs rendering (drop --no-render)");
    // Validate the stage lists before the (possibly slow) import.
    for (const auto& c : bo.culls) render::validate_cull_spec(c, bo.render);
    if (a.json_out != "-") {
        const ProgressFn pf = make_progress(true);
        if (pf)
            bo.progress = [pf](int done, int total) {
                pf("bench frames", double(done) / double(std::max(total, 1)));
            };
    }

    if (a.up != "auto") (void)parse_up(a.up);  // reject a bad value before the import
    Animation file_anim;
    Scene s = load_render_scene(a.file, a.opt, cmd, &file_anim);
    const Aabb bounds = s.empty() ? Aabb{} : s.world_bounds[0];
    // `follow[:N]`: a chase camera behind the node of the animation's track N (default 0),
    // set up once the animation is known (below); the path itself is then unused.
    const bool follow = a.path == "follow" || a.path.rfind("follow:", 0) == 0;
    const render::CameraPath path =
        render::CameraPath::from_spec(follow ? "orbit" : a.path, bounds, resolve_up(a.up, s));
    if (follow && !a.save_path.empty())
        throw UsageError("--save-path: a --path follow camera has no keyframes to save");
    if (!a.save_path.empty()) {
        nlohmann::json pj = nlohmann::json::parse(path.to_json());
        write_json(a.save_path, pj);
    }
    // A moving scene: an explicit --animation, else the file's own (a glb's), else the samples'
    // side file beside the input.
    std::string anim_file;
    const std::optional<Animation> anim =
        choose_animation(a.file, a.animation, a.no_animation, std::move(file_anim), s, anim_file);
    if (anim) {
        if (a.json_out != "-")
            spdlog::info("playing {} ({} tracks, {:.2f} s loop{})", anim_file, anim->tracks.size(), anim->period(),
                         a.animation.empty() ? "; --no-animation for the static scene" : "");
    }
    bo.animation_fps = a.animation_fps;
    if (follow) {
        if (!anim || anim->tracks.empty())
            throw UsageError(fmt::format("--path {}: {} has no animation to follow", a.path, a.file));
        size_t track = 0;
        if (a.path.size() > 7) {
            const std::string n = a.path.substr(7);
            if (n.empty() || n.size() > 6 || n.find_first_not_of("0123456789") != std::string::npos ||
                std::stoul(n) >= anim->tracks.size())
                throw UsageError(fmt::format("--path {}: the track must be 0..{}", a.path, anim->tracks.size() - 1));
            track = std::stoul(n);
        }
        bo.follow_node = int64_t(anim->tracks[track].node);
        bo.follow_up = resolve_up(a.up, s);
    }
    // RenderError: main, 4
    const render::BenchResult r = anim ? render::run_bench(s, path, bo, *anim) : render::run_bench(s, path, bo);
    const SceneStats st = compute_stats(s);

    nlohmann::json j;
    j["file"] = a.file;
    j["path"] = a.path;
    j["frames"] = a.frames;
    j["warmup_rounds"] = r.warmup_rounds;
    j["interleaved"] = bo.interleave;
    j["size"] = {bo.width, bo.height};
    j["gl"] = r.gl_description;
    j["scene"] = stats_json(st);
    if (anim)
        j["animation"] = {{"file", anim_file}, {"tracks", anim->tracks.size()}, {"loop_s", anim->period()}};
    j["runs"] = nlohmann::json::parse(render::bench_runs_json(r, bo.render));
    if (!a.json_out.empty()) write_json(a.json_out, j);
    if (a.json_out == "-") return 0;

    fmt::print("scene    {}: {} nodes, {} parts, {} triangles\n", a.file, st.nodes, st.parts, st.triangles);
    fmt::print("render   {}x{}, path {}, {} frames{}\n", bo.width, bo.height, a.path, a.frames,
               bo.render ? ", " + r.gl_description : " (no rendering)");
    if (a.per_frame) {
        for (const auto& run : r.runs) {
            fmt::print("\n{}\n{:>5} {:>9} {:>8} {:>9} {:>8} {:>8} {:>11} {:>7} {:>8}\n", run.cull, "frame", "frame_ms",
                       "cull_ms", "visited", "updated", "parts", "triangles", "draws", "diff_px");
            for (const auto& f : run.frames)
                fmt::print("{:>5} {:>9.3f} {:>8.4f} {:>9} {:>8} {:>8} {:>11} {:>7} {:>8}\n", f.frame, f.wall_ms, f.cull_ms,
                           f.nodes_visited, f.nodes_updated, f.parts_drawn, f.triangles, f.draw_calls,
                           f.diff_pixels >= 0 ? fmt::format("{}", f.diff_pixels) : "-");
        }
        fmt::print("\n");
    }
    // Medians (p5-p95) of the frame time; ratios against the first configuration, same run.
    fmt::print("{:<30} {:>9} {:>17} {:>7} {:>6} {:>8} {:>8} {:>8} {:>8} {:>8} {:>7} {:>12} {:>10}\n", "cull",
               "frame_ms", "p5-p95", bo.render ? "fps" : "", "x1st", "cull_ms", "parts", "queries", "occluded",
               "saved", "wait_ms", "wasted/miss", "diff_px");
    for (const auto& run : r.runs) {
        std::string diff = "-";
        if (run.max_diff_pixels >= 0) diff = fmt::format("{}/{:.0f}", run.max_diff_pixels, run.mean_diff_pixels);
        std::string oracle = "-";
        if (run.mean_wasted >= 0) oracle = fmt::format("{:.0f}/{:.1f}", run.mean_wasted, run.mean_missed);
        double saved = 0;
        for (const auto& sv : run.saved) saved += sv.mean;
        const double first = r.runs.front().wall_ms.median;
        fmt::print("{:<30} {:>9.3f} {:>17} {:>7} {:>6.2f} {:>8.4f} {:>8.1f} {:>8.1f} {:>8.1f} {:>8.1f} {:>7.3f} {:>12} {:>10}\n",
                   run.cull, run.wall_ms.median, fmt::format("{:.2f}-{:.2f}", run.wall_ms.p5, run.wall_ms.p95),
                   bo.render ? fmt::format("{:.1f}", run.wall_ms.median > 0 ? 1000.0 / run.wall_ms.median : 0.0) : "",
                   run.wall_ms.median > 0 ? first / run.wall_ms.median : 0.0, run.cull_ms.median, run.parts.mean,
                   run.queries.mean, run.queries_occluded.mean, saved, run.query_wait_ms.mean, oracle, diff);
    }
    fmt::print("frame_ms = median over the frames (p5-p95), x1st = the first configuration's median / this one's; "
               "configurations {} frame by frame after {} warm-up rounds\n",
               bo.interleave ? "interleaved" : "run one after the other (--sequential)", r.warmup_rounds);
    if (anim && !r.runs.empty()) {
        uint64_t mx = 0, sum = 0;
        for (const auto& f : r.runs.front().frames) {
            mx = std::max(mx, f.nodes_updated);
            sum += f.nodes_updated;
        }
        fmt::print("animation: {} of {} nodes updated per frame (mean {:.0f}, max {}): the moved subtrees and their "
                   "ancestors only\n", r.runs.front().frames.empty() ? 0 : sum / r.runs.front().frames.size(),
                   st.nodes, double(sum) / double(std::max<size_t>(1, r.runs.front().frames.size())), mx);
    }
    // Passes run: a pass the scene does not need shows as 0 (issue 15).
    fmt::print("passes run (frames of {}): {:<30} {:>10} {:>11} {:>7} {:>16}\n", a.frames, "cull", "gl_queries",
               "transparent", "update", "auto occl(hiz,chc)/probes");
    for (const auto& run : r.runs)
        fmt::print("{:<43} {:>10.1f} {:>11} {:>7} {:>16}\n", run.cull, run.gl_queries.mean, run.transparent_passes,
                   run.update_passes,
                   run.auto_occlusion_frames >= 0 ? fmt::format("{}({},{})/{}", run.auto_occlusion_frames,
                                                                               run.auto_hiz_frames, run.auto_chc_frames,
                                                                               run.auto_probes)
                                                  : "-");
    if (bo.compare_to_none)
        fmt::print("diff_px = max/mean pixels differing from --cull none (drawn in its own framebuffer), not counting "
                   "exact depth ties\n");
    if (bo.compare_to_none) fmt::print("wasted/miss = parts drawn that the oracle calls invisible / visible parts not drawn (means)\n");
    for (const auto& run : r.runs) {
        if (run.conservative && run.max_diff_pixels > 0) {
            spdlog::error("conservative culling '{}' changed the image ({} pixels at most)", run.cull,
                          run.max_diff_pixels);
            return 5;
        }
    }
    return 0;
}

const bool registered = register_command(
    "bench", "Render a scene headless along a camera path with culling stages; per-frame statistics",
    [](CLI::App& cmd) -> std::function<int()> {
        auto a = std::make_shared<BenchArgs>();
        cmd.add_option("FILE", a->file, "Scene file (STEP, IGES, OBJ, glTF) or synthetic:parts[:N]|city[:N]|tree[:N]")
            ->required();
        cmd.add_option("--path", a->path, "Camera path: orbit, zoom, walk, a keyframe .json file, or follow[:N] (a chase camera behind the node of "
                       "the animation's track N, default 0)")
            ->capture_default_str();
        cmd.add_option("--frames", a->frames, "Frames along the path (1..100000)")->capture_default_str();
        cmd.add_option("--cull", a->culls,
                       "Culling configuration (default vfc); repeat the option to compare configurations, "
                       "interleaved frame by frame. " + render::cull_spec_help());
        cmd.add_option("--json", a->json_out, "Write the statistics as JSON (\"-\" = stdout)");
        cmd.add_option("--images", a->images, "Write every frame as PNG under DIR/<cull>/");
        cmd.add_option("--compare-to", a->compare_to,
                       "none: render the no-culling reference every frame and count differing pixels");
        cmd.add_option("--size", a->size, "Framebuffer size WxH")->capture_default_str();
        cmd.add_option("--egl-device", a->egl_device, "EGL device index (EGL_EXT_platform_device) instead of Mesa surfaceless");
        cmd.add_option("--up", a->up, "Up axis for the generated paths: auto (the file's: z for STEP/IGES, y for OBJ/glTF), x, y, z (signed)")->capture_default_str();
        cmd.add_option("--warmup", a->warmup,
                       "Untimed warm-up rounds: auto (until frame times settle: the last 5 rounds' median within "
                       "5% of the 5 before, 10-60 rounds, at most 3 s) or a count")
            ->capture_default_str();
        cmd.add_flag("--sequential", a->sequential, "Run the configurations one after the other, not interleaved");
        cmd.add_flag("--no-render", a->no_render, "Cull only (no GL context): traversal timings");
        cmd.add_flag("--no-face-culling", a->no_face_culling, "Draw back faces of single-sided materials too");
        cmd.add_flag("--per-frame", a->per_frame, "Print one table row per frame");
        cmd.add_option("--save-path", a->save_path, "Write the camera path's keyframes as JSON");
        cmd.add_option("--animation", a->animation,
                       "Play a node animation (.anim.json as `samples f1anim` writes); default: FILE's own "
                       "(a glb's first animation), else its sibling <stem>.anim.json when it exists");
        cmd.add_flag("--no-animation", a->no_animation, "Render the static scene even if the file has an animation or one is beside it");
        cmd.add_option("--animation-fps", a->animation_fps,
                       "Animation frames per second: path frame i shows time i / fps (default: the animation's)")
            ->check(CLI::Range(0.001, 1000.0));
        add_import_options(cmd, a->opt);
        return [a, &cmd] { return run_bench_cmd(*a, cmd); };
    });

}  // namespace
}  // namespace cad2sg::cli
#endif  // CAD2SG_HAVE_RENDER
