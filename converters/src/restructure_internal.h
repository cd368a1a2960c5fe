#pragma once
// Shared by the restructuring builders: appends nodes to a Scene in pre-order, and the
// per-part data (world box, centre) the spatial builders sort.
#include <glm/glm.hpp>

#include <cstdint>
#include <vector>

#include "cad2sg/converters/restructure.h"
#include "cad2sg/graph/scene.h"

namespace cad2sg::detail {

/// Appends nodes to `out` in pre-order: each node's parent must be an emitted node whose
/// subtree is still open (the most recent node or one of its ancestors). `finish` fills
/// subtree sizes (one reverse pass) and world data. Precondition: `out.meshes` is set.
class PreorderEmitter {
public:
    explicit PreorderEmitter(Scene& out, size_t expected_nodes);
    /// Appends node `src` of `in` (kind, name, source path, mesh, override) with a new
    /// local transform under `parent`.
    uint32_t copy_node(const Scene& in, uint32_t src, int32_t parent, const glm::dmat4& local);
    /// Appends a new Group node with an identity transform.
    uint32_t add_group(int32_t parent, std::string name);
    void finish();

private:
    Scene& s_;
};

/// One geometry node of the input, as the spatial builders see it.
struct PartBoxes {
    std::vector<uint32_t> node;       ///< input node id, pre-order
    std::vector<glm::dvec3> bmin;     ///< world box (a point at the origin of the part
    std::vector<glm::dvec3> bmax;     ///<   frame when its mesh has no positions)
    std::vector<glm::dvec3> centre;
    Aabb bounds;                      ///< union of the part boxes
};
[[nodiscard]] PartBoxes collect_parts(const Scene& in, const std::vector<Mesh>& meshes);

/// Octree-like graph (thesis 6.5.1) and binned SAH BVH; both emit into `out` (meshes set).
void build_octree(const Scene& in, const PartBoxes& parts, const Structure& st, Scene& out);
void build_bvh(const Scene& in, const PartBoxes& parts, const Structure& st, Scene& out);

}  // namespace cad2sg::detail
