// The index buffers of the glTF writer (private to converters): a primitive's triangles cut
// into runs whose vertex span fits 16-bit indices, and with `strips` each run as one
// triangle strip where that is shorter (mesh_strip.cpp's stripifier). Pure functions of a
// Mesh: no glTF model state, so the strips of all meshes are made in parallel.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "cad2sg/graph/mesh.h"

namespace cad2sg::detail {

/// glTF primitive modes (spec values; TINYGLTF_MODE_TRIANGLES, TINYGLTF_MODE_TRIANGLE_STRIP).
constexpr int kModeTriangles = 4;
constexpr int kModeTriangleStrip = 5;

/// A run of one primitive's indices with one index type (see plan_index_runs).
struct IndexRun {
    uint32_t lo = 0, hi = 0;  ///< vertex span
    size_t offset = 0;        ///< into mesh.indices while planned; then into i16 or i32
    uint32_t count = 0;       ///< indices
    bool u16 = true;
    int32_t material = 0;
    int mode = kModeTriangles;
};
/// A run's indices after strip_index_run (absolute vertex ids) and how they draw.
struct RunIndices {
    std::vector<uint32_t> idx;
    size_t triangles = 0;
    int mode = kModeTriangles;
};
struct IndexRuns {
    std::vector<IndexRun> runs;
    std::vector<uint16_t> i16;
    std::vector<uint32_t> i32;
    size_t triangles = 0;  ///< drawn by the runs
};

/// Index ranges: a primitive whose vertices all fit below 65535 (the restart value) gets
/// 16-bit indices. A bigger one is cut, in triangle order, into runs whose vertex span
/// stays below that, each with 16-bit indices relative to the run's lowest vertex and
/// vertex accessors that start there (same buffer views, an accessor byteOffset):
/// tessellated faces keep their vertices together, so a 1.2 M-index part becomes a few
/// runs and half its index bytes. Where the spans are scattered (runs would be short),
/// the primitive keeps 32-bit indices.
std::vector<IndexRun> plan_index_runs(const Mesh& mesh);

/// A planned run as a strip where that is shorter than its list (isolated triangles are
/// not); otherwise its list, less the triangles that draw nothing.
RunIndices strip_index_run(const Mesh& mesh, const IndexRun& r);

/// The runs with their indices packed into the 16- and 32-bit arrays: `stripped[k]` for
/// run k, or with `stripped` empty the mesh's own lists (runs without triangles go).
IndexRuns assemble_index_runs(const Mesh& mesh, std::vector<IndexRun> runs,
                              const std::vector<RunIndices>& stripped = {});

/// Throws OutputError naming the mesh if an index is not below its vertex count.
void check_mesh_indices(const Mesh& mesh);

/// With `strips` (0.1-0.2 s per million triangles): every run of every mesh at once, on all
/// cores (one big part is several runs), before the model is built; one IndexRuns per mesh.
/// Throws OutputError naming a mesh whose index is out of range.
std::vector<IndexRuns> prepare_strip_runs(const std::vector<Mesh>& meshes);

}  // namespace cad2sg::detail
