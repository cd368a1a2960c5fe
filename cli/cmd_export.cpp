// The main job: `cad2sg FILE [-o OUT]` converts a CAD file to glTF 2.0.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "cad2sg/converters/gltf_writer.h"
#include "cad2sg/graph/errors.h"
#include "cad2sg/importers/importer.h"
#include "command.h"

namespace cad2sg::cli {
namespace {

struct MainArgs {
    std::string file;
    std::string out;
    std::string json;
    ImportOptions opt;
    GltfWriteOptions gltf;
};

std::string human_bytes(size_t b) {
    if (b >= (1u << 20)) return fmt::format("{:.2f} MB", b / 1048576.0);
    if (b >= 1024) return fmt::format("{:.1f} KB", b / 1024.0);
    return fmt::format("{} B", b);
}

}  // namespace

std::function<int()> setup_main_job(CLI::App& app) {
    auto a = std::make_shared<MainArgs>();
    app.add_option("FILE", a->file, "Input file (STEP, IGES, OBJ, glTF): converted to glTF");
    app.add_option("-o,--output", a->out, "Output .glb or .gltf (default: FILE with .glb, beside it)");
    app.add_option("--json", a->json, "Write the summary as JSON to this file ('-' for stdout)");
    add_draco_options(app, a->gltf, "Compress meshes with KHR_draco_mesh_compression");
    add_import_options(app, a->opt);

    return [a, &app]() -> int {
        if (a->file.empty()) {
            std::fputs(app.help().c_str(), stdout);
            return 64;
        }
        finish_import_options(a->opt, app);
        std::filesystem::path out = a->out;
        if (out.empty()) out = std::filesystem::path(a->file).replace_extension(".glb");
        if (std::filesystem::weakly_canonical(out) == std::filesystem::weakly_canonical(a->file))
            throw UsageError("output " + out.string() + " would overwrite the input");
        a->opt.progress = make_progress(true);

        const auto t0 = std::chrono::steady_clock::now();
        ImportReport rep;
        Scene s = import_file(a->file, a->opt, rep);
        log_import_warnings(rep);
        const SceneStats st = compute_stats(s);
        if (st.parts == 0 || st.triangles == 0)
            throw InputError(a->file, "no geometry to write (0 triangulated parts)");
        if (out.has_parent_path()) {
            std::error_code ec;
            std::filesystem::create_directories(out.parent_path(), ec);
        }
        const GltfWriteReport w = write_gltf(s, out, a->gltf);
        const double total =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

        // With `--json -` stdout carries only the JSON; the human summary goes to stderr.
        std::FILE* human = a->json == "-" ? stderr : stdout;
        fmt::print(human, "{} -> {}\n", a->file, out.string());
        fmt::print(human, "  {} parts ({} instanced), {} unique meshes, {} materials, {} triangles\n",
                   st.parts, st.instanced_parts, st.meshes, st.materials, st.triangles);
        fmt::print(human, "  output {}{}; read {:.2f} s, tessellate {:.2f} s, write {:.2f} s, total {:.2f} s\n",
                   human_bytes(w.bytes),
                   a->gltf.draco ? " (Draco)" : a->gltf.quantize ? " (quantized)" : "", rep.read_seconds,
                   rep.tessellate_seconds, w.seconds, total);
        if (rep.deviation_samples > 0)
            fmt::print(human, "  tessellation deviation from the B-rep: max {:.3g} m, rms {:.3g} m ({} points)\n",
                       rep.deviation_max, rep.deviation_rms, rep.deviation_samples);
        if (a->gltf.quantize)
            fmt::print(human, "  quantization error: positions max {:.3g} m, normals max {:.2f} deg\n",
                       w.quantize_max_error, w.quantize_max_normal_deg);
        if (!rep.warnings.empty()) fmt::print(human, "  {} warning(s)\n", rep.warnings.size());

        if (!a->json.empty()) {
            nlohmann::json j = stats_json(st);
            j["input"] = a->file;
            j["output"] = out.string();
            j["output_bytes"] = w.bytes;
            j["draco"] = a->gltf.draco;
            j["import"] = import_report_json(rep);
            j["skipped"] = s.notes;
            j["seconds"] = {{"read", rep.read_seconds},
                            {"tessellate", rep.tessellate_seconds},
                            {"write", w.seconds},
                            {"total", total}};
            j["gltf"] = {{"meshes", w.gltf_meshes}, {"nodes", w.gltf_nodes},
                         {"accessors", w.accessors}};
            if (a->gltf.draco)
                j["draco_error_m"] = {{"max", w.draco_max_error}, {"rms", w.draco_rms_error}};
            j["quantize"] = a->gltf.quantize;
            if (a->gltf.quantize)
                j["quantize_error"] = {{"max_m", w.quantize_max_error},
                                       {"max_normal_deg", w.quantize_max_normal_deg}};
            write_json(a->json, j);
        }
        return 0;
    };
}

}  // namespace cad2sg::cli
