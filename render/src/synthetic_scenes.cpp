#include "cad2sg/render/synthetic_scenes.h"

#include <fmt/format.h>
#include <glm/gtc/matrix_transform.hpp>

#include <charconv>
#include <cmath>
#include <numbers>
#include <random>

#include "cad2sg/graph/errors.h"

namespace cad2sg::render {
namespace {

void finish(Mesh& m) {
    m.compute_bounds();
    m.ensure_primitive();
}

}  // namespace

Mesh make_box_mesh(const glm::dvec3& size) {
    Mesh m;
    m.name = "box";
    const glm::vec3 h = glm::vec3(size * 0.5);
    // Per face: normal axis, sign; corners CCW seen from outside.
    for (int axis = 0; axis < 3; ++axis) {
        for (int sgn = -1; sgn <= 1; sgn += 2) {
            glm::vec3 n(0.0f);
            n[axis] = float(sgn);
            const int u = (axis + 1) % 3, v = (axis + 2) % 3;
            const uint32_t base = uint32_t(m.positions.size());
            const float su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
            for (int k = 0; k < 4; ++k) {
                glm::vec3 p(0.0f);
                p[axis] = sgn * h[axis];
                p[u] = su[k] * h[u];
                p[v] = sv[k] * h[v];
                m.positions.push_back(p);
                m.normals.push_back(n);
            }
            // (u, v, axis) is right-handed, so CCW in (u, v) faces +axis.
            if (sgn > 0)
                m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
            else
                m.indices.insert(m.indices.end(), {base, base + 2, base + 1, base, base + 3, base + 2});
        }
    }
    finish(m);
    return m;
}

Mesh make_quad_mesh(double width, double height) {
    Mesh m;
    m.name = "quad";
    const float w = float(width * 0.5), h = float(height * 0.5);
    m.positions = {{-w, -h, 0.0f}, {w, -h, 0.0f}, {w, h, 0.0f}, {-w, h, 0.0f}};
    m.normals.assign(4, glm::vec3(0.0f, 0.0f, 1.0f));
    m.indices = {0, 1, 2, 0, 2, 3};
    finish(m);
    return m;
}

Mesh make_sphere_mesh(double radius, int segments) {
    Mesh m;
    m.name = "sphere";
    segments = std::max(segments, 4);
    const int rings = segments / 2;
    for (int r = 0; r <= rings; ++r) {
        const double th = std::numbers::pi * r / rings;
        for (int s = 0; s <= segments; ++s) {
            const double ph = 2.0 * std::numbers::pi * s / segments;
            const glm::dvec3 n{std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph)};
            m.positions.push_back(glm::vec3(n * radius));
            m.normals.push_back(glm::vec3(n));
        }
    }
    const uint32_t row = uint32_t(segments + 1);
    for (int r = 0; r < rings; ++r) {
        for (int s = 0; s < segments; ++s) {
            const uint32_t a = r * row + s, b = a + row;
            // Outward CCW: (a, a+1, b) with y down the rings and phi around.
            if (r > 0) m.indices.insert(m.indices.end(), {a, a + 1, b});
            if (r < rings - 1) m.indices.insert(m.indices.end(), {a + 1, b + 1, b});
        }
    }
    finish(m);
    return m;
}

