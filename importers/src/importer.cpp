#include "cad2sg/importers/importer.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <fstream>

#include "cad2sg/graph/errors.h"
#include "cad2sg/graph/finite.h"
#include "registry.h"

namespace cad2sg {

namespace {

std::string node_label(const Scene& s, size_t i) {
    std::string out = "node " + std::to_string(i);
    if (i < s.name.size() && !s.name[i].empty()) out += " '" + s.name[i] + "'";
    return out;
}

}  // namespace

void reject_non_finite(const Scene& s, const std::string& file) {
    // Every importer checks the numbers it parses; this is the net under all of them for what
    // only appears once numbers are combined (a world matrix that overflows to infinity under
    // nested scales of 1e200, a box of vertices near DBL_MAX) or an importer that misses one.
    // Non-finite values would reach the renderer's projections and the culling's comparisons
    // (a NaN compares false both ways, so a box "outside" nothing is never culled or always).
    for (size_t m = 0; m < s.meshes.size(); ++m) {
        const Mesh& me = s.meshes[m];
        bool ok = true;
        for (const auto& p : me.positions)
            if (!all_finite(p)) {
                ok = false;
                break;
            }
        if (ok) continue;
        for (size_t i = 0; i < s.node_count(); ++i)
            if (s.mesh[i] == static_cast<int32_t>(m))
                throw InputError(
                    file, node_label(s, i) + ": mesh vertex with NaN or infinite coordinates");
        throw InputError(file,
                         "mesh " + std::to_string(m) + ": vertex with NaN or infinite coordinates");
    }
    for (size_t i = 0; i < s.node_count(); ++i) {
        if (!all_finite(s.local[i]))
            throw InputError(file, node_label(s, i) + ": transform holds NaN or infinite values");
        if (!all_finite(s.world[i]))
            throw InputError(file, node_label(s, i) +
                                       ": world transform overflows (NaN or infinite values "
                                       "after composing its ancestors' transforms)");
    }
    // Boxes: a bad box spreads to every ancestor's; reverse pre-order names the node it
    // starts at (a descendant comes after its ancestors).
    for (size_t i = s.node_count(); i-- > 0;)
        if (!all_finite(s.local_bounds[i]) || !all_finite(s.world_bounds[i]))
            throw InputError(file,
                             node_label(s, i) + ": bounding box holds NaN or infinite values");
}

const std::vector<std::unique_ptr<Importer>>& importers() {
    static const std::vector<std::unique_ptr<Importer>> all = detail::make_importers();
    return all;
}

Scene import_file(const std::filesystem::path& path, const ImportOptions& opt,
                  ImportReport& report) {
    namespace fs = std::filesystem;
    std::error_code ec;
    const std::string file = path.string();
    if (!fs::exists(path, ec)) throw InputError(file, "no such file");
    if (fs::is_directory(path, ec)) throw InputError(file, "is a directory, not a file");
    if (!fs::is_regular_file(path, ec)) throw InputError(file, "not a regular file");
    if (fs::file_size(path, ec) == 0) throw InputError(file, "file is empty");

    std::string head(4096, '\0');
    {
        std::ifstream in(path, std::ios::binary);
        if (!in) throw InputError(file, "cannot open file for reading");
        in.read(head.data(), static_cast<std::streamsize>(head.size()));
        head.resize(static_cast<size_t>(in.gcount()));
    }
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });

    const Importer* chosen = nullptr;
    for (const auto& imp : importers()) {
        if (imp->sniff(head)) {
            chosen = imp.get();
            break;
        }
    }
    if (!chosen) {
        for (const auto& imp : importers()) {
            const auto exts = imp->extensions();
            if (std::find(exts.begin(), exts.end(), ext) != exts.end()) {
                chosen = imp.get();
                break;
            }
        }
    }
    if (!chosen) {
        std::string known;
        for (const auto& imp : importers())
            for (const auto& e : imp->extensions()) known += (known.empty() ? "" : " ") + e;
        throw UnsupportedFormatError(file, "unknown file format (supported: " + known + ")");
    }
    report.format = std::string(chosen->format());
    Scene s = chosen->read(path, opt, report);
    reject_non_finite(s, file);
    if (opt.strict && !report.warnings.empty()) {
        throw InputError(file, "--strict: " + std::to_string(report.warnings.size()) +
                                   " warning(s), first: " + report.warnings.front());
    }
    if (s.source_file.empty()) s.source_file = file;
    // STEP and IGES coordinates are Z-up by convention (the stock OpenCASCADE glTF writer
    // assumes the same); OBJ and glTF are Y-up.
    if (report.format == "STEP" || report.format == "IGES") s.up_axis = UpAxis::Z;
    return s;
}

}  // namespace cad2sg
