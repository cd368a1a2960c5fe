#include "cad2sg/graph/mesh.h"

namespace cad2sg {

void Mesh::compute_bounds() {
    bounds = {};
    for (const glm::vec3& p : positions) bounds.extend(glm::dvec3(p));
}

void Mesh::ensure_primitive(int32_t material) {
    if (primitives.empty() && !indices.empty()) {
        primitives.push_back({0, static_cast<uint32_t>(indices.size()), material});
    }
}

}  // namespace cad2sg
