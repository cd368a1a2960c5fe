// Structure parsing, the hierarchy measure, and the original / flat / depth-limited
// builders. The spatial builders (octree-like, BVH) are in restructure_spatial.cpp.
#include "cad2sg/converters/restructure.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <charconv>
#include <chrono>
#include <utility>

#include "cad2sg/graph/errors.h"
#include "restructure_internal.h"

namespace cad2sg {

namespace {

constexpr const char* kForms = "original, flat, depth:N, octree:N, octree, bvh";

uint32_t parse_level(std::string_view spec, std::string_view num) {
    uint32_t v = 0;
    const auto* end = num.data() + num.size();
    const auto [p, ec] = std::from_chars(num.data(), end, v);
    if (num.empty() || ec != std::errc() || p != end)
        throw UsageError(fmt::format("structure '{}': '{}' is not a level count (expected {})", spec,
                                     num, kForms));
    if (v == 0 || v > 1000000)
        throw UsageError(fmt::format("structure '{}': the level count must be 1..1000000", spec));
    return v;
}

void check_structure(const Structure& st) {
    if ((st.kind == StructureKind::Depth && st.max_depth == 0))
        throw UsageError("structure depth:N needs N >= 1");
    if (st.leaf_size == 0) throw UsageError("leaf size must be >= 1");
    if (st.kind == StructureKind::Bvh && (st.bvh_bins < 2 || st.bvh_bins > 256))
        throw UsageError("BVH bins must be 2..256");
}

// Copies node arrays unchanged (the `original` structure).
void copy_nodes(const Scene& in, Scene& out) {
    out.kind = in.kind;
    out.parent = in.parent;
    out.subtree_size = in.subtree_size;
    out.name = in.name;
    out.source_path = in.source_path;
    out.local = in.local;
    out.world = in.world;
    out.local_bounds = in.local_bounds;
    out.world_bounds = in.world_bounds;
    out.mesh = in.mesh;
    out.material_override = in.material_override;
}

void build_flat(const Scene& in, Scene& out) {
    size_t parts = 0;
    for (NodeKind k : in.kind) parts += k == NodeKind::Geometry;
    detail::PreorderEmitter em(out, parts + 1);
    // The root becomes an identity group; a geometry root becomes its first child.
    const uint32_t root = em.add_group(-1, in.name[0]);
    out.source_path[root] = in.source_path[0];
    for (uint32_t i = 0; i < in.node_count(); ++i) {
        if (in.kind[i] == NodeKind::Geometry) em.copy_node(in, i, 0, in.world[i]);
    }
    em.finish();
}

// depth:N. Nodes at depth < N stay where they are. Geometry nodes at depth >= N become
// children of their ancestor at depth N-1 (so they sit at depth N) with the transform
// relative to that ancestor, composed in double along the path; other nodes at depth >= N
// are dropped (they draw nothing).
void build_depth(const Scene& in, uint32_t n_levels, Scene& out) {
    const size_t n = in.node_count();
    std::vector<uint32_t> depth(n, 0);
    std::vector<int32_t> anchor(n, -1);  // output id of the depth N-1 ancestor (or self)
    std::vector<glm::dmat4> rel(n, glm::dmat4(1.0));  // transform relative to that ancestor
    std::vector<int32_t> new_id(n, -1);
    detail::PreorderEmitter em(out, n);
    for (uint32_t i = 0; i < n; ++i) {
        const int32_t p = in.parent[i];
        if (p >= 0) depth[i] = depth[static_cast<size_t>(p)] + 1;
        const uint32_t d = depth[i];
        if (d < n_levels) {
            const int32_t np = p < 0 ? -1 : new_id[static_cast<size_t>(p)];
            new_id[i] = static_cast<int32_t>(em.copy_node(in, i, np, in.local[i]));
            if (d + 1 == n_levels) anchor[i] = new_id[i];
            continue;
        }
        const auto up = static_cast<size_t>(p);
        anchor[i] = anchor[up];
        rel[i] = d == n_levels ? in.local[i] : rel[up] * in.local[i];
        if (in.kind[i] == NodeKind::Geometry) em.copy_node(in, i, anchor[i], rel[i]);
    }
    em.finish();
}

Scene restructure_impl(const Scene& in, const Structure& st, Scene out, RestructureReport* report) {
    check_structure(st);
    const auto t0 = std::chrono::steady_clock::now();
    if (in.empty()) {
        // Nothing to organise.
    } else {
        switch (st.kind) {
            case StructureKind::Original: copy_nodes(in, out); break;
            case StructureKind::Flat: build_flat(in, out); break;
            case StructureKind::Depth: build_depth(in, st.max_depth, out); break;
            case StructureKind::Octree:
                detail::build_octree(in, detail::collect_parts(in, out.meshes), st, out);
                break;
            case StructureKind::Bvh:
                detail::build_bvh(in, detail::collect_parts(in, out.meshes), st, out);
                break;
        }
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (report) {
        *report = measure_hierarchy(out);
        report->build_seconds = secs;
    }
    spdlog::debug("restructure {}: {} -> {} nodes in {:.2f} ms", to_string(st), in.node_count(),
                  out.node_count(), secs * 1e3);
    return out;
}

}  // namespace

Structure parse_structure(std::string_view spec) {
    Structure st;
    const size_t colon = spec.find(':');
    const std::string_view head = spec.substr(0, colon);
    const bool has_n = colon != std::string_view::npos;
    const std::string_view num = has_n ? spec.substr(colon + 1) : std::string_view{};
    auto no_arg = [&](StructureKind k) {
        if (has_n)
            throw UsageError(fmt::format("structure '{}': '{}' takes no level count (expected {})",
                                         spec, head, kForms));
        st.kind = k;
    };
    if (head == "original") {
        no_arg(StructureKind::Original);
    } else if (head == "flat") {
        no_arg(StructureKind::Flat);
    } else if (head == "bvh") {
        no_arg(StructureKind::Bvh);
    } else if (head == "depth") {
        if (!has_n)
            throw UsageError(fmt::format("structure '{}': depth needs a level count, e.g. depth:4", spec));
        st.kind = StructureKind::Depth;
        st.max_depth = parse_level(spec, num);
    } else if (head == "octree") {
        st.kind = StructureKind::Octree;
        st.max_depth = has_n ? parse_level(spec, num) : 0;
    } else {
        throw UsageError(fmt::format("unknown structure '{}' (expected {})", spec, kForms));
    }
    return st;
}

std::string to_string(const Structure& s) {
    switch (s.kind) {
        case StructureKind::Original: return "original";
        case StructureKind::Flat: return "flat";
        case StructureKind::Depth: return fmt::format("depth:{}", s.max_depth);
        case StructureKind::Octree:
            return s.max_depth ? fmt::format("octree:{}", s.max_depth) : std::string("octree");
        case StructureKind::Bvh: return "bvh";
    }
    return "?";
}

RestructureReport measure_hierarchy(const Scene& s) {
    RestructureReport r;
    r.nodes = s.node_count();
    if (s.empty()) return r;
    std::vector<uint32_t> depth(r.nodes, 0);
    double inner_volume = 0.0;
    for (size_t i = 0; i < r.nodes; ++i) {
        if (s.parent[i] >= 0) depth[i] = depth[static_cast<size_t>(s.parent[i])] + 1;
        r.depth = std::max(r.depth, depth[i]);
        r.parts += s.kind[i] == NodeKind::Geometry;
        if (s.subtree_size[i] > 1) {
            ++r.inner_nodes;
            if (i > 0) inner_volume += s.world_bounds[i].volume();
        }
    }
    const double root_volume = s.world_bounds[0].volume();
    r.inner_volume_ratio = root_volume > 0.0 ? inner_volume / root_volume : 0.0;
    return r;
}

Scene restructure(const Scene& in, const Structure& structure, RestructureReport* report) {
    Scene out;
    out.meshes = in.meshes;
    out.materials = in.materials;
    out.mesh_lods = in.mesh_lods;
    out.notes = in.notes;
    out.source_file = in.source_file;
    out.up_axis = in.up_axis;
    return restructure_impl(in, structure, std::move(out), report);
}

Scene restructure(Scene&& in, const Structure& structure, RestructureReport* report) {
    Scene out;
    out.meshes = std::move(in.meshes);
    out.materials = std::move(in.materials);
    out.mesh_lods = std::move(in.mesh_lods);
    out.notes = std::move(in.notes);
    out.source_file = std::move(in.source_file);
    out.up_axis = in.up_axis;
    return restructure_impl(in, structure, std::move(out), report);
}

namespace detail {

PreorderEmitter::PreorderEmitter(Scene& out, size_t expected_nodes) : s_(out) {
    s_.kind.reserve(expected_nodes);
    s_.parent.reserve(expected_nodes);
    s_.name.reserve(expected_nodes);
    s_.source_path.reserve(expected_nodes);
    s_.local.reserve(expected_nodes);
    s_.mesh.reserve(expected_nodes);
    s_.material_override.reserve(expected_nodes);
}

uint32_t PreorderEmitter::copy_node(const Scene& in, uint32_t src, int32_t parent,
                                    const glm::dmat4& local) {
    const auto id = static_cast<uint32_t>(s_.kind.size());
    s_.kind.push_back(in.kind[src]);
    s_.parent.push_back(parent);
    s_.name.push_back(in.name[src]);
    s_.source_path.push_back(in.source_path[src]);
    s_.local.push_back(local);
    s_.mesh.push_back(in.mesh[src]);
    s_.material_override.push_back(in.material_override[src]);
    return id;
}

uint32_t PreorderEmitter::add_group(int32_t parent, std::string name) {
    const auto id = static_cast<uint32_t>(s_.kind.size());
    s_.kind.push_back(NodeKind::Group);
    s_.parent.push_back(parent);
    s_.name.push_back(std::move(name));
    s_.source_path.emplace_back();
    s_.local.emplace_back(1.0);
    s_.mesh.push_back(-1);
    s_.material_override.push_back(-1);
    return id;
}

void PreorderEmitter::finish() {
    const size_t n = s_.kind.size();
    s_.subtree_size.assign(n, 1);
    for (size_t i = n; i-- > 1;) s_.subtree_size[static_cast<size_t>(s_.parent[i])] += s_.subtree_size[i];
    s_.world.assign(n, glm::dmat4(1.0));
    s_.local_bounds.assign(n, Aabb{});
    s_.world_bounds.assign(n, Aabb{});
    s_.update_world();
}

PartBoxes collect_parts(const Scene& in, const std::vector<Mesh>& meshes) {
    PartBoxes p;
    size_t count = 0;
    for (NodeKind k : in.kind) count += k == NodeKind::Geometry;
    p.node.reserve(count);
    p.bmin.reserve(count);
    p.bmax.reserve(count);
    p.centre.reserve(count);
    for (uint32_t i = 0; i < in.node_count(); ++i) {
        if (in.kind[i] != NodeKind::Geometry) continue;
        const int32_t m = in.mesh[i];
        Aabb b;
        if (m >= 0 && static_cast<size_t>(m) < meshes.size())
            b = meshes[static_cast<size_t>(m)].bounds.transformed(in.world[i]);
        if (b.empty()) b.extend(glm::dvec3(in.world[i][3]));
        p.node.push_back(i);
        p.bmin.push_back(b.min);
        p.bmax.push_back(b.max);
        p.centre.push_back(b.center());
        p.bounds.extend(b);
    }
    return p;
}

}  // namespace detail
}  // namespace cad2sg
