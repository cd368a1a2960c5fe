#include "cad2sg/importers/importer.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <fstream>

#include "cad2sg/graph/errors.h"
#include "registry.h"

namespace cad2sg {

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
