// `cad2sg data [FILE]`: where the tool's run-time data is (share/cad2sg of its prefix, or the
// build tree's mirror), found relative to the executable (graph/data_dir.h). With FILE, the
// absolute path of that data file, e.g. `cad2sg info "$(cad2sg data samples/gearbox.step)"` on
// a freshly installed node. Exit 2 if the folder or the file is missing.
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <iostream>

#include "cad2sg/graph/data_dir.h"
#include "cad2sg/graph/errors.h"
#include "command.h"

namespace cad2sg::cli {
namespace {

struct DataArgs {
    std::string file;
    bool list = false;
};

int run_data(const DataArgs& a) {
    namespace fs = std::filesystem;
    if (!a.file.empty()) {
        fmt::print("{}\n", data_file(a.file).string());
        return 0;
    }
    const fs::path dir = data_dir();
    if (dir.empty())
        throw InputError("share/cad2sg", fmt::format("cad2sg's data folder was not found above {}; "
                                                     "set CAD2SG_DATA_DIR",
                                                     this_binary_path().parent_path().string()));
    fmt::print("{}\n", dir.string());
    if (a.list) {
        std::vector<std::string> files;
        for (const auto& e : fs::recursive_directory_iterator(dir))
            if (e.is_regular_file()) files.push_back(fs::relative(e.path(), dir).string());
        std::sort(files.begin(), files.end());
        for (const auto& f : files) fmt::print("  {}\n", f);
    }
    return 0;
}

const bool registered = register_command(
    "data", "Print the folder of cad2sg's run-time data (bundled sample, scripts) or one file's path",
    [](CLI::App& cmd) -> std::function<int()> {
        auto a = std::make_shared<DataArgs>();
        cmd.add_option("FILE", a->file, "A data file, relative to the folder (e.g. samples/gearbox.step)");
        cmd.add_flag("--list", a->list, "Also list the files in the folder");
        return [a] { return run_data(*a); };
    });

}  // namespace
}  // namespace cad2sg::cli
