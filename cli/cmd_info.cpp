// `cad2sg info FILE [--json [OUT]] [--tree]`: what a file holds as a scene graph, and its
// assembly tree (names, instance counts, triangles and colours per part, like Mayo's and CAD
// Assistant's model tree).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>

#include "cad2sg/graph/errors.h"
#include "cad2sg/importers/importer.h"
#include "cad2sg/importers/info.h"
#include "command.h"

namespace cad2sg::cli {
namespace {

struct InfoArgs {
    std::string file;
    std::string json_out;  ///< "" = text; "-" = JSON on stdout; else a JSON file
    bool json = false;
    bool validate = false;
    bool tree = false;
    ImportOptions opt;
};

std::string hex_color(const glm::vec3& linear) {
    auto c = [](float v) {
        v = std::clamp(v, 0.0f, 1.0f);
        const float s = v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
        return int(std::lround(s * 255.0f));
    };
    return fmt::format("#{:02x}{:02x}{:02x}", c(linear.r), c(linear.g), c(linear.b));
}

/// The distinct colours node `i` draws (sRGB hex), override first.
std::vector<std::string> node_colors(const Scene& s, size_t i) {
    std::vector<std::string> out;
    auto add = [&](int32_t m) {
        const std::string h = m >= 0 && size_t(m) < s.materials.size()
                                  ? hex_color(s.materials[size_t(m)].base_color)
                                  : std::string("default");
        if (std::find(out.begin(), out.end(), h) == out.end()) out.push_back(h);
    };
    if (s.material_override[i] >= 0) {
        add(s.material_override[i]);
    } else if (s.mesh[i] >= 0) {
        for (const Primitive& p : s.meshes[size_t(s.mesh[i])].primitives) add(p.material);
    }
    return out;
}

/// The assembly tree as rows in pre-order, all computed iteratively (a file can nest
/// thousands of levels): per node its depth, drawn triangles below it, parts below it, the
/// number of part instances sharing its mesh, and a signature of its subtree (names, kinds,
/// meshes) so that runs of identical siblings can be shown once with a count.
struct TreeRows {
    std::vector<uint32_t> depth;
    std::vector<uint64_t> triangles;       ///< drawn in the subtree
    std::vector<uint64_t> parts;           ///< geometry nodes in the subtree
    std::vector<uint64_t> mesh_instances;  ///< parts drawing this node's mesh (0 = no mesh)
    std::vector<uint64_t> signature;
};

TreeRows tree_rows(const Scene& s) {
    const size_t n = s.node_count();
    TreeRows t;
    t.depth = s.depths();
    t.triangles.assign(n, 0);
    t.parts.assign(n, 0);
    t.mesh_instances.assign(n, 0);
    t.signature.assign(n, 0);
    std::vector<uint64_t> uses(s.meshes.size(), 0);
    for (size_t i = 0; i < n; ++i)
        if (s.mesh[i] >= 0) ++uses[size_t(s.mesh[i])];
    auto mix = [](uint64_t h, uint64_t v) {
        return (h ^ (v + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2))) * 0xff51afd7ed558ccdull;
    };
    for (size_t i = 0; i < n; ++i) {
        t.signature[i] = mix(mix(std::hash<std::string>{}(s.name[i]), uint64_t(s.kind[i])),
                             uint64_t(int64_t(s.mesh[i]) + 1));
        if (s.mesh[i] >= 0) {
            t.triangles[i] = s.meshes[size_t(s.mesh[i])].triangle_count();
            t.parts[i] = 1;
            t.mesh_instances[i] = uses[size_t(s.mesh[i])];
        }
    }
    // Children before parents: reverse pre-order folds each subtree into its parent.
    for (size_t i = n; i-- > 1;) {
        const auto p = size_t(s.parent[i]);
        t.triangles[p] += t.triangles[i];
        t.parts[p] += t.parts[i];
        t.signature[p] = mix(t.signature[p], t.signature[i]);
    }
    return t;
}

nlohmann::json tree_json(const Scene& s, const TreeRows& t) {
    nlohmann::json rows = nlohmann::json::array();
    for (size_t i = 0; i < s.node_count(); ++i) {
        nlohmann::json r = {{"id", i},
                            {"parent", s.parent[i]},
                            {"depth", t.depth[i]},
                            {"name", s.name[i]},
                            {"kind", to_string(s.kind[i])},
                            {"triangles", t.triangles[i]},
                            {"parts", t.parts[i]}};
        if (s.mesh[i] >= 0) {
            r["mesh"] = s.mesh[i];
            r["mesh_instances"] = t.mesh_instances[i];
            r["colors"] = node_colors(s, i);
        }
        if (!s.source_path[i].empty()) r["source_path"] = s.source_path[i];
        rows.push_back(std::move(r));
    }
    return rows;
}

/// Prints the tree: one line per node, a run of identical siblings (same subtree signature)
/// once with "xN". Indentation stops at 24 levels; deeper lines carry their level instead.
void print_tree(const Scene& s, const TreeRows& t) {
    fmt::print("tree ({} nodes; xN = N identical siblings, mesh shared by K parts = one mesh "
               "drawn K times)\n", s.node_count());
    for (size_t i = 0; i < s.node_count();) {
        // Count the identical siblings that follow i.
        size_t repeat = 1;
        size_t next = i + s.subtree_size[i];
        while (next < s.node_count() && s.parent[next] == s.parent[i] &&
               t.signature[next] == t.signature[i]) {
            ++repeat;
            next += s.subtree_size[next];
        }
        const uint32_t d = t.depth[i];
        const std::string indent =
            d <= 24 ? std::string(size_t(2 * d), ' ')
                    : std::string(48, ' ') + fmt::format("[level {}] ", d);
        std::string line = indent + (s.name[i].empty() ? fmt::format("node {}", i) : s.name[i]);
        if (repeat > 1) line += fmt::format("  x{}", repeat);
        if (s.kind[i] == NodeKind::Geometry && s.mesh[i] >= 0) {
            line += fmt::format("  [part] {} triangles", t.triangles[i]);
            if (t.mesh_instances[i] > 1) line += fmt::format(", mesh shared by {} parts", t.mesh_instances[i]);
            std::string cols;
            for (const auto& c : node_colors(s, i)) cols += (cols.empty() ? "" : " ") + c;
            line += ", " + cols;
        } else if (s.subtree_size[i] > 1) {
            line += fmt::format("  [{}] {} parts, {} triangles", s.kind[i] == NodeKind::Group ? "assembly" : "transform",
                                t.parts[i], t.triangles[i]);
        } else {
            line += fmt::format("  [{} without geometry]", to_string(s.kind[i]));
        }
        fmt::print("{}\n", line);
        if (repeat > 1) {
            i = next;  // the whole run, subtrees included
            continue;
        }
        ++i;
    }
}

int run_info(InfoArgs& a, CLI::App& cmd) {
    // `--json` takes an optional file: "info --json x.step" means the input, not the output.
    if (cmd.count("--json") && a.json_out.empty()) a.json_out = "-";
    if (a.file.empty() && !a.json_out.empty() && a.json_out != "-" &&
        std::filesystem::is_regular_file(a.json_out)) {
        a.file = a.json_out;
        a.json_out = "-";
    }
    if (a.file.empty()) throw UsageError("info: FILE is required (cad2sg info FILE [--json [OUT]])");
    a.json = !a.json_out.empty();
    finish_import_options(a.opt, cmd);
    a.opt.compute_brep_bounds = a.json;
    a.opt.progress = make_progress(true);
    ImportReport rep;
    Scene s = import_file(a.file, a.opt, rep);
    const SceneStats st = compute_stats(s);
    // The JSON document comes from the importers' library, as Python's Scene.stats() does
    // (unit names included); the assembly tree is the CLI's addition on top.
    nlohmann::json j = nlohmann::json::parse(info_json_text(s, rep, a.file, a.validate));
    const TreeRows rows = a.tree ? tree_rows(s) : TreeRows{};
    if (a.tree) j["tree"] = tree_json(s, rows);
    std::vector<std::string> problems;
    if (a.validate) problems = j["problems"].get<std::vector<std::string>>();
    if (a.json) {
        log_import_warnings(rep);  // stderr: stdout carries the JSON alone
        write_json(a.json_out, j);
    } else {
        log_import_warnings(rep);
        fmt::print("file          {}\n", a.file);
        fmt::print("format        {}{}\n", rep.format,
                   rep.unit.empty() ? "" : " (unit " + unit_name(rep) + ")");
        fmt::print("nodes         {} ({} groups, {} transforms, {} parts)\n", st.nodes, st.groups,
                   st.transforms, st.parts);
        fmt::print("meshes        {} unique, {} shared by {} parts\n", st.meshes, st.shared_meshes,
                   st.instanced_parts);
        fmt::print("triangles     {} drawn, {} unique; {} vertices, {} primitives\n", st.triangles,
                   st.unique_triangles, st.vertices, st.primitives);
        fmt::print("materials     {}\n", st.materials);
        fmt::print("max depth     {}\n", st.max_depth);
        std::string levels;
        for (size_t l = 0; l < st.nodes_per_level.size() && l < 32; ++l)
            levels += fmt::format("{}{}", l ? " " : "", st.nodes_per_level[l]);
        if (st.nodes_per_level.size() > 32) levels += " ...";
        fmt::print("per level     {}\n", levels);
        if (!st.bounds.empty()) {
            const auto& b = st.bounds;
            fmt::print("bounds (m)    [{:.6g}, {:.6g}, {:.6g}] .. [{:.6g}, {:.6g}, {:.6g}]  size {:.6g} x {:.6g} x {:.6g}\n",
                       b.min.x, b.min.y, b.min.z, b.max.x, b.max.y, b.max.z, b.size().x,
                       b.size().y, b.size().z);
        }
        if (rep.deviation_samples > 0) fmt::print("deviation     {}\n", deviation_summary(rep));
        for (const auto& [k, v] : s.notes) fmt::print("skipped       {}: {}\n", k, v);
        if (a.validate) {
            fmt::print("valid         {}\n", problems.empty() ? "yes" : "NO");
            for (const auto& p : problems) fmt::print("  {}\n", p);
        }
        if (a.tree) print_tree(s, rows);
    }
    return problems.empty() ? 0 : 1;
}

const bool registered = register_command(
    "info", "Print what a file holds: nodes, parts, meshes, triangles, depth, bounds",
    [](CLI::App& cmd) -> std::function<int()> {
        auto a = std::make_shared<InfoArgs>();
        cmd.add_option("FILE", a->file, "STEP, IGES, OBJ or glTF file");
        cmd.add_option("--json", a->json_out,
                       "JSON instead of a table: on stdout, or into the file given")
            ->expected(0, 1);
        cmd.add_flag("--tree", a->tree,
                     "The assembly tree: names, identical siblings counted, per part its "
                     "triangles, colours and how many parts share its mesh (JSON: a flat "
                     "pre-order list with parent ids)");
        cmd.add_flag("--validate", a->validate, "Check the scene graph's invariants");
        add_import_options(cmd, a->opt);
        return [a, &cmd] { return run_info(*a, cmd); };
    });

}  // namespace
}  // namespace cad2sg::cli
