// The main job: `cad2sg FILE [-o OUT]` converts a CAD file to glTF 2.0; `cad2sg FILE...`
// converts several, one after the other.
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <vector>

#include "cad2sg/converters/gltf_writer.h"
#include "cad2sg/graph/errors.h"
#include "cad2sg/importers/importer.h"
#include "command.h"

namespace cad2sg::cli {
namespace {

struct MainArgs {
    std::vector<std::string> files;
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

/// Converts `file` to `out`, prints its summary to `human` and returns its JSON report
/// (`batch`: the caller has printed the file's name already). Throws InputError / OutputError.
nlohmann::json convert_one(const MainArgs& a, const std::string& file,
                           const std::filesystem::path& out, std::FILE* human, bool batch = false) {
    ImportOptions opt = a.opt;
    opt.progress = make_progress(true);
    const auto t0 = std::chrono::steady_clock::now();
    ImportReport rep;
    Scene s = import_file(file, opt, rep);
    log_import_warnings(rep);
    const SceneStats st = compute_stats(s);
    if (st.parts == 0 || st.triangles == 0)
        throw InputError(file, "no geometry to write (0 triangulated parts)");
    if (out.has_parent_path()) {
        std::error_code ec;
        std::filesystem::create_directories(out.parent_path(), ec);
    }
    const GltfWriteReport w = write_gltf(s, out, a.gltf);
    const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

    if (batch)
        fmt::print(human, "  -> {}\n", out.string());
    else
        fmt::print(human, "{} -> {}\n", file, out.string());
    fmt::print(human, "  {} parts ({} instanced), {} unique meshes, {} materials, {} triangles\n",
               st.parts, st.instanced_parts, st.meshes, st.materials, st.triangles);
    fmt::print(human, "  output {}{}; read {:.2f} s, tessellate {:.2f} s, write {:.2f} s, total {:.2f} s\n",
               human_bytes(w.bytes),
               a.gltf.draco ? " (Draco)" : a.gltf.quantize ? " (quantized)" : "", rep.read_seconds,
               rep.tessellate_seconds, w.seconds, total);
    if (rep.deviation_samples > 0)
        fmt::print(human, "  tessellation deviation: {}\n", deviation_summary(rep));
    if (a.gltf.quantize)
        fmt::print(human, "  quantization error: {}\n", quantize_summary(w));
    if (!rep.warnings.empty()) fmt::print(human, "  {} warning(s)\n", rep.warnings.size());

    nlohmann::json j = stats_json(st);
    j["input"] = file;
    j["output"] = out.string();
    j["output_bytes"] = w.bytes;
    j["draco"] = a.gltf.draco;
    j["import"] = import_report_json(rep);
    j["skipped"] = s.notes;
    j["seconds"] = {{"read", rep.read_seconds},
                    {"tessellate", rep.tessellate_seconds},
                    {"write", w.seconds},
                    {"total", total}};
    j["gltf"] = {{"meshes", w.gltf_meshes}, {"nodes", w.gltf_nodes}, {"accessors", w.accessors}};
    if (a.gltf.draco) j["draco_error_m"] = {{"max", w.draco_max_error}, {"rms", w.draco_rms_error}};
    j["quantize"] = a.gltf.quantize;
    if (a.gltf.quantize)
        j["quantize_error"] = {{"max_m", w.quantize_max_error},
                               {"max_normal_deg", w.quantize_max_normal_deg}};
    return j;
}

/// Where each input goes: beside it with .glb, or into the directory `out_dir`. Throws
/// UsageError if -o is not a directory, two inputs would write one file, or an output would
/// overwrite an input.
std::vector<std::filesystem::path> batch_outputs(const std::vector<std::string>& files,
                                                 const std::filesystem::path& out_dir) {
    namespace fs = std::filesystem;
    const std::string ext = out_dir.extension().string();
    if (!out_dir.empty() && ((fs::exists(out_dir) && !fs::is_directory(out_dir)) ||
                             (!fs::exists(out_dir) && (ext == ".glb" || ext == ".gltf"))))
        throw UsageError("with several input files, -o must name a directory, not the file " +
                         out_dir.string());
    std::vector<fs::path> outs;
    std::map<fs::path, std::string> taken;
    std::set<fs::path> inputs;
    for (const auto& f : files) inputs.insert(fs::weakly_canonical(f));
    for (const auto& f : files) {
        fs::path o = out_dir.empty() ? fs::path(f).replace_extension(".glb")
                                     : out_dir / fs::path(f).filename().replace_extension(".glb");
        const fs::path key = fs::weakly_canonical(o);
        if (auto [it, fresh] = taken.emplace(key, f); !fresh)
            throw UsageError(it->second + " and " + f + " would both be written to " + o.string());
        if (inputs.count(key)) throw UsageError("output " + o.string() + " would overwrite an input");
        outs.push_back(std::move(o));
    }
    return outs;
}

}  // namespace

std::function<int()> setup_main_job(CLI::App& app) {
    auto a = std::make_shared<MainArgs>();
    app.add_option("FILE", a->files,
                   "Input file(s) (STEP, IGES, OBJ, glTF): converted to glTF. Several files are "
                   "converted one after the other, each beside its input or into the directory "
                   "-o names; a file that fails is reported and the others go on");
    app.add_option("-o,--output", a->out,
                   "Output .glb or .gltf (default: FILE with .glb, beside it); with several "
                   "files, a directory");
    app.add_option("--json", a->json,
                   "Write the summary as JSON to this file ('-' for stdout); with several files, "
                   "{\"files\": [...]}");
    add_draco_options(app, a->gltf, "Compress meshes with KHR_draco_mesh_compression");
    add_import_options(app, a->opt);

    return [a, &app]() -> int {
        if (a->files.empty()) {
            std::fputs(app.help().c_str(), stdout);
            return 64;
        }
        finish_import_options(a->opt, app);
        // With `--json -` stdout carries only the JSON; the human summary goes to stderr.
        std::FILE* human = a->json == "-" ? stderr : stdout;
        if (a->files.size() == 1) {
            const std::string& file = a->files[0];
            std::filesystem::path out = a->out;
            if (out.empty()) out = std::filesystem::path(file).replace_extension(".glb");
            if (std::filesystem::weakly_canonical(out) == std::filesystem::weakly_canonical(file))
                throw UsageError("output " + out.string() + " would overwrite the input");
            const nlohmann::json j = convert_one(*a, file, out, human);
            if (!a->json.empty()) write_json(a->json, j);
            return 0;
        }

        // Batch: every file, in order; failures are reported and counted, not fatal.
        const auto outs = batch_outputs(a->files, a->out);
        const auto t0 = std::chrono::steady_clock::now();
        nlohmann::json results = nlohmann::json::array();
        size_t failed = 0;
        int code = 0;
        for (size_t k = 0; k < a->files.size(); ++k) {
            const std::string& file = a->files[k];
            fmt::print(human, "[{}/{}] {}\n", k + 1, a->files.size(), file);
            std::fflush(human);
            try {
                results.push_back(convert_one(*a, file, outs[k], human, true));
            } catch (const Error& e) {
                // A bad input (exit 2) or an output that cannot be written (3) fails this
                // file only; a usage error ends the batch.
                if (dynamic_cast<const UsageError*>(&e)) throw;
                const int c = dynamic_cast<const OutputError*>(&e) ? 3 : 2;
                std::fflush(human);
                spdlog::error("{}", e.what());
                results.push_back({{"input", file}, {"error", e.what()}, {"exit_code", c}});
                ++failed;
                code = code ? code : c;
            }
        }
        const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        fmt::print(human, "converted {} of {} files{} in {:.2f} s\n", a->files.size() - failed,
                   a->files.size(), failed ? fmt::format(" ({} failed)", failed) : "", total);
        if (!a->json.empty())
            write_json(a->json, {{"files", results},
                                 {"converted", a->files.size() - failed},
                                 {"failed", failed},
                                 {"seconds", total}});
        return code;
    };
}

}  // namespace cad2sg::cli
