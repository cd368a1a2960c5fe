// `cad2sg convert IN -o OUT --structure S [...]`: restructure a scene graph (thesis 6.5.1)
// and process its meshes, then write glTF.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>

#include "cad2sg/converters/gltf_writer.h"
#include "cad2sg/converters/mesh_ops.h"
#include "cad2sg/converters/restructure.h"
#include "cad2sg/graph/errors.h"
#include "cad2sg/importers/animation_json.h"
#include "cad2sg/importers/importer.h"
#include "command.h"

namespace cad2sg::cli {
namespace {

struct ConvertArgs {
    std::string in;
    std::string out;
    std::vector<std::string> structures{"original"};
    uint32_t leaf_size = 4;
    uint32_t bvh_bins = 16;
    std::string weld;  // "" = off; "auto" = default eps; else a number
    double normals = -1.0;
    std::vector<double> lods;
    bool check = false;
    std::string json;
    std::string animation;  // --animation FILE
    bool no_animation = false;
    ImportOptions opt;
    GltfWriteOptions gltf;
};

// OUT for the k-th of several structures: "x.glb" -> "x-octree8.glb".
std::filesystem::path output_for(const std::filesystem::path& out, const Structure& st, size_t count) {
    if (count == 1) return out;
    std::string tag = to_string(st);
    tag.erase(std::remove(tag.begin(), tag.end(), ':'), tag.end());
    std::filesystem::path p = out;
    p.replace_filename(out.stem().string() + "-" + tag + out.extension().string());
    return p;
}

double parse_weld_eps(const std::string& s) {
    if (s == "auto") return -1.0;
    double v = 0.0;
    std::istringstream is(s);
    if (!(is >> v) || !is.eof() || !(v >= 0.0))
        throw UsageError(fmt::format("--weld: '{}' is not a distance >= 0 (model units)", s));
    return v;
}

nlohmann::json check_json(const MeshCheck& c) {
    return {{"triangles", c.triangles},
            {"degenerate_triangles", c.degenerate_triangles},
            {"boundary_edges", c.boundary_edges},
            {"boundary_loops", c.boundary_loops},
            {"non_manifold_edges", c.non_manifold_edges},
            {"inconsistent_edges", c.inconsistent_edges}};
}

int run_convert(ConvertArgs& a, CLI::App& cmd) {
    // With `--json -` stdout carries only the JSON; the tables go to stderr.
    std::FILE* human = a.json == "-" ? stderr : stdout;
    finish_import_options(a.opt, cmd);
    // Validate every option before the (possibly long) import.
    std::vector<Structure> structures;
    for (const std::string& spec : a.structures) {
        Structure st = parse_structure(spec);
        st.leaf_size = a.leaf_size;
        st.bvh_bins = a.bvh_bins;
        structures.push_back(st);
    }
    if (structures.empty()) throw UsageError("--structure needs at least one structure");
    const bool weld = !a.weld.empty();
    const double weld_eps = weld ? parse_weld_eps(a.weld) : 0.0;
    for (double r : a.lods)
        if (!(r > 0.0 && r < 1.0)) throw UsageError(fmt::format("--lod: ratio {} must be between 0 and 1", r));
    std::filesystem::path out = a.out;
    const std::string ext = out.extension().string();
    if (ext != ".glb" && ext != ".gltf")
        throw UsageError(fmt::format("output {} must end in .glb or .gltf", out.string()));
    if (std::filesystem::exists(a.in) &&
        std::filesystem::weakly_canonical(out) == std::filesystem::weakly_canonical(a.in))
        throw UsageError("output " + out.string() + " would overwrite the input");
    a.opt.progress = make_progress(true);
    a.gltf.generator = "cad2sg " CAD2SG_VERSION;

    const auto t0 = std::chrono::steady_clock::now();
    ImportReport rep;
    Scene s = import_file(a.in, a.opt, rep);
    log_import_warnings(rep);
    // The node animation to write: --animation, else the input's own (a glb's), else the
    // samples' <stem>.anim.json beside it. Its node ids are the imported Scene's, which only
    // the `original` structure keeps.
    std::optional<Animation> anim;
    std::string anim_source;
    if (!a.animation.empty()) {
        anim = load_animation_json(a.animation, s);
        anim_source = a.animation;
    } else if (!a.no_animation && !rep.animation.empty()) {
        anim = std::move(rep.animation);
        anim_source = a.in + " (its own animation)";
    } else if (!a.no_animation) {
        if (const auto sib = sibling_animation_file(a.in); !sib.empty()) {
            anim = load_animation_json(sib, s);
            anim_source = sib.string();
        }
    }
    if (anim && anim->empty()) anim.reset();
    if (anim) {
        for (const Structure& st : structures)
            if (st.kind != StructureKind::Original)
                throw UsageError(fmt::format("{}: an animation ({}) moves nodes of the original graph; write it with "
                                             "--structure original, or drop it with --no-animation",
                                             to_string(st), anim_source));
        a.gltf.animation = &*anim;
        fmt::print(human, "animation: {} tracks, {:.2f} s loop, from {}\n", anim->tracks.size(), anim->period(),
                   anim_source);
    }
    const SceneStats before = compute_stats(s);
    if (before.parts == 0 || before.triangles == 0)
        throw InputError(a.in, "no geometry to write (0 triangulated parts)");
    fmt::print(human, "{}: {} parts, {} nodes, depth {}, {} triangles\n", a.in, before.parts, before.nodes,
               before.max_depth, before.triangles);
    if (rep.deviation_samples > 0) fmt::print(human, "tessellation deviation: {}\n", deviation_summary(rep));

    nlohmann::json j;
    j["input"] = a.in;
    j["import"] = import_report_json(rep);
    j["input_stats"] = stats_json(before);
    if (anim) j["animation"] = {{"source", anim_source}, {"tracks", anim->tracks.size()}, {"loop_s", anim->period()}};

    if (weld) {
        // With --normals the normals are rebuilt anyway: weld positions only.
        const WeldResult w = weld_scene(s, weld_eps, a.normals < 0.0);
        fmt::print(human, "weld: {} -> {} vertices, {} collapsed triangles removed\n", w.vertices_before,
                   w.vertices_after, w.triangles_removed);
        j["weld"] = {{"eps", weld_eps}, {"vertices_before", w.vertices_before},
                     {"vertices_after", w.vertices_after}, {"triangles_removed", w.triangles_removed}};
    }
    if (a.normals >= 0.0) {
        recompute_normals_scene(s, a.normals);
        fmt::print(human, "normals: recomputed with a {:g} degree crease angle\n", a.normals);
        j["normals_crease_deg"] = a.normals;
    }
    if (a.check) {
        const std::vector<PartCheck> parts = check_parts(s);
        size_t open = 0, nonman = 0, flipped = 0, shown = 0;
        nlohmann::json jp = nlohmann::json::array();
        for (const PartCheck& p : parts) {
            const MeshCheck& c = p.check;
            open += c.boundary_edges > 0;
            nonman += c.non_manifold_edges > 0;
            flipped += c.inconsistent_edges > 0;
            if (c.closed() && c.inconsistent_edges == 0) continue;
            nlohmann::json e = check_json(c);
            e["node"] = p.node;
            e["name"] = s.name[p.node];
            e["mesh"] = p.mesh;
            jp.push_back(std::move(e));
            if (shown++ < 20)
                fmt::print(human, "  check {}: {} boundary loops ({} edges), {} non-manifold edges, {} flipped edges\n",
                           s.name[p.node].empty() ? fmt::format("node {}", p.node) : s.name[p.node],
                           c.boundary_loops, c.boundary_edges, c.non_manifold_edges, c.inconsistent_edges);
        }
        if (shown > 20) fmt::print(human, "  ... and {} more parts with problems (see --json)\n", shown - 20);
        fmt::print(human, "check: {} parts, {} open, {} with non-manifold edges, {} with flipped edges\n",
                   parts.size(), open, nonman, flipped);
        j["check"] = {{"parts", parts.size()}, {"open", open}, {"non_manifold", nonman},
                      {"flipped", flipped}, {"problems", jp}};
    }
    if (!a.lods.empty()) {
        const LodResult l = generate_lods(s, a.lods, a.opt.threads);
        fmt::print(human, "lod: {} levels for {} meshes, {} -> {} triangles over all levels, {:.2f} s\n",
                   l.lod_meshes, l.meshes, l.triangles_before, l.triangles_lods, l.seconds);
        j["lod"] = {{"ratios", a.lods}, {"lod_meshes", l.lod_meshes}, {"meshes", l.meshes},
                    {"triangles_before", l.triangles_before}, {"triangles_lods", l.triangles_lods},
                    {"seconds", l.seconds}};
    }

    if (out.has_parent_path()) {
        std::error_code ec;
        std::filesystem::create_directories(out.parent_path(), ec);
    }
    fmt::print(human, "{:<12} {:>10} {:>8} {:>7} {:>12}   output\n", "structure", "build ms", "nodes", "depth",
               "inner vol");
    nlohmann::json js = nlohmann::json::array();
    int rc = 0;
    for (size_t k = 0; k < structures.size(); ++k) {
        const Structure& st = structures[k];
        RestructureReport r;
        // The last structure may take the scene's meshes; the others copy them.
        Scene g = k + 1 == structures.size() ? restructure(std::move(s), st, &r) : restructure(s, st, &r);
        const std::vector<std::string> problems = g.validate();
        for (const auto& p : problems) spdlog::error("{} graph invalid: {}", to_string(st), p);
        if (!problems.empty()) {
            rc = 1;
            continue;
        }
        const std::filesystem::path path = output_for(out, st, structures.size());
        const GltfWriteReport w = write_gltf(g, path, a.gltf);
        fmt::print(human, "{:<12} {:>10.2f} {:>8} {:>7} {:>12.3f}   {} ({} bytes)\n", to_string(st),
                   r.build_seconds * 1e3, r.nodes, r.depth, r.inner_volume_ratio, path.string(), w.bytes);
        if (a.gltf.draco)
            fmt::print(human, "{:<12} Draco position error: max {:.3g} m, rms {:.3g} m\n", "",
                       w.draco_max_error, w.draco_rms_error);
        nlohmann::json e = {{"structure", to_string(st)},
                            {"leaf_size", st.leaf_size},
                            {"build_seconds", r.build_seconds},
                            {"nodes", r.nodes},
                            {"parts", r.parts},
                            {"inner_nodes", r.inner_nodes},
                            {"depth", r.depth},
                            {"inner_volume_ratio", r.inner_volume_ratio},
                            {"output", path.string()},
                            {"output_bytes", w.bytes},
                            {"write_seconds", w.seconds}};
        if (a.gltf.draco) e["draco_error_m"] = {{"max", w.draco_max_error}, {"rms", w.draco_rms_error}};
        if (a.gltf.strips && !a.gltf.draco) {
            fmt::print(human, "{:<12} strips: {:.2f} indices per triangle (lists: 3)\n", "",
                       indices_per_triangle(w));
            e["indices_per_triangle"] = indices_per_triangle(w);
        }
        if (a.gltf.quantize) {
            fmt::print(human, "{:<12} quantization error: {}\n", "", quantize_summary(w));
            e["quantize_error"] = {{"max_m", w.quantize_max_error},
                                   {"max_normal_deg", w.quantize_max_normal_deg}};
        }
        js.push_back(std::move(e));
    }
    j["structures"] = js;
    j["draco"] = a.gltf.draco;
    j["total_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!a.json.empty()) write_json(a.json, j);
    return rc;
}

const bool registered = register_command(
    "convert",
    "Restructure the scene graph (original, flat, depth:N, octree:N, octree, bvh), process meshes, "
    "write glTF",
    [](CLI::App& cmd) -> std::function<int()> {
        auto a = std::make_shared<ConvertArgs>();
        cmd.add_option("IN", a->in, "Input file (STEP, IGES, OBJ, glTF)")->required();
        cmd.add_option("-o,--output", a->out,
                       "Output .glb or .gltf; with several structures, one file each named OUT-<structure>.glb")
            ->required();
        cmd.add_option("-s,--structure", a->structures,
                       "Graph structure(s), comma-separated: original (as imported); flat (every part under "
                       "the root, world transform baked in); depth:N (at most N levels below the root, "
                       "deeper parts hoisted keeping their world transform); octree:N (thesis 6.5.1: parts "
                       "sorted by box centre into cells of the scene's bounding cube, at most N levels, "
                       "empty cells dropped, one-child cells collapsed); octree (unlimited: until a cell "
                       "holds at most --leaf-size parts); bvh (binned SAH BVH over the part boxes)")
            ->delimiter(',')
            ->default_str("original");
        cmd.add_option("--leaf-size", a->leaf_size, "octree/bvh: parts per leaf (default 4)")
            ->check(CLI::Range(1u, 1000000u));
        cmd.add_option("--bvh-bins", a->bvh_bins, "bvh: SAH bins per axis (default 16)")->check(CLI::Range(2u, 256u));
        cmd.add_option("--weld", a->weld,
                       "Merge duplicate vertices within EPS (model units; without EPS: 1e-6 of each mesh's "
                       "size; 0: bit-equal). Keeps normal/UV seams unless --normals rebuilds them")
            ->expected(0, 1)
            ->default_str("auto");
        cmd.add_option("--normals", a->normals,
                       "Recompute normals with this crease angle in degrees (0 flat .. 180 smooth)")
            ->check(CLI::Range(0.0, 180.0));
        cmd.add_option("--lod", a->lods,
                       "Level-of-detail ratios, comma-separated (e.g. 0.5,0.25): quadric-decimated copies of "
                       "every mesh, kept as extra meshes of the part (Scene::mesh_lods)")
            ->delimiter(',');
        cmd.add_flag("--check", a->check,
                     "Report boundary loops, non-manifold and flipped edges per part");
        add_draco_options(cmd, a->gltf,
                          "Compress meshes with KHR_draco_mesh_compression; prints the position error it causes");
        cmd.add_option("--json", a->json, "Write the report as JSON to this file ('-' for stdout)");
        cmd.add_option("--animation", a->animation,
                       "Write this node animation (.anim.json as `samples f1anim` writes) as a glTF animation; "
                       "default: IN's own (a glb's) or its sibling <stem>.anim.json when it exists");
        cmd.add_flag("--no-animation", a->no_animation, "Write no animation even if IN has one or one is beside it");
        add_import_options(cmd, a->opt);
        return [a, &cmd] {
            // `--weld` without a value leaves the default string.
            if (cmd.count("--weld") && a->weld.empty()) a->weld = "auto";
            return run_convert(*a, cmd);
        };
    });

}  // namespace
}  // namespace cad2sg::cli
