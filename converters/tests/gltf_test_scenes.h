#pragma once
// Small scenes built in code for the glTF writer/reader tests and the e2e sample files.
#include <glm/gtc/matrix_transform.hpp>

#include "cad2sg/graph/scene.h"

namespace cad2sg::test {

/// An axis-aligned box centred on the origin, 24 vertices with face normals, 12 triangles.
inline Mesh make_box(const glm::vec3& size, std::string name) {
    Mesh m;
    m.name = std::move(name);
    const glm::vec3 h = 0.5f * size;
    for (int axis = 0; axis < 3; ++axis) {
        for (int sign = -1; sign <= 1; sign += 2) {
            glm::vec3 n(0.0f);
            n[axis] = float(sign);
            const int u = (axis + 1) % 3, v = (axis + 2) % 3;
            const auto base = static_cast<uint32_t>(m.positions.size());
            for (int k = 0; k < 4; ++k) {
                glm::vec3 p(0.0f);
                p[axis] = sign * h[axis];
                p[u] = ((k == 1 || k == 2) ? 1.0f : -1.0f) * h[u];
                p[v] = (k >= 2 ? 1.0f : -1.0f) * h[v];
                m.positions.push_back(p);
                m.normals.push_back(n);
            }
            // Counter-clockwise seen from outside.
            if (sign > 0)
                m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
            else
                m.indices.insert(m.indices.end(), {base, base + 2, base + 1, base, base + 3, base + 2});
        }
    }
    m.compute_bounds();
    return m;
}

/// A flat n x n grid of quads in z = 0 (n*n vertices, 2*(n-1)^2 triangles), no normals.
inline Mesh make_grid(int n, float cell, std::string name) {
    Mesh m;
    m.name = std::move(name);
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) m.positions.emplace_back(i * cell, j * cell, 0.0f);
    for (int j = 0; j + 1 < n; ++j)
        for (int i = 0; i + 1 < n; ++i) {
            const auto a = static_cast<uint32_t>(j * n + i), b = a + 1, c = a + uint32_t(n), d = c + 1;
            m.indices.insert(m.indices.end(), {a, b, d, a, d, c});
        }
    m.compute_bounds();
    return m;
}

/// The reference scene: an assembly of 18 instances of 5 parts (as in as1-oc-214-mat.stp)
/// in two sub-assemblies, with a mirrored instance, a transparent part, a material override,
/// a two-material mesh, and a group with nothing in it.
struct AssemblyScene {
    Scene scene;
    size_t parts = 18;
    size_t unique_meshes = 5;
    size_t mirrored_node = 0;
    size_t override_node = 0;
};

