#pragma once
/// Where cad2sg's run-time data lives (the bundled sample, plotting scripts, shaders): the
/// folder `share/cad2sg` of the prefix the running binary belongs to. Found relative to the
/// binary, never by a path fixed at build time, so an installed prefix may be moved and an
/// unpacked Debian package works from any root.
#include <filesystem>
#include <string_view>

namespace cad2sg {

/// The run-time data folder: `$CAD2SG_DATA_DIR` if set and non-empty; otherwise the nearest of
/// the folder holding the binary that contains this code (the executable, or the shared object
/// it was linked into, such as the Python module) and its ancestors, up to 5 levels up, that
/// has a `share/cad2sg` subfolder. That covers `<prefix>/bin/cad2sg`,
/// `<prefix>/lib/python3/dist-packages/cad2sg*.so` and the build tree (`build/cli/cad2sg`,
/// whose `build/share/cad2sg` the build mirrors). Returns an empty path if none is found.
[[nodiscard]] std::filesystem::path data_dir();

/// `data_dir() / relative` (e.g. "samples/gearbox.step"). Throws InputError naming the file
/// and the folders searched if the data folder or the file does not exist.
[[nodiscard]] std::filesystem::path data_file(std::string_view relative);

/// The binary `data_dir()` starts from: the running executable (/proc/self/exe) or the shared
/// object holding this code. Absolute; empty if it cannot be told.
[[nodiscard]] std::filesystem::path this_binary_path();

}  // namespace cad2sg
