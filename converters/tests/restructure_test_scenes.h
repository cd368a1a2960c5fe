#pragma once
// Fixtures for the restructuring and mesh tests: synthetic scenes built with SceneBuilder,
// and the (mesh, world) multiset comparison the converters' contract is stated in.
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "cad2sg/graph/scene.h"

namespace cad2sg::test {

/// An axis-aligned box mesh of `size` centred at the origin: 24 vertices with face normals
/// (4 per face), 12 triangles, outward winding.
inline Mesh box_mesh(glm::vec3 size = glm::vec3(1.0f), std::string name = "box") {
    Mesh m;
    m.name = std::move(name);
    const glm::vec3 h = 0.5f * size;
    for (int axis = 0; axis < 3; ++axis) {
        for (int sgn = -1; sgn <= 1; sgn += 2) {
            glm::vec3 n(0.0f);
            n[axis] = static_cast<float>(sgn);
            const int u = (axis + 1) % 3, v = (axis + 2) % 3;
            const auto base = static_cast<uint32_t>(m.positions.size());
            const float us[4] = {-1, 1, 1, -1}, vs[4] = {-1, -1, 1, 1};
            for (int c = 0; c < 4; ++c) {
                glm::vec3 p(0.0f);
                p[axis] = sgn * h[axis];
                p[u] = us[c] * h[u];
                p[v] = vs[c] * h[v];
                m.positions.push_back(p);
                m.normals.push_back(n);
            }
            // (u, v, axis) is right-handed, so counter-clockwise in (u, v) faces +axis.
            if (sgn > 0) {
                m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
            } else {
                m.indices.insert(m.indices.end(), {base, base + 2, base + 1, base, base + 3, base + 2});
            }
        }
    }
    m.compute_bounds();
    m.ensure_primitive();
    return m;
}

/// A CAD-like assembly: `groups` sub-assemblies (rotated, translated), each with
/// sub-sub-assemblies of parts clustered around the sub-assembly's centre; parts share a
/// handful of meshes; some carry a material override. Deterministic for a seed.
inline Scene assembly_scene(uint32_t parts, uint32_t seed = 7, uint32_t meshes = 5) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    SceneBuilder b("assembly");
    for (uint32_t m = 0; m < meshes; ++m)
        b.add_mesh(box_mesh(glm::vec3(0.2f + 0.3f * m, 0.1f + 0.05f * m, 0.15f), fmt::format("mesh{}", m)));
    const uint32_t red = b.add_material({"red", {1, 0, 0}});
    const uint32_t per_group = 40;
    uint32_t made = 0, g = 0;
    while (made < parts) {
        const glm::dvec3 gc(u01(rng) * 100.0, u01(rng) * 60.0, u01(rng) * 20.0);
        glm::dmat4 gl = glm::translate(glm::dmat4(1.0), gc);
        gl = glm::rotate(gl, u01(rng) * 6.28, glm::normalize(glm::dvec3(u01(rng), u01(rng), 1.0)));
        const uint32_t grp = b.add_node(0, NodeKind::Transform, fmt::format("sub{}", g), gl, -1,
                                        fmt::format("0:1:{}", g));
        uint32_t sub = grp;
        for (uint32_t j = 0; j < per_group && made < parts; ++j, ++made) {
            if (j % 10 == 0) {
                sub = b.add_node(grp, NodeKind::Group, "cluster", glm::translate(glm::dmat4(1.0),
                                 glm::dvec3(u01(rng) * 8.0 - 4.0, u01(rng) * 8.0 - 4.0, 0.0)));
            }
            glm::dmat4 pl = glm::translate(glm::dmat4(1.0),
                                           glm::dvec3(u01(rng) * 3.0, u01(rng) * 3.0, u01(rng) * 3.0));
            pl = glm::rotate(pl, u01(rng) * 3.0, glm::dvec3(0.0, 0.0, 1.0));
            const auto m = static_cast<int32_t>(made % meshes);
            const uint32_t id = b.add_node(sub, NodeKind::Geometry, fmt::format("part{}", made), pl, m,
                                           fmt::format("0:1:{}/{}", g, made));
            if (made % 7 == 3) b.set_material_override(id, static_cast<int32_t>(red));
        }
        ++g;
    }
    return b.build("assembly.synthetic");
}