inline AssemblyScene make_assembly_scene() {
    SceneBuilder b("assembly");
    Material red{"red", {0.8f, 0.1f, 0.1f}, 1.0f, 0.0f, 0.5f, false};
    Material glass{"glass", {0.6f, 0.8f, 0.9f}, 0.3f, 0.0f, 0.1f, true};
    Material blue{"blue", {0.1f, 0.2f, 0.9f}, 1.0f, 0.0f, 0.6f, false};
    const auto m_red = static_cast<int32_t>(b.add_material(red));
    const auto m_glass = static_cast<int32_t>(b.add_material(glass));
    const auto m_blue = static_cast<int32_t>(b.add_material(blue));

    Mesh plate = make_box({0.2f, 0.1f, 0.01f}, "plate");
    plate.ensure_primitive(m_red);
    Mesh bolt = make_box({0.005f, 0.005f, 0.03f}, "bolt");
    Mesh nut = make_box({0.008f, 0.008f, 0.004f}, "nut");
    // Two materials on one mesh: faces 0..5 glass, 6..11 blue.
    Mesh cover = make_box({0.1f, 0.1f, 0.02f}, "cover");
    cover.primitives = {{0, 18, m_glass}, {18, 18, m_blue}};
    Mesh bracket = make_grid(4, 0.01f, "bracket");

    const auto plate_id = static_cast<int32_t>(b.add_mesh(std::move(plate)));
    const auto bolt_id = static_cast<int32_t>(b.add_mesh(std::move(bolt)));
    const auto nut_id = static_cast<int32_t>(b.add_mesh(std::move(nut)));
    const auto cover_id = static_cast<int32_t>(b.add_mesh(std::move(cover)));
    const auto bracket_id = static_cast<int32_t>(b.add_mesh(std::move(bracket)));

    AssemblyScene out;
    const uint32_t sub1 = b.add_node(0, NodeKind::Group, "sub1",
                                     glm::translate(glm::dmat4(1.0), {0.0, 0.0, 0.05}), -1, "0:1:1:1");
    const uint32_t sub2 = b.add_node(0, NodeKind::Group, "sub2",
                                     glm::rotate(glm::dmat4(1.0), 0.7, glm::dvec3(0, 0, 1)), -1, "0:1:1:2");
    b.add_node(0, NodeKind::Group, "empty_group");
    b.add_node(sub1, NodeKind::Geometry, "plate", glm::dmat4(1.0), plate_id, "0:1:1:1/0:1:1:3");
    b.add_node(sub2, NodeKind::Geometry, "cover", glm::translate(glm::dmat4(1.0), {0.0, 0.0, 0.1}),
               cover_id, "0:1:1:2/0:1:1:6");
    int part = 2;
    for (int k = 0; k < 6; ++k) {
        const glm::dvec3 at(-0.08 + 0.03 * k, 0.04, 0.0);
        b.add_node(sub1, NodeKind::Geometry, "bolt" + std::to_string(k),
                   glm::translate(glm::dmat4(1.0), at), bolt_id, "0:1:1:1/0:1:1:4:" + std::to_string(k));
        const uint32_t nid = b.add_node(sub1, NodeKind::Geometry, "nut" + std::to_string(k),
                                        glm::translate(glm::dmat4(1.0), at + glm::dvec3(0, 0, -0.012)),
                                        nut_id, "0:1:1:1/0:1:1:5:" + std::to_string(k));
        if (k == 3) b.set_material_override(nid, m_red);
        part += 2;
    }
    // Brackets: three plain, one mirrored (negative determinant).
    for (int k = 0; k < 4; ++k) {
        glm::dmat4 m = glm::translate(glm::dmat4(1.0), {0.05 * k, -0.05, 0.0});
        if (k == 3) m = glm::scale(m, {-1.0, 1.0, 1.0});
        b.add_node(sub2, NodeKind::Geometry, "bracket" + std::to_string(k), m, bracket_id,
                   "0:1:1:2/0:1:1:7:" + std::to_string(k));
        ++part;
    }
    out.scene = b.build("assembly.step");
    for (size_t i = 0; i < out.scene.node_count(); ++i) {
        if (out.scene.name[i] == "bracket3") out.mirrored_node = i;
        if (out.scene.name[i] == "nut3") out.override_node = i;
    }
    return out;
}

/// One part 1e6 m from the origin holding two 1 mm cubes 1 mm apart (the precision case),
/// a geometry node whose mesh is empty, and a 300x300 grid (90,000 vertices: 32-bit indices).
inline Scene make_far_scene() {
    SceneBuilder b("site");
    Mesh feature = make_box({0.001f, 0.001f, 0.001f}, "feature");
    Mesh second = make_box({0.001f, 0.001f, 0.001f}, "feature2");
    const auto base = static_cast<uint32_t>(feature.positions.size());
    for (glm::vec3 p : second.positions) feature.positions.push_back(p + glm::vec3(0.002f, 0, 0));
    for (glm::vec3 n : second.normals) feature.normals.push_back(n);
    for (uint32_t i : second.indices) feature.indices.push_back(i + base);
    feature.compute_bounds();
    const auto fid = static_cast<int32_t>(b.add_mesh(std::move(feature)));
    Mesh empty;
    empty.name = "empty";
    const auto eid = static_cast<int32_t>(b.add_mesh(std::move(empty)));
    const auto gid = static_cast<int32_t>(b.add_mesh(make_grid(300, 0.01f, "big_grid")));
    const uint32_t plant = b.add_node(0, NodeKind::Transform, "plant",
                                      glm::translate(glm::dmat4(1.0), {1.0e6, 2.0e6, 30.0}));
    b.add_node(plant, NodeKind::Geometry, "valve", glm::dmat4(1.0), fid, "valve");
    b.add_node(0, NodeKind::Geometry, "nothing", glm::dmat4(1.0), eid, "nothing");
    b.add_node(0, NodeKind::Geometry, "floor", glm::dmat4(1.0), gid, "floor");
    return b.build("site.step");
}

}  // namespace cad2sg::test
