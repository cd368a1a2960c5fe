// `cad2sg depth FILE [--views N] [--size WxH] [--json OUT]`: measures a scene's depth
// complexity (surfaces per pixel) from views on an orbit around its bounds (render/depth_complexity.h).
#ifdef CAD2SG_HAVE_RENDER
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include "cad2sg/importers/importer.h"
#include "cad2sg/render/depth_complexity.h"
#include "cad2sg/render/errors.h"
#include "command.h"
#include "render_options.h"

namespace cad2sg::cli {

/// The depth-complexity result as JSON (what `cad2sg depth --json` writes; for other commands too).
nlohmann::json depth_complexity_json(const render::DepthComplexityResult& r);

nlohmann::json depth_complexity_json(const render::DepthComplexityResult& r) {
    nlohmann::json j;
    j["size"] = {r.width, r.height};
    j["gl"] = r.gl_description;
    j["mean_covered"] = r.mean_covered;
    j["mean_all"] = r.mean_all;
    j["max"] = r.max;
    j["coverage"] = r.coverage;
    j["views"] = nlohmann::json::array();
    for (const auto& v : r.views) {
        j["views"].push_back({{"eye", {v.camera.eye.x, v.camera.eye.y, v.camera.eye.z}},
                              {"target", {v.camera.target.x, v.camera.target.y, v.camera.target.z}},
                              {"mean_covered", v.mean_covered},
                              {"mean_all", v.mean_all},
                              {"max", v.max},
                              {"coverage", v.coverage},
                              {"covered_pixels", v.covered_pixels},
                              {"triangles", v.triangles}});
    }
    return j;
}

namespace {

struct DepthArgs {
    std::string file;
    int views = 8;
    std::string size = "256x192";
    std::string up = "auto";
    std::string json_out;
    int egl_device = -1;
    ImportOptions opt;
};

int run_depth_cmd(DepthArgs& a, CLI::App& cmd) {
    render::DepthComplexityOptions o;
    parse_size(a.size, o.width, o.height);
    if (a.views < 1) throw UsageError("--views must be at least 1");
    o.views = a.views;
    if (a.up != "auto") (void)parse_up(a.up);  // reject a bad value before the import
    o.egl_device = a.egl_device;
    Scene s = load_render_scene(a.file, a.opt, cmd);
    o.up = resolve_up(a.up, s);
    // RenderError (no context) goes to main: exit 4.
    const render::DepthComplexityResult r = render::measure_depth_complexity(s, o);
    const SceneStats st = compute_stats(s);
    nlohmann::json j = depth_complexity_json(r);
    j["file"] = a.file;
    j["scene"] = stats_json(st);
    if (!a.json_out.empty()) write_json(a.json_out, j);
    if (a.json_out == "-") return 0;

    fmt::print("scene    {}: {} nodes, {} parts, {} triangles\n", a.file, st.nodes, st.parts, st.triangles);
    fmt::print("render   {}x{}, {} orbit views, {}\n", r.width, r.height, r.views.size(), r.gl_description);
    fmt::print("{:>4} {:>13} {:>9} {:>6} {:>9} {:>12}\n", "view", "mean_covered", "mean_all", "max", "coverage",
               "triangles");
    for (size_t i = 0; i < r.views.size(); ++i) {
        const auto& v = r.views[i];
        fmt::print("{:>4} {:>13.3f} {:>9.3f} {:>6} {:>8.1f}% {:>12}\n", i, v.mean_covered, v.mean_all, v.max,
                   100.0 * v.coverage, v.triangles);
    }
    fmt::print("{:>4} {:>13.3f} {:>9.3f} {:>6} {:>8.1f}%\n", "all", r.mean_covered, r.mean_all, r.max,
               100.0 * r.coverage);
    fmt::print("depth complexity {:.2f} (mean surfaces per covered pixel over {} views)\n", r.mean_covered,
               r.views.size());
    return 0;
}

const bool registered = register_command(
    "depth",
    "Measure depth complexity: surfaces per pixel (depth test off, additive counting) from orbit views",
    [](CLI::App& cmd) -> std::function<int()> {
        auto a = std::make_shared<DepthArgs>();
        cmd.add_option("FILE", a->file, "Scene file (STEP, IGES, OBJ, glTF) or synthetic:parts[:N]|city[:N]|tree[:N]")
            ->required();
        cmd.add_option("--views", a->views, "Views evenly spaced on the orbit around the bounds")->capture_default_str();
        cmd.add_option("--size", a->size, "Counting target size WxH")->capture_default_str();
        cmd.add_option("--up", a->up, "Up axis of the orbit: auto (the file's: z for STEP/IGES, y for OBJ/glTF), x, y, z (signed)")->capture_default_str();
        cmd.add_option("--json", a->json_out, "Write the per-view figures as JSON (\"-\" = stdout)");
        cmd.add_option("--egl-device", a->egl_device, "EGL device index (EGL_EXT_platform_device) instead of Mesa surfaceless");
        add_import_options(cmd, a->opt);
        return [a, &cmd] { return run_depth_cmd(*a, cmd); };
    });

}  // namespace
}  // namespace cad2sg::cli
#endif  // CAD2SG_HAVE_RENDER
