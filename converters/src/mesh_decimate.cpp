// Levels of detail by quadric-error edge collapses (Garland & Heckbert 1997) with
// OpenMesh's Decimater. OpenMesh stays in this file (STYLE.md rule 2; never beside
// OpenCASCADE, DEPENDENCIES.md trap 4).
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalFlippingT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>
#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>
#include <unordered_map>

#include "cad2sg/converters/mesh_ops.h"
#include "cad2sg/graph/errors.h"
#include "mesh_internal.h"

namespace cad2sg {
namespace {

struct OmTraits : public OpenMesh::DefaultTraits {
    VertexAttributes(OpenMesh::Attributes::Status);
    EdgeAttributes(OpenMesh::Attributes::Status);
    FaceAttributes(OpenMesh::Attributes::Status | OpenMesh::Attributes::Normal);
};
using OmMesh = OpenMesh::TriMesh_ArrayKernelT<OmTraits>;
using Decimater = OpenMesh::Decimater::DecimaterT<OmMesh>;
using ModQuadric = OpenMesh::Decimater::ModQuadricT<OmMesh>::Handle;
using ModNormalFlipping = OpenMesh::Decimater::ModNormalFlippingT<OmMesh>::Handle;

// Decimates the triangles [first, first + count) of `m` (indices) to about `target`
// triangles; appends the result's triangles (as vertex ids of `m`) to `out`.
void decimate_range(const Mesh& m, uint32_t first, uint32_t count, size_t target,
                    const std::vector<uint32_t>& pos_rep, std::vector<uint32_t>& out) {
    // OpenMesh prints "complex edge" for every refused face; they are counted here instead.
    static const bool quiet = (omerr().disable(), true);
    (void)quiet;
    OmMesh om;
    OpenMesh::VPropHandleT<uint32_t> src;
    om.add_property(src);
    std::unordered_map<uint32_t, OmMesh::VertexHandle> vh;  // welded id -> OpenMesh vertex
    std::vector<uint32_t> rejected;
    for (uint32_t i = first; i + 2 < first + count; i += 3) {
        OmMesh::VertexHandle h[3];
        uint32_t w[3];
        for (int k = 0; k < 3; ++k) {
            w[k] = pos_rep[m.indices[i + k]];
            auto it = vh.find(w[k]);
            if (it == vh.end()) {
                const glm::vec3& p = m.positions[w[k]];
                const auto nh = om.add_vertex(OmMesh::Point(p.x, p.y, p.z));
                om.property(src, nh) = w[k];
                it = vh.emplace(w[k], nh).first;
            }
            h[k] = it->second;
        }
        if (w[0] == w[1] || w[1] == w[2] || w[0] == w[2]) continue;  // degenerate: drop
        // add_face refuses non-manifold configurations (and logs to std::cerr): test first.
        if (!om.add_face(h[0], h[1], h[2]).is_valid()) {
            rejected.insert(rejected.end(), {m.indices[i], m.indices[i + 1], m.indices[i + 2]});
        }
    }
    const size_t keep = rejected.size() / 3;
    const size_t om_target = target > keep ? target - keep : 1;
    if (om.n_faces() > om_target) {
        om.update_face_normals();
        Decimater dec(om);
        ModQuadric quadric;
        ModNormalFlipping flipping;
        dec.add(quadric);
        dec.add(flipping);
        dec.module(quadric).unset_max_err();
        if (dec.initialize()) dec.decimate_to_faces(0, om_target);
        om.garbage_collection();
    }
    for (const auto& f : om.faces()) {
        for (const auto& v : f.vertices()) out.push_back(om.property(src, v));
    }
    out.insert(out.end(), rejected.begin(), rejected.end());
}

}  // namespace

Mesh decimate_mesh(const Mesh& m, double ratio, double crease_angle_deg) {
    if (!(ratio > 0.0 && ratio < 1.0))
        throw UsageError(fmt::format("LOD ratio {} must be between 0 and 1", ratio));
    Mesh out;
    out.name = m.name.empty() ? std::string() : m.name + fmt::format(" lod {:.3g}", ratio);
    // Weld by position (bit-equal) so that collapses cross the seams between a tessellation's
    // face patches; attributes come from each position's first vertex.
    const std::vector<uint32_t> rep =
        detail::cluster_vertices(m.positions, 0.0, [](uint32_t, uint32_t) { return true; });
    std::vector<uint32_t> tri;  // vertex ids of m
    tri.reserve(m.indices.size());
    std::vector<Primitive> prims = m.primitives;
    if (prims.empty() && !m.indices.empty())
        prims.push_back({0, static_cast<uint32_t>(m.indices.size()), -1});
    for (Primitive& pr : prims) {
        const auto first = static_cast<uint32_t>(tri.size());
        const size_t target = static_cast<size_t>(std::llround(ratio * (pr.index_count / 3)));
        decimate_range(m, pr.first_index, pr.index_count, std::max<size_t>(target, 1), rep, tri);
        pr.first_index = first;
        pr.index_count = static_cast<uint32_t>(tri.size()) - first;
    }
    // Compact to the used vertices.
    std::vector<uint32_t> remap(m.positions.size(), UINT32_MAX);
    for (uint32_t& v : tri) {
        if (remap[v] == UINT32_MAX) {
            remap[v] = static_cast<uint32_t>(out.positions.size());
            out.positions.push_back(m.positions[v]);
            if (!m.texcoords.empty()) out.texcoords.push_back(m.texcoords[v]);
            if (!m.colors.empty()) out.colors.push_back(m.colors[v]);
        }
        v = remap[v];
    }
    out.indices = std::move(tri);
    out.primitives = std::move(prims);
    if (!m.normals.empty()) recompute_normals(out, crease_angle_deg);
    out.compute_bounds();
    return out;
}

LodResult generate_lods(Scene& s, std::vector<double> ratios, unsigned threads) {
    const auto t0 = std::chrono::steady_clock::now();
    for (double r : ratios)
        if (!(r > 0.0 && r < 1.0))
            throw UsageError(fmt::format("LOD ratio {} must be between 0 and 1 (exclusive)", r));
    std::sort(ratios.begin(), ratios.end(), std::greater<>());
    ratios.erase(std::unique(ratios.begin(), ratios.end()), ratios.end());
    LodResult res;
    const size_t n = s.meshes.size();
    if (s.mesh_lods.size() != n) s.mesh_lods.resize(n);
    std::vector<std::vector<Mesh>> levels(n);
    std::atomic<size_t> next{0};
    auto work = [&] {
        for (size_t i; (i = next.fetch_add(1)) < n;) {
            const Mesh& m = s.meshes[i];
            size_t prev = m.triangle_count();
            for (double r : ratios) {
                Mesh lod = decimate_mesh(m, r);
                if (lod.triangle_count() >= prev || lod.triangle_count() == 0) continue;
                prev = lod.triangle_count();
                levels[i].push_back(std::move(lod));
            }
        }
    };
    unsigned nt = threads ? threads : std::max(1u, std::thread::hardware_concurrency());
    nt = static_cast<unsigned>(std::min<size_t>(nt, std::max<size_t>(n, 1)));
    std::vector<std::thread> pool;
    for (unsigned t = 1; t < nt; ++t) pool.emplace_back(work);
    work();
    for (auto& t : pool) t.join();
    for (size_t i = 0; i < n; ++i) {
        res.triangles_before += s.meshes[i].triangle_count();
        if (!levels[i].empty()) ++res.meshes;
        for (Mesh& lod : levels[i]) {
            res.triangles_lods += lod.triangle_count();
            s.mesh_lods[i].push_back(static_cast<int32_t>(s.meshes.size()));
            s.meshes.push_back(std::move(lod));
            ++res.lod_meshes;
        }
    }
    s.mesh_lods.resize(s.meshes.size());  // the added meshes have no levels of their own
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    spdlog::debug("LODs: {} meshes, {} levels added in {:.2f} s", res.meshes, res.lod_meshes, res.seconds);
    return res;
}

}  // namespace cad2sg