Scene make_parts_scene(int parts, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    SceneBuilder b("parts");
    const int box = int(b.add_mesh(make_box_mesh({1.0, 1.0, 1.0})));
    const int slab = int(b.add_mesh(make_box_mesh({1.6, 0.3, 0.8})));
    const int sphere = int(b.add_mesh(make_sphere_mesh(0.5, 16)));
    const int quad = int(b.add_mesh(make_quad_mesh(1.2, 0.9)));
    const glm::vec3 colors[] = {{0.8f, 0.2f, 0.2f}, {0.2f, 0.7f, 0.3f}, {0.2f, 0.3f, 0.85f},
                                {0.85f, 0.75f, 0.2f}, {0.6f, 0.6f, 0.65f}, {0.7f, 0.3f, 0.7f}};
    std::vector<uint32_t> mats;
    for (int k = 0; k < 6; ++k) {
        Material mt;
        mt.name = fmt::format("m{}", k);
        mt.base_color = colors[k];
        mats.push_back(b.add_material(mt));
    }
    Material two_sided;
    two_sided.name = "two_sided";
    two_sided.base_color = {0.9f, 0.9f, 0.9f};
    two_sided.double_sided = true;
    const uint32_t ts = b.add_material(two_sided);
    b.meshes()[quad].primitives[0].material = int32_t(mats[0]);
    b.meshes()[sphere].primitives[0].material = int32_t(mats[2]);

    const int side = std::max(1, int(std::ceil(std::cbrt(double(parts)))));
    uint32_t group = 0;
    for (int p = 0; p < parts; ++p) {
        if (p % 8 == 0) group = b.add_node(0, NodeKind::Group, fmt::format("assembly{}", p / 8));
        const int x = p % side, y = (p / side) % side, z = p / (side * side);
        const glm::dvec3 pos = glm::dvec3(x, y, z) * 2.0 + glm::dvec3(u01(rng), u01(rng), u01(rng)) * 0.4;
        glm::dmat4 m = glm::translate(glm::dmat4(1.0), pos);
        m = glm::rotate(m, u01(rng) * 2.0 * std::numbers::pi,
                        glm::normalize(glm::dvec3(u01(rng) - 0.5, u01(rng) - 0.5, u01(rng) - 0.5) + 1e-3));
        glm::dvec3 sc{0.6 + 0.8 * u01(rng), 0.6 + 0.8 * u01(rng), 0.6 + 0.8 * u01(rng)};
        if (p % 7 == 3) sc.x = -sc.x;  // mirrored instance: negative determinant
        m = glm::scale(m, sc);
        const int kind = p % 4;
        const int mesh = kind == 0 ? box : kind == 1 ? slab : kind == 2 ? sphere : quad;
        const uint32_t n = b.add_node(group, NodeKind::Geometry, fmt::format("part{}", p), m, mesh);
        if (kind == 0 || kind == 1) b.set_material_override(n, int32_t(mats[(p / 4) % 6]));
        if (kind == 3 && p % 3 == 0) b.set_material_override(n, int32_t(ts));
    }
    return b.build("synthetic:parts");
}

Scene make_city_scene(int blocks, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u01(0.0, 1.0);
    SceneBuilder b("city");
    const int box = int(b.add_mesh(make_box_mesh({1.0, 1.0, 1.0})));
    const int facade = int(b.add_mesh(make_quad_mesh(1.0, 1.0)));
    const int ground = int(b.add_mesh(make_quad_mesh(1.0, 1.0)));
    Material wall{.name = "wall", .base_color = {0.75f, 0.7f, 0.62f}};
    Material glass{.name = "facade", .base_color = {0.35f, 0.5f, 0.7f}};
    Material asphalt{.name = "ground", .base_color = {0.3f, 0.3f, 0.32f}};
    b.meshes()[box].primitives[0].material = int32_t(b.add_material(wall));
    b.meshes()[facade].primitives[0].material = int32_t(b.add_material(glass));
    b.meshes()[ground].primitives[0].material = int32_t(b.add_material(asphalt));
    const double block = 40.0, street = 12.0, pitch = block + street;
    const double extent = blocks * pitch;
    glm::dmat4 g = glm::translate(glm::dmat4(1.0), glm::dvec3(extent * 0.5 - street * 0.5, 0.0, extent * 0.5 - street * 0.5));
    g = glm::rotate(g, -std::numbers::pi / 2, glm::dvec3(1, 0, 0));  // quad faces +z -> +y
    g = glm::scale(g, glm::dvec3(extent + street, extent + street, 1.0));
    b.add_node(0, NodeKind::Geometry, "ground", g, ground);
    for (int bx = 0; bx < blocks; ++bx) {
        for (int bz = 0; bz < blocks; ++bz) {
            const uint32_t blk = b.add_node(0, NodeKind::Group, fmt::format("block{}_{}", bx, bz),
                                            glm::translate(glm::dmat4(1.0), glm::dvec3(bx * pitch, 0.0, bz * pitch)));
            for (int k = 0; k < 4; ++k) {
                const double w = block * 0.5 - 2.0, h = 8.0 + 40.0 * u01(rng);
                const glm::dvec3 c{(k % 2) * block * 0.5 + w * 0.5 + 1.0, h * 0.5, (k / 2) * block * 0.5 + w * 0.5 + 1.0};
                const uint32_t bld = b.add_node(blk, NodeKind::Group, fmt::format("building{}", k));
                b.add_node(bld, NodeKind::Geometry, "walls",
                           glm::scale(glm::translate(glm::dmat4(1.0), c), glm::dvec3(w, h, w)), box);
                // Facade panels 5 cm in front of each wall, facing out.
                for (int f = 0; f < 4; ++f) {
                    const double ang = f * std::numbers::pi / 2;
                    const glm::dvec3 out{std::sin(ang), 0.0, std::cos(ang)};
                    glm::dmat4 m = glm::translate(glm::dmat4(1.0), c + out * (w * 0.5 + 0.05));
                    m = glm::rotate(m, ang, glm::dvec3(0, 1, 0));
                    m = glm::scale(m, glm::dvec3(w * 0.8, h * 0.8, 1.0));
                    b.add_node(bld, NodeKind::Geometry, fmt::format("facade{}", f), m, facade);
                }
            }
        }
    }
    return b.build("synthetic:city");
}

