#pragma once
/// Triangle meshes and materials of a Scene. A mesh is stored once and referenced by index
/// from every geometry node that instances it.
#include <glm/glm.hpp>

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "cad2sg/graph/aabb.h"

namespace cad2sg {

/// A PBR metallic-roughness material. Colors are linear RGB in [0,1]; opacity in [0,1].
struct Material {
    std::string name;
    glm::vec3 base_color{0.8f, 0.8f, 0.8f};
    float opacity = 1.0f;
    /// CAD surfaces are not metals by default: glTF's default metallic 1 renders them dark.
    float metallic = 0.0f;
    float roughness = 0.5f;
    bool double_sided = false;

    friend bool operator==(const Material&, const Material&) = default;
};

/// A run of `index_count` indices starting at `first_index` drawn with one material.
struct Primitive {
    uint32_t first_index = 0;
    uint32_t index_count = 0;
    int32_t material = -1;  ///< index into Scene::materials, -1 = default material
};

/// An indexed triangle mesh. Positions are float in the mesh's own frame, which importers
/// choose close to the mesh (e.g. its box centre) so float keeps sub-millimetre precision;
/// the node's double transform carries the offset. `normals`, `texcoords` and `colors` are
/// empty or have one entry per position.
struct Mesh {
    std::string name;
    std::vector<glm::vec3> positions;
    std::vector<glm::vec3> normals;
    std::vector<glm::vec2> texcoords;
    std::vector<glm::vec4> colors;
    std::vector<uint32_t> indices;        ///< 3 per triangle
    std::vector<Primitive> primitives;    ///< cover `indices` exactly, in order
    Aabb bounds;                          ///< of `positions`, in the mesh frame (double)

    [[nodiscard]] size_t triangle_count() const { return indices.size() / 3; }
    [[nodiscard]] size_t vertex_count() const { return positions.size(); }
    /// Recomputes `bounds` from `positions`.
    void compute_bounds();
    /// Adds one primitive covering all indices when there is none.
    void ensure_primitive(int32_t material = -1);
};

/// Appends to `out` (3 indices each) the triangles a TRIANGLE_STRIP (`fan` = false) or a
/// TRIANGLE_FAN draws with `indices`, in GL's (and glTF's) order and winding: strip position
/// k is (i[k], i[k+1], i[k+2]) for even k and (i[k+1], i[k], i[k+2]) for odd k; fan position
/// k is (i[0], i[k+1], i[k+2]). Triangles with a repeated index (the joins of strips) are
/// skipped. Returns how many were appended.
size_t append_strip_triangles(std::span<const uint32_t> indices, bool fan, std::vector<uint32_t>& out);

}  // namespace cad2sg
