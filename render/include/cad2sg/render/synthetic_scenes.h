#pragma once
/// Scenes generated in code for tests, benchmarks and `cad2sg bench synthetic:NAME`.
#include <cstdint>
#include <string>

#include "cad2sg/graph/scene.h"

namespace cad2sg::render {

/// A closed box mesh of size `size` centred on the origin (24 vertices, 12 triangles, CCW out).
[[nodiscard]] Mesh make_box_mesh(const glm::dvec3& size);
/// An open unit quad in the xy plane facing +z (single-sided: invisible from behind).
[[nodiscard]] Mesh make_quad_mesh(double width, double height);
/// A closed UV sphere (`segments` around, segments/2 rings).
[[nodiscard]] Mesh make_sphere_mesh(double radius, int segments);

/// "Parts" scene: a grid of `parts` instances of a few shared meshes (boxes, spheres, open
/// quads facing random ways, some mirrored with negative determinants) in groups of 8 under
/// assemblies, coloured by a handful of materials; deterministic for a `seed`.
[[nodiscard]] Scene make_parts_scene(int parts, uint32_t seed = 1);
/// "City" scene: blocks of buildings (boxes) with facade quads along streets on the xz plane, y up.
[[nodiscard]] Scene make_city_scene(int blocks_per_side, uint32_t seed = 1);
/// A deep scene of about `nodes` nodes (fan-out 4 groups down to geometry leaves of one shared box),
/// for traversal benchmarks.
[[nodiscard]] Scene make_tree_scene(int nodes, uint32_t seed = 1);

/// "parts[:N]", "city[:N]", "tree[:N]" (the part after "synthetic:"). Throws UsageError.
[[nodiscard]] Scene make_synthetic_scene(const std::string& spec);

}  // namespace cad2sg::render
