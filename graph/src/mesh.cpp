#include "cad2sg/graph/mesh.h"

#include <utility>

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

size_t append_strip_triangles(std::span<const uint32_t> i, bool fan, std::vector<uint32_t>& out) {
    size_t n = 0;
    for (size_t k = 0; k + 2 < i.size(); ++k) {
        uint32_t a = fan ? i[0] : i[k], b = i[k + 1];
        const uint32_t c = i[k + 2];
        if (!fan && k % 2 == 1) std::swap(a, b);
        if (a == b || b == c || a == c) continue;
        out.insert(out.end(), {a, b, c});
        ++n;
    }
    return n;
}

}  // namespace cad2sg
