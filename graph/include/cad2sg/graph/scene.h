#pragma once
/// The data-oriented scene graph: nodes in flat pre-order arrays with parent indices and
/// subtree sizes, bounds in parallel arrays, meshes and materials shared by index.
/// Every traversal is iterative: a subtree is skipped with `i += subtree_size[i]`.
#include <glm/glm.hpp>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "cad2sg/graph/aabb.h"
#include "cad2sg/graph/mesh.h"

namespace cad2sg {

/// The world's up direction as the source defines it. CAD exchange formats (STEP, IGES) are
/// Z-up by convention; glTF is Y-up. The Scene keeps the source's coordinates; the glTF writer
/// adds the rotation to Y-up on the root node, and a viewer picks its default camera up from it.
enum class UpAxis : uint8_t { Y, Z };

enum class NodeKind : uint8_t {
    Group,      ///< structure only (an assembly, an octree cell); identity or any transform
    Transform,  ///< a placement without geometry of its own
    Geometry,   ///< a part instance: draws `mesh[i]`
};

const char* to_string(NodeKind k);

/// A scene in metres (glTF's unit). Node 0 is the root. Arrays are indexed by node id and
/// are all `node_count()` long; ids are pre-order, so a parent precedes its children and
/// the subtree of node i is [i, i + subtree_size[i]).
///
/// Bounds: `local_bounds[i]` is the box of node i's subtree in node i's own frame (before its
/// transform); `world_bounds[i]` is that subtree in world coordinates, built from the mesh
/// boxes transformed by the world matrices (tighter than transforming child boxes).
class Scene {
public:
    std::vector<NodeKind> kind;
    std::vector<int32_t> parent;           ///< -1 for the root
    std::vector<uint32_t> subtree_size;    ///< nodes in the subtree, the node included
    std::vector<std::string> name;
    std::vector<std::string> source_path;  ///< the node's own origin in its file, e.g. the XDE label entry "0:1:1:5"
                                           ///< (the path from the root = its ancestors' entries joined with '/')
    std::vector<glm::dmat4> local;         ///< node frame -> parent frame
    std::vector<glm::dmat4> world;         ///< node frame -> world
    std::vector<Aabb> local_bounds;
    std::vector<Aabb> world_bounds;
    std::vector<int32_t> mesh;              ///< index into meshes for Geometry nodes, else -1
    std::vector<int32_t> material_override; ///< -1, or a material replacing all primitives'

    std::vector<Mesh> meshes;
    std::vector<Material> materials;
    /// Levels of detail: empty, or one entry per mesh listing the ids of that mesh's coarser
    /// versions (extra entries of `meshes`, drawn by no node), finest first. A writer may
    /// emit them as MSFT_lod; everything else may ignore them.
    std::vector<std::vector<int32_t>> mesh_lods;

    /// What an importer skipped or repaired, by name ("invisible_items", "degenerate_faces"),
    /// shown by `cad2sg info`.
    std::map<std::string, int64_t> notes;
    std::string source_file;
    UpAxis up_axis = UpAxis::Y;

    [[nodiscard]] size_t node_count() const { return kind.size(); }
    [[nodiscard]] bool empty() const { return kind.empty(); }

    /// Appends a node as the last child of `parent_id` where that keeps pre-order, i.e.
    /// `parent_id` must be the most recently added node or one of its ancestors (or -1 for
    /// the root, only when the scene is empty). Returns the new id. Subtree sizes of all
    /// ancestors grow by one. For arbitrary construction order use SceneBuilder.
    uint32_t append_node(int32_t parent_id, NodeKind k, std::string node_name,
                         const glm::dmat4& local_matrix = glm::dmat4(1.0), int32_t mesh_id = -1);

    /// Recomputes world matrices and local and world bounds of every node: O(n), iterative.
    void update_world();
    /// After `local[i]` changed: recomputes the world matrices and bounds of i's subtree
    /// and refits the bounds of i's ancestors. Cost O(subtree + depth · siblings).
    void update_subtree(uint32_t i);
    /// Recomputes the world matrices and the local and world bounds of i's subtree from
    /// `local` (i's parent's world matrix must be current); i's ancestors are not touched.
    void refit_subtree(uint32_t i);
    /// Recomputes node i's local and world bounds from its own mesh and its direct children's
    /// bounds (which must be current). O(children of i).
    void refit_from_children(uint32_t i);

    /// Depth of every node (root = 0).
    [[nodiscard]] std::vector<uint32_t> depths() const;
    /// The id of each node's children, in order, for node i.
    [[nodiscard]] std::vector<uint32_t> children(uint32_t i) const;

    /// Checks the invariants: equal array sizes, pre-order parents, subtree sizes, mesh and
    /// material indices in range, primitives covering indices, no NaN in transforms, bounds
    /// or positions, and each node's world box containing its children's. Returns one line
    /// per violation (empty = valid); stops after `max_problems`.
    [[nodiscard]] std::vector<std::string> validate(size_t max_problems = 20) const;

private:
    void compute_node_bounds(uint32_t i);
};

/// Builds a Scene from nodes added in any order (children lists), then lays them out in
/// pre-order. Node 0 (the root group) exists from the start.
class SceneBuilder {
public:
    explicit SceneBuilder(std::string root_name = "root");

    uint32_t add_node(uint32_t parent_id, NodeKind k, std::string node_name,
                      const glm::dmat4& local_matrix = glm::dmat4(1.0), int32_t mesh_id = -1,
                      std::string source_path = {});
    void set_material_override(uint32_t node, int32_t material);
    uint32_t add_mesh(Mesh m);
    /// Returns the index of an equal material if one exists, else adds it.
    uint32_t add_material(const Material& m);

    [[nodiscard]] size_t node_count() const { return nodes_.size(); }
    [[nodiscard]] std::vector<Mesh>& meshes() { return meshes_; }
    [[nodiscard]] std::vector<Material>& materials() { return materials_; }
    [[nodiscard]] std::map<std::string, int64_t>& notes() { return notes_; }

    /// Lays the nodes out in pre-order (iteratively) and computes world data.
    [[nodiscard]] Scene build(std::string source_file = {});

private:
    struct Node {
        NodeKind kind;
        int32_t mesh;
        int32_t material_override = -1;
        std::string name;
        std::string source_path;
        glm::dmat4 local;
        std::vector<uint32_t> children;
    };
    std::vector<Node> nodes_;
    std::vector<Mesh> meshes_;
    std::vector<Material> materials_;
    std::map<std::string, int64_t> notes_;
};

/// Summary figures of a scene (what `cad2sg info` prints).
struct SceneStats {
    size_t nodes = 0;
    size_t groups = 0;
    size_t transforms = 0;
    size_t parts = 0;            ///< geometry nodes = part instances
    size_t meshes = 0;           ///< unique meshes
    size_t shared_meshes = 0;    ///< meshes drawn by two or more parts
    size_t instanced_parts = 0;  ///< parts whose mesh is shared with another part
    size_t materials = 0;
    size_t triangles = 0;        ///< drawn, i.e. summed over instances
    size_t unique_triangles = 0; ///< summed over unique meshes
    size_t vertices = 0;         ///< summed over unique meshes
    size_t primitives = 0;       ///< summed over unique meshes
    uint32_t max_depth = 0;
    std::vector<size_t> nodes_per_level;
    Aabb bounds;
};
[[nodiscard]] SceneStats compute_stats(const Scene& s);

}  // namespace cad2sg
