#pragma once
// Vertex clustering shared by the mesh operations: a hash grid of cell size eps; a vertex
// joins the first earlier representative within eps (in the 27 neighbouring cells) that
// `same` accepts. Expected O(n).
#include <glm/glm.hpp>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <unordered_map>
#include <vector>

#include "cad2sg/graph/mesh.h"

namespace cad2sg::detail {

/// eps < 0: 1e-6 of the mesh's box diagonal (tessellations of adjacent B-rep faces agree
/// to far better than that; distinct vertices of a sane mesh are much further apart).
inline double resolve_weld_eps(const Mesh& m, double eps) {
    if (eps >= 0.0) return eps;
    Aabb b = m.bounds;
    if (b.empty()) {
        for (const auto& p : m.positions) b.extend(glm::dvec3(p));
    }
    return 1e-6 * b.diagonal();
}

struct CellKey {
    int64_t x, y, z;
    bool operator==(const CellKey&) const = default;
};
struct CellHash {
    size_t operator()(const CellKey& k) const {
        uint64_t h = static_cast<uint64_t>(k.x) * 0x9E3779B97F4A7C15ull;
        h ^= static_cast<uint64_t>(k.y) + 0x7F4A7C159E3779B9ull + (h << 6) + (h >> 2);
        h ^= static_cast<uint64_t>(k.z) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
        return static_cast<size_t>(h);
    }
};

/// For each vertex, its representative: the first vertex (lowest index) it was merged with
/// (rep[v] <= v; rep[v] == v for representatives).
template <class Same>
std::vector<uint32_t> cluster_vertices(const std::vector<glm::vec3>& pos, double eps, Same same) {
    const auto n = static_cast<uint32_t>(pos.size());
    std::vector<uint32_t> rep(n);
    std::vector<uint32_t> next(n, UINT32_MAX);  // representatives sharing a cell
    std::unordered_map<CellKey, uint32_t, CellHash> head;
    head.reserve(n);
    const bool exact = !(eps > 0.0);
    const double inv = exact ? 0.0 : 1.0 / eps;
    const double eps2 = eps * eps;
    auto key_of = [&](const glm::vec3& p) {
        if (exact) {
            uint32_t b[3];
            const glm::vec3 q = p + glm::vec3(0.0f);  // -0 -> +0
            std::memcpy(b, &q, sizeof b);
            return CellKey{b[0], b[1], b[2]};
        }
        return CellKey{static_cast<int64_t>(std::floor(p.x * inv)), static_cast<int64_t>(std::floor(p.y * inv)),
                       static_cast<int64_t>(std::floor(p.z * inv))};
    };
    for (uint32_t v = 0; v < n; ++v) {
        const CellKey k = key_of(pos[v]);
        uint32_t found = UINT32_MAX;
        const int r = exact ? 0 : 1;
        for (int dx = -r; dx <= r && found == UINT32_MAX; ++dx)
            for (int dy = -r; dy <= r && found == UINT32_MAX; ++dy)
                for (int dz = -r; dz <= r && found == UINT32_MAX; ++dz) {
                    const auto it = head.find({k.x + dx, k.y + dy, k.z + dz});
                    if (it == head.end()) continue;
                    for (uint32_t c = it->second; c != UINT32_MAX; c = next[c]) {
                        const glm::dvec3 d = glm::dvec3(pos[c]) - glm::dvec3(pos[v]);
                        if ((exact || glm::dot(d, d) <= eps2) && same(c, v)) {
                            found = c;
                            break;
                        }
                    }
                }
        if (found != UINT32_MAX) {
            rep[v] = found;
            continue;
        }
        rep[v] = v;
        auto [it, inserted] = head.try_emplace(k, v);
        if (!inserted) {
            next[v] = it->second;
            it->second = v;
        }
    }
    return rep;
}

}  // namespace cad2sg::detail
