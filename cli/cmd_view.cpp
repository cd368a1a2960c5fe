// `cad2sg view FILE`: an interactive window over a scene (render/viewer.h).
#ifdef CAD2SG_HAVE_RENDER
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <optional>

#include "cad2sg/importers/importer.h"
#include "cad2sg/render/errors.h"
#include "cad2sg/render/frame_runner.h"
#include "cad2sg/render/viewer.h"
#include "command.h"
#include "render_options.h"

namespace cad2sg::cli {

namespace {

struct ViewArgs {
    std::string file;
    std::string size = "1024x768";
    std::string cull = "vfc";
    std::string up = "auto";
    int frames = 0;  // 0 = not given: until the window closes
    int contribution = 4;
    std::string animation;
    bool no_animation = false;
    ImportOptions opt;
};

int run_view(ViewArgs& a, CLI::App& cmd) {
    render::ViewerOptions vo;
    parse_size(a.size, vo.width, vo.height);
    if (cmd.count("--frames") && (a.frames < 1 || a.frames > 100000))
        throw UsageError(fmt::format("--frames {}: must be in [1, 100000] (leave it out to run until the window closes)",
                                     a.frames));
    vo.frames = a.frames;
    render::validate_cull_spec(a.cull, true);
    vo.cull = a.cull;
    if (a.up != "auto") (void)parse_up(a.up);  // reject a bad value before the import
    vo.contribution_pixels = std::max(1, a.contribution);
    Animation file_anim;
    Scene s = load_render_scene(a.file, a.opt, cmd, &file_anim);
    vo.up = resolve_up(a.up, s);
    // What bench plays: --animation, else the file's own (a glb's), else a sibling .anim.json.
    std::string anim_source;
    const std::optional<Animation> anim =
        choose_animation(a.file, a.animation, a.no_animation, std::move(file_anim), s, anim_source);
    if (anim) {
        vo.animation = &*anim;
        spdlog::info("playing {} ({} tracks, {:.2f} s loop; space pauses)", anim_source, anim->tracks.size(),
                     anim->period());
    }
    const render::FrameStats st = render::run_viewer(s, vo);  // RenderError: main, exit 4
    if (vo.frames > 0)
        fmt::print("view: {} frames, last {:.2f} ms, {} parts, {} triangles, {} draw calls, {} nodes updated\n",
                   st.frame + 1, st.wall_ms, st.parts_drawn, st.triangles, st.draw_calls, st.nodes_updated);
    return 0;
}

const bool registered = register_command(
    "view", "Open a scene in a window: orbit/pan/zoom, keys V/B/C/O/T/F toggle the culling stages, space "
            "pauses the animation; a panel shows the frame time and counters",
    [](CLI::App& cmd) -> std::function<int()> {
        auto a = std::make_shared<ViewArgs>();
        cmd.add_option("FILE", a->file, "Scene file or synthetic:parts[:N]|city[:N]|tree[:N]")->required();
        cmd.add_option("--size", a->size, "Window size WxH")->capture_default_str();
        cmd.add_option("--cull", a->cull,
                       "Initial configuration; keys V/B/C/O/T/F and the panel toggle its stages. " +
                           render::cull_spec_help())
            ->capture_default_str();
        cmd.add_option("--contribution-pixels", a->contribution, "Contribution culling threshold")
            ->capture_default_str();
        cmd.add_option("--up", a->up, "Up axis: auto (the file's: z for STEP/IGES, y for OBJ/glTF), x, y, z (signed)")->capture_default_str();
        cmd.add_option("--frames", a->frames, "Exit after N frames, orbiting once; frame i shows animation time i / fps (tests)");
        cmd.add_option("--animation", a->animation,
                       "Play a node animation (.anim.json as `samples f1anim` writes); default: FILE's own (a glb's "
                       "first animation), else its sibling <stem>.anim.json when it exists");
        cmd.add_flag("--no-animation", a->no_animation, "Show the static scene even if the file has an animation");
        add_import_options(cmd, a->opt);
        return [a, &cmd] { return run_view(*a, cmd); };
    });

}  // namespace
}  // namespace cad2sg::cli
#endif  // CAD2SG_HAVE_RENDER
