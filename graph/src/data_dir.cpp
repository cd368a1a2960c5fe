#include "cad2sg/graph/data_dir.h"

#include <dlfcn.h>
#include <link.h>

#include <cstdlib>
#include <string>
#include <system_error>

#include "cad2sg/graph/errors.h"

namespace cad2sg {
namespace fs = std::filesystem;

namespace {
// How far above the binary's folder share/cad2sg may be: bin/ is 1 level below the prefix,
// lib/python3/dist-packages/ 3 levels; 5 leaves room for a package subfolder.
constexpr int kMaxLevelsUp = 5;

std::string searched_from() {
    const fs::path bin = this_binary_path();
    return bin.empty() ? std::string("the binary's folder (unknown)")
                       : "the folders above " + bin.parent_path().string();
}
}  // namespace

fs::path this_binary_path() {
    // dladdr names the object holding this function; for the main program its link map has an
    // empty name (glibc then reports argv[0], which may be relative or a bare PATH name), so
    // the kernel's /proc/self/exe is asked instead.
    Dl_info info{};
    link_map* map = nullptr;
    if (::dladdr1(reinterpret_cast<void*>(&this_binary_path), &info, reinterpret_cast<void**>(&map),
                  RTLD_DL_LINKMAP) != 0 &&
        map != nullptr && map->l_name != nullptr && map->l_name[0] != '\0') {
        std::error_code ec;
        fs::path p = fs::weakly_canonical(fs::absolute(map->l_name, ec), ec);
        if (!ec) return p;
    }
    std::error_code ec;
    fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    return ec ? fs::path() : exe;
}

fs::path data_dir() {
    if (const char* env = std::getenv("CAD2SG_DATA_DIR"); env != nullptr && *env != '\0')
        return fs::path(env);
    const fs::path bin = this_binary_path();
    if (bin.empty()) return {};
    fs::path dir = bin.parent_path();
    for (int level = 0; level <= kMaxLevelsUp && !dir.empty(); ++level) {
        std::error_code ec;
        const fs::path candidate = dir / "share" / "cad2sg";
        if (fs::is_directory(candidate, ec)) return candidate;
        if (dir == dir.root_path()) break;
        dir = dir.parent_path();
    }
    return {};
}

fs::path data_file(std::string_view relative) {
    const fs::path dir = data_dir();
    if (dir.empty())
        throw InputError(std::string(relative),
                         "cad2sg's data folder (share/cad2sg) was not found in " + searched_from() +
                             "; set CAD2SG_DATA_DIR");
    const fs::path p = dir / fs::path(relative);
    std::error_code ec;
    if (!fs::is_regular_file(p, ec))
        throw InputError(p.string(), "no such file in cad2sg's data folder");
    return p;
}

}  // namespace cad2sg