/// A chain `levels` transforms deep, each rotating a little and translating by one unit;
/// a part hangs on every `part_every`-th level.
inline Scene chain_scene(uint32_t levels, uint32_t part_every = 1) {
    SceneBuilder b("chain");
    b.add_mesh(box_mesh(glm::vec3(0.5f)));
    uint32_t cur = 0;
    for (uint32_t i = 0; i < levels; ++i) {
        glm::dmat4 l = glm::translate(glm::dmat4(1.0), glm::dvec3(1.0, 0.0, 0.0));
        l = glm::rotate(l, 0.001, glm::dvec3(0.0, 0.0, 1.0));
        if (i % part_every == 0)
            cur = b.add_node(cur, NodeKind::Geometry, fmt::format("link{}", i), l, 0);
        else
            cur = b.add_node(cur, NodeKind::Transform, fmt::format("t{}", i), l);
    }
    return b.build("chain.synthetic");
}

/// `n` parts all at one point (same mesh, identity transforms) under a few groups.
inline Scene coincident_scene(uint32_t n) {
    SceneBuilder b("same-point");
    b.add_mesh(box_mesh());
    const uint32_t g = b.add_node(0, NodeKind::Group, "g");
    for (uint32_t i = 0; i < n; ++i) b.add_node(g, NodeKind::Geometry, fmt::format("p{}", i), glm::dmat4(1.0), 0);
    return b.build();
}

struct MeshWorld {
    int32_t mesh;
    glm::dmat4 world;
};

inline std::vector<MeshWorld> mesh_world_pairs(const Scene& s) {
    std::vector<MeshWorld> out;
    for (size_t i = 0; i < s.node_count(); ++i)
        if (s.kind[i] == NodeKind::Geometry) out.push_back({s.mesh[i], s.world[i]});
    auto key_less = [](const MeshWorld& a, const MeshWorld& b) {
        if (a.mesh != b.mesh) return a.mesh < b.mesh;
        for (int c = 3; c >= 0; --c)
            for (int r = 0; r < 3; ++r)
                if (a.world[c][r] != b.world[c][r]) return a.world[c][r] < b.world[c][r];
        return false;
    };
    std::sort(out.begin(), out.end(), key_less);
    return out;
}

inline bool near(const glm::dmat4& a, const glm::dmat4& b, double rel) {
    double scale = 1.0;
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) scale = std::max({scale, std::abs(a[c][r]), std::abs(b[c][r])});
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            if (std::abs(a[c][r] - b[c][r]) > rel * scale) return false;
    return true;
}

/// True if the multisets of (mesh, world) pairs of `a` and `b` match within `rel`: sorted
/// comparison first, then a greedy matching per mesh for near-ties in the sort order.
inline bool same_mesh_world_multiset(const Scene& a, const Scene& b, double rel = 1e-9) {
    const auto pa = mesh_world_pairs(a), pb = mesh_world_pairs(b);
    if (pa.size() != pb.size()) return false;
    bool sorted_equal = true;
    for (size_t i = 0; i < pa.size() && sorted_equal; ++i)
        sorted_equal = pa[i].mesh == pb[i].mesh && near(pa[i].world, pb[i].world, rel);
    if (sorted_equal) return true;
    std::vector<bool> used(pb.size(), false);
    for (const MeshWorld& x : pa) {
        bool found = false;
        for (size_t j = 0; j < pb.size() && !found; ++j) {
            if (!used[j] && pb[j].mesh == x.mesh && near(pb[j].world, x.world, rel)) used[j] = found = true;
        }
        if (!found) return false;
    }
    return true;
}

}  // namespace cad2sg::test
