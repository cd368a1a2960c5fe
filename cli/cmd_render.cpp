// `cad2sg render FILE [-o OUT.png] [--view iso,front,...]`: one picture (or one per view) of
// a whole model, framed to fill the image, anti-aliased, optionally with feature edges
// (render/picture.h). F3D's most common use, in one command.
#ifdef CAD2SG_HAVE_RENDER
#include <fmt/format.h>

#include <chrono>
#include <filesystem>

#include "cad2sg/importers/importer.h"
#include "cad2sg/render/context.h"
#include "cad2sg/render/errors.h"
#include "cad2sg/render/picture.h"
#include "cad2sg/render/synthetic_scenes.h"
#include "command.h"
#include "render_options.h"

namespace cad2sg::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct RenderArgs {
    std::string file;
    std::string out;
    std::string views = "iso";
    std::string size = "1024x768";
    std::string background;
    std::string edge_color;
    std::string json;
    bool edges = false;
    double crease = 30.0;
    int samples = 8;
    double fov = 30.0;
    double margin = 0.04;
    int egl_device = -1;
    bool allow_partial = false;
    ImportOptions opt;
};

double seconds_since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

/// Where view `v` goes: `out` with "{view}" replaced; into the directory `out` (an existing
/// one, or a path ending in '/') as STEM_VIEW.png; or `out` itself when only one view is drawn.
fs::path picture_path(const RenderArgs& a, render::ViewPreset v, size_t views) {
    const std::string name = render::to_string(v);
    const fs::path input(a.file.starts_with("synthetic:") ? "synthetic" : a.file);
    std::string out = a.out;
    if (out.empty()) {
        const fs::path stem = input.parent_path() / input.stem();
        out = stem.string() + (views > 1 ? "_{view}.png" : ".png");
    }
    if (const size_t k = out.find("{view}"); k != std::string::npos)
        return out.replace(k, 6, name);
    if (out.ends_with('/') || fs::is_directory(out))
        return fs::path(out) / (input.stem().string() + "_" + name + ".png");
    if (views > 1)
        throw UsageError(fmt::format("-o {}: with several views, -o must hold {{view}} (e.g. "
                                     "out_{{view}}.png) or name a directory", a.out));
    return out;
}

int run_render(RenderArgs& a, CLI::App& cmd) {
    const auto t0 = Clock::now();
    render::PictureOptions po;
    parse_size(a.size, po.width, po.height);
    po.samples = a.samples;
    po.edges = a.edges;
    po.crease_angle_deg = a.crease;
    po.fov_y_deg = a.fov;
    po.margin = a.margin;
    if (!a.background.empty()) {
        const size_t colon = a.background.find(':');
        po.background_top = render::parse_color(a.background.substr(0, colon));
        po.background_bottom = colon == std::string::npos
                                   ? po.background_top
                                   : render::parse_color(a.background.substr(colon + 1));
    }
    if (!a.edge_color.empty()) po.edge_color = render::parse_color(a.edge_color);
    const std::vector<render::ViewPreset> views = render::parse_view_list(a.views);
    std::vector<fs::path> outs;
    for (auto v : views) {
        outs.push_back(picture_path(a, v, views.size()));
        if (!render::is_picture_extension(outs.back()))
            throw UsageError(fmt::format("{}: unsupported picture type (use .png, .jpg or .jpeg)",
                                         outs.back().string()));
    }

    // With `--json -` stdout carries only the JSON; the human summary goes to stderr.
    std::FILE* human = a.json == "-" ? stderr : stdout;
    Scene scene;
    ImportReport rep;
    if (a.file.starts_with("synthetic:")) {
        scene = render::make_synthetic_scene(a.file.substr(10));
    } else {
        finish_import_options(a.opt, cmd);
        a.opt.progress = make_progress(true);
        scene = import_file(a.file, a.opt, rep);
        log_import_warnings(rep);
        require_complete(a.file, scene, rep, a.allow_partial);
    }
    const double t_import = seconds_since(t0);
    const SceneStats st = compute_stats(scene);
    if (st.parts == 0 || st.triangles == 0)
        throw InputError(a.file, "no geometry to render (0 triangulated parts)");

    nlohmann::json pictures = nlohmann::json::array();
    double t_setup = 0.0, t_render = 0.0;
    int samples = 1;
    bool supersampled = false;
    size_t edges = 0;
    {  // the GL context's scope; a RenderError goes to main(), which maps it to exit 4
        const auto ts = Clock::now();
        render::HeadlessOptions ho;
        ho.egl_device = a.egl_device;
        auto ctx = render::create_headless_context(ho);
        render::PictureRenderer pr(scene, po);
        samples = pr.samples();
        supersampled = pr.supersampled();
        edges = pr.edge_count();
        t_setup = seconds_since(ts);
        const ProgressFn progress = make_progress(true);
        for (size_t k = 0; k < views.size(); ++k) {
            const auto tv = Clock::now();
            const render::Image img = pr.render(views[k]);
            if (outs[k].has_parent_path()) {
                std::error_code ec;
                fs::create_directories(outs[k].parent_path(), ec);
            }
            render::write_picture(img, outs[k]);
            const double s = seconds_since(tv);
            t_render += s;
            pictures.push_back({{"view", render::to_string(views[k])},
                                {"file", outs[k].string()},
                                {"seconds", s}});
            if (progress) progress("render", double(k + 1) / double(views.size()));
        }
    }
    const double total = seconds_since(t0);
    std::string names;
    for (size_t k = 0; k < outs.size(); ++k)
        names += (k ? ", " : "") + outs[k].string();
    fmt::print(human, "{} -> {}\n", a.file, names);
    fmt::print(human, "  {}x{}, {}{}; {} parts, {} triangles\n", po.width, po.height,
               supersampled ? std::string("2x2 supersampling") : fmt::format("{}x MSAA", samples),
               a.edges ? fmt::format(", {} feature/silhouette edges", edges) : "",
               st.parts, st.triangles);
    if (!a.file.starts_with("synthetic:")) {
        fmt::print(human, "  tessellation: {}\n", deflection_summary(a.opt, rep));
        if (const std::string d = dropped_summary(scene, rep); !d.empty())
            fmt::print(human, "  dropped: {} (--allow-partial)\n", d);
    }
    fmt::print(human, "  import {:.2f} s, GL set-up {:.2f} s, render+write {:.2f} s, total {:.2f} s\n",
               t_import, t_setup, t_render, total);
    if (!a.json.empty()) {
        nlohmann::json j = stats_json(st);
        j["input"] = a.file;
        j["pictures"] = pictures;
        j["width"] = po.width;
        j["height"] = po.height;
        j["samples"] = samples;
        j["antialiasing"] = supersampled ? "supersampling" : (samples > 1 ? "msaa" : "none");
        j["edges"] = a.edges ? nlohmann::json(edges) : nlohmann::json(nullptr);
        if (!a.file.starts_with("synthetic:")) {
            j["import"] = import_report_json(rep);
            j["deflection"] = deflection_json(a.opt);
            j["skipped"] = scene.notes;
        }
        j["seconds"] = {{"import", t_import}, {"gl_setup", t_setup}, {"render", t_render},
                        {"total", total}};
        write_json(a.json, j);
    }
    return 0;
}

