#include "cad2sg/graph/scene.h"

#include <fmt/format.h>

#include <cmath>
#include <utility>

#include "cad2sg/graph/finite.h"

namespace cad2sg {

const char* to_string(NodeKind k) {
    switch (k) {
        case NodeKind::Group: return "group";
        case NodeKind::Transform: return "transform";
        case NodeKind::Geometry: return "geometry";
    }
    return "?";
}

uint32_t Scene::append_node(int32_t parent_id, NodeKind k, std::string node_name,
                            const glm::dmat4& local_matrix, int32_t mesh_id) {
    const auto id = static_cast<uint32_t>(kind.size());
    kind.push_back(k);
    parent.push_back(parent_id);
    subtree_size.push_back(1);
    name.push_back(std::move(node_name));
    source_path.emplace_back();
    local.push_back(local_matrix);
    world.push_back(local_matrix);
    local_bounds.emplace_back();
    world_bounds.emplace_back();
    mesh.push_back(mesh_id);
    material_override.push_back(-1);
    for (int32_t a = parent_id; a >= 0; a = parent[static_cast<size_t>(a)]) {
        ++subtree_size[static_cast<size_t>(a)];
    }
    return id;
}

void Scene::compute_node_bounds(uint32_t i) {
    local_bounds[i] = {};
    world_bounds[i] = {};
    if (mesh[i] >= 0) {
        const Aabb& mb = meshes[static_cast<size_t>(mesh[i])].bounds;
        local_bounds[i] = mb;
        world_bounds[i] = mb.transformed(world[i]);
    }
}

void Scene::update_world() {
    const size_t n = node_count();
    // Pre-order: a parent's world matrix is final before its children are visited.
    for (size_t i = 0; i < n; ++i) {
        world[i] = parent[i] < 0 ? local[i] : world[static_cast<size_t>(parent[i])] * local[i];
        compute_node_bounds(static_cast<uint32_t>(i));
    }
    // Reverse pre-order: children are final before their parent absorbs them.
    for (size_t i = n; i-- > 1;) {
        if (parent[i] < 0) continue;
        const auto p = static_cast<size_t>(parent[i]);
        world_bounds[p].extend(world_bounds[i]);
        local_bounds[p].extend(local_bounds[i].transformed(local[i]));
    }
}

void Scene::refit_subtree(uint32_t root) {
    const uint32_t end = root + subtree_size[root];
    for (uint32_t i = root; i < end; ++i) {
        world[i] = parent[i] < 0 ? local[i] : world[static_cast<size_t>(parent[i])] * local[i];
        compute_node_bounds(i);
    }
    for (uint32_t i = end; i-- > root + 1;) {
        const auto p = static_cast<size_t>(parent[i]);
        world_bounds[p].extend(world_bounds[i]);
        local_bounds[p].extend(local_bounds[i].transformed(local[i]));
    }
}

void Scene::refit_from_children(uint32_t a) {
    compute_node_bounds(a);
    const uint32_t end = a + subtree_size[a];
    for (uint32_t c = a + 1; c < end; c += subtree_size[c]) {
        world_bounds[a].extend(world_bounds[c]);
        local_bounds[a].extend(local_bounds[c].transformed(local[c]));
    }
}

void Scene::update_subtree(uint32_t root) {
    refit_subtree(root);
    // Refit the ancestors from their direct children (the subtree's box may have shrunk).
    for (int32_t a = parent[root]; a >= 0; a = parent[static_cast<size_t>(a)])
        refit_from_children(static_cast<uint32_t>(a));
}

std::vector<uint32_t> Scene::depths() const {
    std::vector<uint32_t> d(node_count(), 0);
    for (size_t i = 0; i < node_count(); ++i) {
        if (parent[i] >= 0) d[i] = d[static_cast<size_t>(parent[i])] + 1;
    }
    return d;
}

std::vector<uint32_t> Scene::children(uint32_t i) const {
    std::vector<uint32_t> out;
    const uint32_t end = i + subtree_size[i];
    for (uint32_t c = i + 1; c < end; c += subtree_size[c]) out.push_back(c);
    return out;
}


std::vector<std::string> Scene::validate(size_t max_problems) const {
    std::vector<std::string> out;
    auto fail = [&](std::string s) {
        if (out.size() < max_problems) out.push_back(std::move(s));
    };
    const size_t n = node_count();
    if (parent.size() != n || subtree_size.size() != n || name.size() != n ||
        source_path.size() != n || local.size() != n || world.size() != n ||
        local_bounds.size() != n || world_bounds.size() != n || mesh.size() != n ||
        material_override.size() != n) {
        fail("node arrays have different sizes");
        return out;
    }
    if (n == 0) return out;
    if (parent[0] != -1) fail("node 0 is not a root");
    if (subtree_size[0] != n) fail(fmt::format("root subtree size {} != {} nodes", subtree_size[0], n));
    for (size_t i = 1; i < n && out.size() < max_problems; ++i) {
        const int32_t p = parent[i];
        if (p < 0 || static_cast<size_t>(p) >= i) {
            fail(fmt::format("node {}: parent {} does not precede it", i, p));
            continue;
        }
        const auto up = static_cast<size_t>(p);
        if (i + subtree_size[i] > up + subtree_size[up] || subtree_size[i] == 0)
            fail(fmt::format("node {}: subtree leaves its parent's subtree", i));
        if (!world_bounds[up].contains(world_bounds[i]))
            fail(fmt::format("node {}: world box not inside parent {}'s", i, p));
    }
    for (size_t i = 0; i < n; ++i) {
        if (kind[i] == NodeKind::Geometry) {
            if (mesh[i] < 0 || static_cast<size_t>(mesh[i]) >= meshes.size())
                fail(fmt::format("node {}: mesh index {} out of range", i, mesh[i]));
        } else if (mesh[i] != -1) {
            fail(fmt::format("node {}: non-geometry node has mesh {}", i, mesh[i]));
        }
        if (material_override[i] < -1 ||
            material_override[i] >= static_cast<int32_t>(materials.size()))
            fail(fmt::format("node {}: material override {} out of range", i, material_override[i]));
        if (!all_finite(local[i]) || !all_finite(world[i])) fail(fmt::format("node {}: NaN/inf transform", i));
        if (!all_finite(local_bounds[i]) || !all_finite(world_bounds[i]))
            fail(fmt::format("node {}: NaN/inf bounds", i));
    }
    if (!mesh_lods.empty() && mesh_lods.size() != meshes.size())
        fail(fmt::format("mesh_lods has {} entries for {} meshes", mesh_lods.size(), meshes.size()));
    for (size_t m = 0; m < mesh_lods.size(); ++m)
        for (int32_t l : mesh_lods[m])
            if (l < 0 || static_cast<size_t>(l) >= meshes.size())
                fail(fmt::format("mesh {}: level-of-detail mesh {} out of range", m, l));
    for (size_t m = 0; m < meshes.size(); ++m) {
        const Mesh& me = meshes[m];
        const size_t nv = me.positions.size();
        if (me.indices.size() % 3) fail(fmt::format("mesh {}: index count not a multiple of 3", m));
        if ((!me.normals.empty() && me.normals.size() != nv) ||
            (!me.texcoords.empty() && me.texcoords.size() != nv) ||
            (!me.colors.empty() && me.colors.size() != nv))
            fail(fmt::format("mesh {}: attribute sizes differ from positions", m));
        for (uint32_t idx : me.indices) {
            if (idx >= nv) {
                fail(fmt::format("mesh {}: index {} >= {} vertices", m, idx, nv));
                break;
            }
        }
        for (const auto& p : me.positions) {
            if (!all_finite(p)) {
                fail(fmt::format("mesh {}: NaN/inf position", m));
                break;
            }
        }
        uint32_t next = 0;
        for (const Primitive& pr : me.primitives) {
            if (pr.first_index != next) fail(fmt::format("mesh {}: primitives leave a gap", m));
            next = pr.first_index + pr.index_count;
            if (pr.material < -1 || pr.material >= static_cast<int32_t>(materials.size()))
                fail(fmt::format("mesh {}: primitive material {} out of range", m, pr.material));
        }
        if (next != me.indices.size())
            fail(fmt::format("mesh {}: primitives cover {} of {} indices", m, next, me.indices.size()));
        Aabb b;
        for (const auto& p : me.positions) b.extend(glm::dvec3(p));
        if (!me.bounds.contains(b)) fail(fmt::format("mesh {}: bounds do not contain positions", m));
    }
    return out;
}

SceneBuilder::SceneBuilder(std::string root_name) {
    nodes_.push_back({NodeKind::Group, -1, -1, std::move(root_name), {}, glm::dmat4(1.0), {}});
}

uint32_t SceneBuilder::add_node(uint32_t parent_id, NodeKind k, std::string node_name,
                                const glm::dmat4& local_matrix, int32_t mesh_id,
                                std::string source_path) {
    const auto id = static_cast<uint32_t>(nodes_.size());
    nodes_.push_back({k, mesh_id, -1, std::move(node_name), std::move(source_path), local_matrix, {}});
    nodes_.at(parent_id).children.push_back(id);
    return id;
}

void SceneBuilder::set_material_override(uint32_t node, int32_t material) {
    nodes_.at(node).material_override = material;
}

uint32_t SceneBuilder::add_mesh(Mesh m) {
    if (m.bounds.empty() && !m.positions.empty()) m.compute_bounds();
    m.ensure_primitive();
    meshes_.push_back(std::move(m));
    return static_cast<uint32_t>(meshes_.size() - 1);
}

uint32_t SceneBuilder::add_material(const Material& m) {
    for (size_t i = 0; i < materials_.size(); ++i)
        if (materials_[i] == m) return static_cast<uint32_t>(i);
    materials_.push_back(m);
    return static_cast<uint32_t>(materials_.size() - 1);
}

Scene SceneBuilder::build(std::string source_file) {
    Scene s;
    const size_t n = nodes_.size();
    s.kind.reserve(n);
    s.parent.reserve(n);
    // Iterative pre-order walk; `stack` holds (builder id, new parent id).
    std::vector<std::pair<uint32_t, int32_t>> stack{{0u, -1}};
    while (!stack.empty()) {
        auto [b, p] = stack.back();
        stack.pop_back();
        Node& nd = nodes_[b];
        const auto id = static_cast<uint32_t>(s.kind.size());
        s.kind.push_back(nd.kind);
        s.parent.push_back(p);
        s.name.push_back(std::move(nd.name));
        s.source_path.push_back(std::move(nd.source_path));
        s.local.push_back(nd.local);
        s.mesh.push_back(nd.mesh);
        s.material_override.push_back(nd.material_override);
        for (size_t c = nd.children.size(); c-- > 0;) {
            stack.emplace_back(nd.children[c], static_cast<int32_t>(id));
        }
    }
    // Subtree sizes in reverse pre-order (children are complete before their parent).
    s.subtree_size.assign(s.kind.size(), 1);
    for (size_t i = s.kind.size(); i-- > 1;)
        s.subtree_size[static_cast<size_t>(s.parent[i])] += s.subtree_size[i];
    s.world.assign(s.kind.size(), glm::dmat4(1.0));
    s.local_bounds.assign(s.kind.size(), Aabb{});
    s.world_bounds.assign(s.kind.size(), Aabb{});
    s.meshes = std::move(meshes_);
    s.materials = std::move(materials_);
    s.notes = std::move(notes_);
    s.source_file = std::move(source_file);
    s.update_world();
    *this = SceneBuilder();
    return s;
}

SceneStats compute_stats(const Scene& s) {
    SceneStats st;
    st.nodes = s.node_count();
    st.meshes = s.meshes.size();
    st.materials = s.materials.size();
    std::vector<size_t> uses(s.meshes.size(), 0);
    const std::vector<uint32_t> d = s.depths();
    for (size_t i = 0; i < s.node_count(); ++i) {
        switch (s.kind[i]) {
            case NodeKind::Group: ++st.groups; break;
            case NodeKind::Transform: ++st.transforms; break;
            case NodeKind::Geometry:
                ++st.parts;
                if (s.mesh[i] >= 0) {
                    ++uses[static_cast<size_t>(s.mesh[i])];
                    st.triangles += s.meshes[static_cast<size_t>(s.mesh[i])].triangle_count();
                }
                break;
        }
        st.max_depth = std::max(st.max_depth, d[i]);
        if (st.nodes_per_level.size() <= d[i]) st.nodes_per_level.resize(d[i] + 1, 0);
        ++st.nodes_per_level[d[i]];
    }
    for (size_t m = 0; m < s.meshes.size(); ++m) {
        st.unique_triangles += s.meshes[m].triangle_count();
        st.vertices += s.meshes[m].vertex_count();
        st.primitives += s.meshes[m].primitives.size();
        if (uses[m] >= 2) {
            ++st.shared_meshes;
            st.instanced_parts += uses[m];
        }
    }
    if (!s.empty()) st.bounds = s.world_bounds[0];
    return st;
}

}  // namespace cad2sg
