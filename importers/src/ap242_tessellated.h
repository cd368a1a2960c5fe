#pragma once
/// Private to importers/: a reader of our own for STEP AP242 tessellated geometry
/// (TRIANGULATED_FACE, COMPLEX_TRIANGULATED_FACE, TRIANGULATED_SURFACE_SET with their
/// COORDINATES_LIST), which OpenCASCADE 7.6's reader does not transfer.
#include <filesystem>

#include "cad2sg/importers/importer.h"

namespace cad2sg::detail {

struct Ap242Tessellated {
    /// True if the file's text holds any tessellated face entity.
    [[nodiscard]] static bool contains_tessellation(const std::filesystem::path& path);
    /// Reads the tessellated items of `path` into a Scene: one Geometry node per tessellated
    /// shell/solid (or per loose face set), colored from STYLED_ITEMs where present.
    /// `unit_to_metre` is the file's length unit. Throws InputError when nothing is usable.
    [[nodiscard]] static Scene read(const std::filesystem::path& path, double unit_to_metre,
                                    ImportReport& report);
};

}  // namespace cad2sg::detail