Scene make_tree_scene(int nodes, uint32_t seed) {
    (void)seed;
    SceneBuilder b("tree");
    const int box = int(b.add_mesh(make_box_mesh({0.8, 0.8, 0.8})));
    const size_t leaves = std::max<size_t>(1, size_t(std::max(nodes, 2)) * 3 / 4);
    // Level sizes bottom-up with fan-out 4; the root (node 0) is the top.
    std::vector<size_t> level{leaves};
    while (level.back() > 4) level.push_back((level.back() + 3) / 4);
    std::vector<uint32_t> ids_above{0}, ids;
    for (int l = int(level.size()) - 1; l >= 0; --l) {
        ids.assign(level[l], 0);
        for (size_t j = 0; j < level[l]; ++j) {
            const uint32_t parent = (size_t(l) + 1 == level.size()) ? 0 : ids_above[j / 4];
            if (l == 0) {
                // Morton-ordered grid position: siblings are neighbours in space.
                glm::dvec3 p(0.0);
                for (int bit = 0; bit < 21; ++bit) {
                    p.x += double((j >> (3 * bit)) & 1) * double(1u << bit);
                    p.y += double((j >> (3 * bit + 1)) & 1) * double(1u << bit);
                    p.z += double((j >> (3 * bit + 2)) & 1) * double(1u << bit);
                }
                ids[j] = b.add_node(parent, NodeKind::Geometry, "leaf", glm::translate(glm::dmat4(1.0), p), box);
            } else {
                ids[j] = b.add_node(parent, NodeKind::Group, "group");
            }
        }
        ids_above.swap(ids);
    }
    return b.build("synthetic:tree");
}

Scene make_synthetic_scene(const std::string& spec) {
    const std::string name = spec.substr(0, spec.find(':'));
    int n = 0;
    if (spec.size() > name.size()) {
        const std::string num = spec.substr(name.size() + 1);
        auto [p, ec] = std::from_chars(num.data(), num.data() + num.size(), n);
        if (ec != std::errc() || p != num.data() + num.size() || n < 1 || n > 10'000'000)
            throw UsageError(fmt::format("synthetic:{}: the size must be a positive integer", spec));
    }
    if (name == "parts") return make_parts_scene(n ? n : 200);
    if (name == "city") return make_city_scene(n ? n : 6);
    if (name == "tree") return make_tree_scene(n ? n : 100000);
    throw UsageError(fmt::format("synthetic:{}: unknown scene (parts[:N], city[:N], tree[:N])", spec));
}

}  // namespace cad2sg::render
