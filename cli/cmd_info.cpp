// `cad2sg info FILE [--json]`: what a file holds as a scene graph.
#include <fmt/format.h>

#include <iostream>

#include "cad2sg/importers/importer.h"
#include "cad2sg/importers/info.h"
#include "command.h"

namespace cad2sg::cli {
namespace {

struct InfoArgs {
    std::string file;
    bool json = false;
    bool validate = false;
    ImportOptions opt;
};

int run_info(InfoArgs& a, CLI::App& cmd) {
    finish_import_options(a.opt, cmd);
    a.opt.compute_brep_bounds = a.json;
    ImportReport rep;
    Scene s = import_file(a.file, a.opt, rep);
    const SceneStats st = compute_stats(s);
    // The JSON document comes from the importers' library, as Python's Scene.stats() does.
    nlohmann::json j = nlohmann::json::parse(info_json_text(s, rep, a.file, a.validate));
    std::vector<std::string> problems;
    if (a.validate) problems = j["problems"].get<std::vector<std::string>>();
    if (a.json) {
        std::cout << j.dump(2) << "\n";
    } else {
        log_import_warnings(rep);
        fmt::print("file          {}\n", a.file);
        fmt::print("format        {}{}\n", rep.format, rep.unit.empty() ? "" : " (unit " + rep.unit + ")");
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
    }
    return problems.empty() ? 0 : 1;
}

const bool registered = register_command(
    "info", "Print what a file holds: nodes, parts, meshes, triangles, depth, bounds",
    [](CLI::App& cmd) -> std::function<int()> {
        auto a = std::make_shared<InfoArgs>();
        cmd.add_option("FILE", a->file, "STEP, IGES, OBJ or glTF file")->required();
        cmd.add_flag("--json", a->json, "Print JSON instead of a table");
        cmd.add_flag("--validate", a->validate, "Check the scene graph's invariants");
        add_import_options(cmd, a->opt);
        return [a, &cmd] { return run_info(*a, cmd); };
    });

}  // namespace
}  // namespace cad2sg::cli
