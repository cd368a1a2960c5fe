#pragma once
/// Flat triangle-mesh exports beside glTF: STL (binary), OBJ (+MTL) and PLY (binary little
/// endian). None of them has instancing or a node hierarchy: every part instance is written
/// with its world transform applied (OBJ: one `o` object per part instance, named after it).
///
/// Coordinates follow the glTF writer by default: metres, Y up (a Z-up scene gets the same
/// rotation (x, y, z) -> (x, z, -y) the glTF root carries), so a .stl and a .glb of one run
/// hold the same geometry. `unit_scale` and `up` change that (e.g. millimetres and Z up, what
/// slicers expect from an STL).
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "cad2sg/graph/scene.h"

namespace cad2sg {

enum class MeshFormat { Stl, Obj, Ply };

/// The format of `.stl`, `.obj`, `.ply` (case-insensitive); nullopt for other extensions.
[[nodiscard]] std::optional<MeshFormat> mesh_format_for(const std::filesystem::path& file);
[[nodiscard]] const char* to_string(MeshFormat f);

struct MeshExportOptions {
    /// Output units per metre: 1 = metres, 1000 = millimetres.
    double unit_scale = 1.0;
    /// The output's up axis. Y: as glTF (Z-up scenes rotated). Z: as the CAD source (Y-up
    /// scenes rotated by the inverse).
    UpAxis up = UpAxis::Y;
    /// One file per part instance instead of one file: `out`'s stem + "_NNNN_" + the part's
    /// name (characters other than letters, digits, '-', '_' replaced by '_') + extension, in
    /// `out`'s directory.
    bool per_part = false;
};

struct MeshExportReport {
    std::vector<std::filesystem::path> files;  ///< written, in order (OBJ's .mtl last)
    size_t bytes = 0;                          ///< over all files
    size_t parts = 0;                          ///< part instances written
    size_t triangles = 0;                      ///< over all instances
    size_t vertices = 0;                       ///< written (STL: 3 per triangle)
    double seconds = 0.0;
};

/// Writes every part instance of `scene` to `out` in `format`, atomically per file (a
/// temporary renamed on success; on failure nothing of this call is left behind).
/// Throws OutputError naming the file.
MeshExportReport write_mesh_file(const Scene& scene, const std::filesystem::path& out,
                                 MeshFormat format, const MeshExportOptions& opt = {});

}  // namespace cad2sg
