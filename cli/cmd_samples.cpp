// `cad2sg samples NAME -o OUT.step [--scale S] [--seed N]`, `cad2sg samples --list`,
// `cad2sg samples NAME --describe`: the generated sample scenes (samples/).
#ifdef CAD2SG_HAVE_SAMPLES
#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <optional>
#include <vector>

#include "cad2sg/graph/errors.h"
#include "cad2sg/importers/importer.h"
#include "cad2sg/samples/samples.h"
#ifdef CAD2SG_HAVE_RENDER
#include "cad2sg/render/depth_complexity.h"
#endif
#include "command.h"

namespace cad2sg::cli {
namespace {

struct SamplesArgs {
    std::string name;
    std::string out;
    double scale = 0.0;  // 0 = the sample's default scale
    uint64_t seed = 1;
    int detail = 1;  // 1 = as designed (the default files)
    bool list = false;
    bool describe = false;
    bool json = false;
    std::string json_out;  ///< "-" = stdout, else a file (with --json)
    bool quiet_progress = false;
};

std::string human_bytes(uint64_t b) {
    if (b >= (1u << 20)) return fmt::format("{:.2f} MB", b / 1048576.0);
    if (b >= 1024) return fmt::format("{:.1f} KB", b / 1024.0);
    return fmt::format("{} B", b);
}

/// `--list`: every sample (or only NAME), with its default scale and part counts. With
/// `--json`, each entry also has `designed`: the counts at `--scale` (default: the sample's
/// default scale) and `--seed`, from the generator's model alone (no geometry is built).
int run_list(const SamplesArgs& a) {
    std::vector<samples::SampleInfo> which;
    if (a.name.empty()) which = samples::catalogue();
    else which.push_back(samples::find_sample(a.name));
    nlohmann::json arr = nlohmann::json::array();
    if (!a.json)
        fmt::print("{:<10} {:>7} {:>12} {:>12}  {}\n", "sample", "default", "parts@def", "parts@1",
                   "description");
    for (const auto& s : which) {
        const auto at_def = samples::designed_counts(s.name, s.default_scale, a.seed);
        const auto at_one = samples::designed_counts(s.name, 1.0, a.seed);
        if (a.json) {
            const double scale = a.scale == 0.0 ? s.default_scale : a.scale;
            const auto at = samples::designed_counts(s.name, scale, a.seed);
            const auto& b = at.bounds;
            arr.push_back({{"name", s.name},
                           {"description", s.description},
                           {"default_scale", s.default_scale},
                           {"parts_at_default_scale", at_def.parts},
                           {"parts_at_scale_1", at_one.parts},
                           {"unique_parts_at_scale_1", at_one.unique_parts},
                           {"triangles_at_scale_1", s.triangles_at_scale_1},
                           {"designed",
                            {{"scale", scale},
                             {"seed", a.seed},
                             {"parts", at.parts},
                             {"unique_parts", at.unique_parts},
                             {"assemblies", at.assemblies},
                             {"components", at.components},
                             {"depth", at.depth},
                             {"bounds", {{"min", {b.min.x, b.min.y, b.min.z}}, {"max", {b.max.x, b.max.y, b.max.z}}}}}}});
        } else {
            fmt::print("{:<10} {:>7g} {:>12} {:>12}  {}\n", s.name, s.default_scale, at_def.parts,
                       at_one.parts, s.description);
        }
    }
    if (a.json) write_json(a.json_out, arr);
    return 0;
}

/// Generates into `out` (or a temporary file), then imports it to count triangles at the
/// default deflection.
int run_describe(const SamplesArgs& a, double scale) {
    namespace fs = std::filesystem;
    const auto& info = samples::find_sample(a.name);
    fs::path out = a.out;
    fs::path tmpdir;
    if (out.empty()) {
        tmpdir = fs::temp_directory_path() / fmt::format("cad2sg-describe-{}", ::getpid());
        fs::create_directories(tmpdir);
        out = tmpdir / (a.name + ".step");
    }
    struct Cleanup {
        fs::path dir;
        ~Cleanup() {
            std::error_code ec;
            if (!dir.empty()) fs::remove_all(dir, ec);
        }
    } cleanup{tmpdir};

    const auto res =
        samples::generate(a.name, scale, a.seed, out, make_progress(!a.quiet_progress), a.detail);
    nlohmann::json j;
    j["sample"] = a.name;
    j["scale"] = scale;
    j["seed"] = a.seed;
    j["detail"] = a.detail;
    j["parts"] = res.counts.parts;
    j["unique_parts"] = res.counts.unique_parts;
    j["assemblies"] = res.counts.assemblies;
    j["components"] = res.counts.components;
    j["depth"] = res.counts.depth;
    j["step_bytes"] = res.step_bytes;
    j["generate_seconds"] = res.seconds;
    const auto& b = res.counts.bounds;
    j["bounds"] = {{"min", {b.min.x, b.min.y, b.min.z}}, {"max", {b.max.x, b.max.y, b.max.z}}};

    std::string tri_line;
    std::optional<double> depth_complexity = info.depth_complexity;
    std::string dc_note = "not measured (needs the renderer)";
    try {
        ImportOptions opt;
        ImportReport rep;
        const Scene s = import_file(out, opt, rep);
        const SceneStats st = compute_stats(s);
        j["triangles"] = st.triangles;
        j["imported"] = stats_json(st);
        tri_line = fmt::format("{} drawn, {} unique (imported at the default deflection)", st.triangles,
                               st.unique_triangles);
#ifdef CAD2SG_HAVE_RENDER
        // Average depth complexity over an orbit of views (render::measure_depth_complexity's
        // defaults: 8 views, 256x192), measured headless; a missing GL context is reported.
        try {
            render::DepthComplexityOptions dco;
            dco.up = s.up_axis == UpAxis::Z ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0);
            const auto dc = render::measure_depth_complexity(s, dco);
            depth_complexity = dc.mean_covered;
            dc_note = fmt::format("measured over {} orbit views at {}x{}", dco.views, dco.width, dco.height);
        } catch (const std::exception& e) {
            spdlog::warn("samples: depth complexity not measured: {}", e.what());
        }
#endif
    } catch (const InputError& e) {
        // The STEP importer may not exist yet: fall back to meshing the unique parts here.
        spdlog::warn("samples: cannot import the generated file ({}); estimating triangles", e.what());
        const uint64_t est = samples::estimate_triangles(a.name, scale, a.seed, a.detail);
        j["triangles"] = est;
        j["triangles_estimated"] = true;
        tri_line = fmt::format("{} drawn (estimated: unique parts meshed at the default deflection)", est);
    }
    // Average depth complexity needs the renderer; reported once it is measured, never guessed.
    if (depth_complexity) j["depth_complexity"] = *depth_complexity;
    else j["depth_complexity"] = nullptr;

