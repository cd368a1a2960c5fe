#pragma once
/// Scene-graph restructuring (thesis Section 6.5.1, Tables 6.3/6.4): the same parts, drawn
/// with the same meshes at the same world transforms, organised in another hierarchy.
///
/// Every structure keeps, for each geometry node: its mesh index, material override, name
/// and source path, and its world transform (composed in double; the multiset of
/// (mesh, world) pairs is unchanged within 1e-9 relative). Meshes and materials are kept
/// by index. Every builder is iterative (explicit stacks) and O(n log n) or better, so a
/// chain 100,000 transforms deep converts without stack overflow.
#include <cstdint>
#include <string>
#include <string_view>

#include "cad2sg/graph/scene.h"

namespace cad2sg {

enum class StructureKind : uint8_t {
    Original,  ///< as imported (a copy)
    Flat,      ///< every geometry node directly under the root, world transform baked in
    Depth,     ///< at most `max_depth` levels below the root; deeper nodes hoisted
    Octree,    ///< octree-like cells of the scene's bounding cube (thesis 6.5.1)
    Bvh,       ///< binned surface-area-heuristic BVH over the part world boxes
};

/// What `restructure` builds. Parsed from "original", "flat", "depth:N", "octree:N",
/// "octree" or "bvh" by `parse_structure`.
struct Structure {
    StructureKind kind = StructureKind::Original;
    /// depth:N and octree:N: the result has at most N levels below the root (N >= 1).
    /// Octree: 0 = unlimited (subdivide until a cell holds at most `leaf_size` parts).
    uint32_t max_depth = 0;
    /// Octree and BVH: a cell / node with at most this many parts becomes a leaf (>= 1).
    /// An octree cell whose part centres all coincide stays a leaf whatever its count.
    uint32_t leaf_size = 4;
    /// BVH: SAH bins per axis (2..256); 16 is within a percent of a full sweep on CAD scenes.
    uint32_t bvh_bins = 16;
};

/// Parses a structure spec ("original", "flat", "depth:4", "octree:8", "octree", "bvh").
/// Throws UsageError naming the spec and the accepted forms.
[[nodiscard]] Structure parse_structure(std::string_view spec);
/// The spec that `parse_structure` reads back ("octree:8"); leaf size not included.
[[nodiscard]] std::string to_string(const Structure& s);

/// Figures of a hierarchy (what `cad2sg convert` prints per structure).
struct RestructureReport {
    double build_seconds = 0.0;  ///< building the node arrays and world data, not copying meshes
    size_t nodes = 0;
    size_t parts = 0;            ///< geometry nodes
    size_t inner_nodes = 0;      ///< nodes with children, the root included
    uint32_t depth = 0;          ///< deepest node's depth (root = 0)
    /// Sum over inner nodes other than the root of their world-box volume, divided by the
    /// root's box volume: 0 for a flat graph; smaller = tighter, less overlapping cells.
    double inner_volume_ratio = 0.0;
};

/// Measures `s` (nodes, parts, depth, inner-volume ratio); build_seconds stays 0. O(n).
[[nodiscard]] RestructureReport measure_hierarchy(const Scene& s);

/// Builds `structure` from `in`. Precondition: `in`'s world matrices and bounds are
/// current (importers and SceneBuilder leave them so). The result's new inner nodes are
/// Group nodes with identity transforms and tight bounds; its world data is computed and
/// `validate()` holds for it when it holds for `in`. Copies meshes and materials.
/// Throws UsageError for an invalid Structure (e.g. depth:0).
[[nodiscard]] Scene restructure(const Scene& in, const Structure& structure,
                                RestructureReport* report = nullptr);
/// As above, but moves `in`'s meshes, materials and notes into the result (no mesh copy).
[[nodiscard]] Scene restructure(Scene&& in, const Structure& structure,
                                RestructureReport* report = nullptr);

}  // namespace cad2sg