const bool registered = register_command(
    "render",
    "Render a picture of a model (PNG/JPEG): view presets, fit to view, anti-aliasing, edges",
    [](CLI::App& cmd) -> std::function<int()> {
        auto a = std::make_shared<RenderArgs>();
        cmd.add_option("FILE", a->file, "STEP, IGES, OBJ or glTF file (or synthetic:NAME[:N])")
            ->required();
        cmd.add_option("-o,--output", a->out,
                       "Picture file (.png, .jpg, .jpeg); with several views it must hold "
                       "{view} or name a directory (FILE_VIEW.png in it). Default: FILE with "
                       ".png (FILE_{view}.png with several views)");
        cmd.add_option("--view", a->views,
                       "View preset(s), comma-separated: iso, front, back, left, right, top, "
                       "bottom (in the file's up axis: Z for STEP/IGES, Y for glTF/OBJ)")
            ->default_val("iso");
        cmd.add_option("--size", a->size, "Picture size WxH")->default_val("1024x768");
        cmd.add_flag("--edges", a->edges,
                     "Draw feature edges (boundaries and creases) and silhouettes");
        cmd.add_option("--crease-angle", a->crease,
                       "With --edges: faces meeting at more than this angle (degrees) draw "
                       "their edge")
            ->default_val(30.0)
            ->check(CLI::Range(0.0, 180.0));
        cmd.add_option("--edge-color", a->edge_color, "Edge colour (as --background)");
        cmd.add_option("--background", a->background,
                       "Background colour: #rrggbb, a name (white, black, grey, ...) or r,g,b; "
                       "TOP:BOTTOM for a vertical gradient (default: light grey-blue gradient)");
        cmd.add_option("--samples", a->samples,
                       "Multisample anti-aliasing samples per pixel (1 = off; clamped to what "
                       "the GL offers)")
            ->default_val(8)
            ->check(CLI::Range(1, 64));
        cmd.add_option("--fov", a->fov, "Vertical field of view, degrees")
            ->default_val(30.0)
            ->check(CLI::Range(1.0, 120.0));
        cmd.add_option("--margin", a->margin,
                       "Space left around the model, as a fraction of the image half-size")
            ->default_val(0.04)
            ->check(CLI::Range(0.0, 0.9));
        cmd.add_option("--json", a->json, "Write a JSON report to this file ('-' for stdout)");
        cmd.add_option("--egl-device", a->egl_device,
                       "EGL device index (default: Mesa surfaceless, llvmpipe)");
        add_import_options(cmd, a->opt, &a->allow_partial);
        return [a, &cmd] { return run_render(*a, cmd); };
    });

}  // namespace
}  // namespace cad2sg::cli
#endif  // CAD2SG_HAVE_RENDER