    if (a.json) {
        write_json(a.json_out, j);
        return 0;
    }
    fmt::print("sample        {} (scale {:g}, seed {}, detail {})\n", a.name, scale, a.seed, a.detail);
    fmt::print("parts         {} instances, {} unique\n", res.counts.parts, res.counts.unique_parts);
    fmt::print("assemblies    {} products, {} components\n", res.counts.assemblies, res.counts.components);
    fmt::print("depth         {} assembly levels\n", res.counts.depth);
    fmt::print("triangles     {}\n", tri_line);
    fmt::print("bounds (m)    [{:.6g}, {:.6g}, {:.6g}] .. [{:.6g}, {:.6g}, {:.6g}]\n", b.min.x, b.min.y,
               b.min.z, b.max.x, b.max.y, b.max.z);
    fmt::print("step file     {} in {:.2f} s\n", human_bytes(res.step_bytes), res.seconds);
    fmt::print("depth cplx    {}\n", depth_complexity
                                         ? fmt::format("{:.2f} ({})", *depth_complexity, dc_note)
                                         : dc_note);
    return 0;
}

int run_samples(SamplesArgs& a) {
    if (a.list) return run_list(a);
    if (a.name.empty()) throw UsageError("samples: give a sample NAME (see cad2sg samples --list)");
    const auto& info = samples::find_sample(a.name);
    const double scale = a.scale == 0.0 ? info.default_scale : a.scale;
    if (a.describe) return run_describe(a, scale);
    if (a.out.empty()) throw UsageError("samples: give an output file with -o OUT.step");
    const auto res =
        samples::generate(a.name, scale, a.seed, a.out, make_progress(!a.quiet_progress), a.detail);
    if (a.json) {
        nlohmann::json j{{"sample", a.name},           {"scale", scale},
                         {"seed", a.seed},             {"detail", a.detail},
                         {"parts", res.counts.parts},
                         {"unique_parts", res.counts.unique_parts}, {"depth", res.counts.depth},
                         {"step_bytes", res.step_bytes}, {"seconds", res.seconds}};
        nlohmann::json files = nlohmann::json::array();
        for (const auto& f : res.files) files.push_back(f.string());
        j["files"] = files;
        write_json(a.json_out, j);
    } else {
        spdlog::info("{}: {} parts ({} unique, depth {}), {} in {:.2f} s", a.out, res.counts.parts,
                     res.counts.unique_parts, res.counts.depth, human_bytes(res.step_bytes), res.seconds);
        for (size_t i = 1; i < res.files.size(); ++i) spdlog::info("also wrote {}", res.files[i].string());
    }
    return 0;
}

const bool registered = register_command(
    "samples", "Generate a sample CAD assembly as STEP (picker, boombox, f1, city, ...)",
    [](CLI::App& cmd) -> std::function<int()> {
        auto a = std::make_shared<SamplesArgs>();
        cmd.add_option("NAME", a->name, "Sample name (see --list)");
        cmd.add_option("-o,--output", a->out, "Output STEP file");
        cmd.add_option("--scale", a->scale,
                       "Multiplies part counts (1 = the thesis's size; default: the sample's default scale)");
        cmd.add_option("--seed", a->seed, "Random seed (same seed, same file)");
        cmd.add_option("--detail", a->detail,
                       fmt::format("Heavier geometry: about N times the triangles per part from small real "
                                   "features (rivet and bolt heads, beads), same parts and structure; 1 (default) = "
                                   "the sample as designed. E.g. city/bigcity 20, f1 9, picker 2 reach the "
                                   "thesis's triangle budgets (docs/samples.md). 1..{}",
                                   samples::kMaxDetail));
        cmd.add_flag("--list", a->list,
                     "List the samples (or only NAME) with default scale and part counts; with --json, "
                     "also the designed counts at --scale/--seed");
        cmd.add_flag("--describe", a->describe,
                     "Generate (to -o or a temporary file), import, and print parts, unique parts, depth, triangles");
        cmd.add_option("--json", a->json_out,
                       "JSON instead of text: on stdout, or into the file given")
            ->expected(0, 1);
        cmd.add_flag("--no-progress", a->quiet_progress, "No progress display");
        return [a, &cmd]() -> int {
            a->json = cmd.count("--json") > 0;
            if (a->json && a->json_out.empty()) a->json_out = "-";
            // "samples --json city": the word after --json was the sample's name.
            if (a->json && a->name.empty() && a->json_out != "-" &&
                a->json_out.find_first_of("./") == std::string::npos) {
                a->name = a->json_out;
                a->json_out = "-";
            }
            if (cmd.count("--scale") && !(a->scale > 0.0 && std::isfinite(a->scale)))
                throw UsageError(fmt::format("--scale must be a number > 0 (got {})", a->scale));
            samples::check_detail(a->detail);
            return run_samples(*a);
        };
    });

}  // namespace
}  // namespace cad2sg::cli
#endif  // CAD2SG_HAVE_SAMPLES
