// Index runs and strips of the glTF writer (see gltf_index_runs.h).
#include "gltf_index_runs.h"

#include <algorithm>
#include <span>
#include <string>
#include <utility>

#include "cad2sg/converters/mesh_ops.h"
#include "cad2sg/graph/errors.h"
#include "cad2sg/graph/parallel.h"

namespace cad2sg::detail {

std::vector<IndexRun> plan_index_runs(const Mesh& mesh) {
    std::vector<IndexRun> runs;
    const size_t nv = mesh.positions.size();
    if (nv == 0 || mesh.indices.empty()) return runs;
    constexpr uint32_t kSpan = 65535;  // lo..hi must satisfy hi - lo < kSpan
    constexpr uint32_t kMinRunTriangles = 2048;
    for (const Primitive& p : mesh.primitives) {
        if (p.index_count < 3 ||
            static_cast<size_t>(p.first_index) + p.index_count > mesh.indices.size())
            continue;
        const uint32_t count = p.index_count - p.index_count % 3;
        const uint32_t* idx = mesh.indices.data() + p.first_index;
        std::vector<IndexRun> mine;
        if (nv <= kSpan) {
            mine.push_back({0, static_cast<uint32_t>(nv - 1), 0, count, true, p.material});
        } else {
            IndexRun r{UINT32_MAX, 0, 0, 0, true, p.material};
            for (uint32_t t = 0; t < count; t += 3) {
                const uint32_t lo = std::min({r.lo, idx[t], idx[t + 1], idx[t + 2]});
                const uint32_t hi = std::max({r.hi, idx[t], idx[t + 1], idx[t + 2]});
                if (r.count > 0 && hi - lo >= kSpan) {
                    mine.push_back(r);
                    r = IndexRun{UINT32_MAX, 0, t, 0, true, p.material};
                    r.lo = std::min({idx[t], idx[t + 1], idx[t + 2]});
                    r.hi = std::max({idx[t], idx[t + 1], idx[t + 2]});
                } else {
                    r.lo = lo;
                    r.hi = hi;
                }
                r.count += 3;
            }
            if (r.count > 0) mine.push_back(r);
            // One triangle alone may span more than 65535 vertices, and many short runs
            // cost more accessors than they save: keep 32 bits then.
            const bool scattered =
                std::any_of(mine.begin(), mine.end(),
                            [](const IndexRun& x) { return x.hi - x.lo >= kSpan; }) ||
                mine.size() > 1 + count / (3 * kMinRunTriangles);
            if (scattered)
                mine.assign(
                    1, IndexRun{0, static_cast<uint32_t>(nv - 1), 0, count, false, p.material});
        }
        for (IndexRun& r : mine) {
            r.offset += p.first_index;
            runs.push_back(r);
        }
    }
    return runs;
}

RunIndices strip_index_run(const Mesh& mesh, const IndexRun& r) {
    RunIndices out;
    const uint32_t* src = mesh.indices.data() + r.offset;
    std::vector<uint32_t> local(r.count);
    for (uint32_t k = 0; k < r.count; ++k) local[k] = src[k] - r.lo;
    StripResult st = triangle_strip(local, r.hi - r.lo + 1);
    out.triangles = st.triangles;
    if (st.indices.size() < r.count) {
        out.idx = std::move(st.indices);
        out.mode = kModeTriangleStrip;
    } else if (st.dropped_degenerate) {
        append_strip_triangles(st.indices, false, out.idx);
    } else {
        out.idx = std::move(local);
    }
    for (uint32_t& v : out.idx) v += r.lo;
    return out;
}

IndexRuns assemble_index_runs(const Mesh& mesh, std::vector<IndexRun> runs,
                              const std::vector<RunIndices>& stripped) {
    IndexRuns out;
    for (size_t k = 0; k < runs.size(); ++k) {
        IndexRun r = runs[k];
        std::span<const uint32_t> idx(mesh.indices.data() + r.offset, r.count);
        size_t triangles = r.count / 3;
        if (!stripped.empty()) {
            idx = stripped[k].idx;
            triangles = stripped[k].triangles;
            r.mode = stripped[k].mode;
        }
        if (triangles == 0) continue;
        r.count = static_cast<uint32_t>(idx.size());
        if (r.u16) {
            r.offset = out.i16.size();
            for (uint32_t v : idx) out.i16.push_back(static_cast<uint16_t>(v - r.lo));
        } else {
            r.offset = out.i32.size();
            out.i32.insert(out.i32.end(), idx.begin(), idx.end());
        }
        out.triangles += triangles;
        out.runs.push_back(r);
    }
    return out;
}

void check_mesh_indices(const Mesh& mesh) {
    const size_t nv = mesh.positions.size();
    for (uint32_t idx : mesh.indices)
        if (idx >= nv)
            throw OutputError("mesh '" + mesh.name + "': index " + std::to_string(idx) +
                              " out of range (" + std::to_string(nv) + " vertices)");
}

std::vector<IndexRuns> prepare_strip_runs(const std::vector<Mesh>& meshes) {
    const size_t nm = meshes.size();
    std::vector<std::vector<IndexRun>> plans(nm);
    std::vector<std::pair<size_t, size_t>> jobs;  // (mesh, run)
    for (size_t m = 0; m < nm; ++m) {
        check_mesh_indices(meshes[m]);
        plans[m] = plan_index_runs(meshes[m]);
        for (size_t k = 0; k < plans[m].size(); ++k) jobs.emplace_back(m, k);
    }
    // Largest first, so that one big run does not finish last alone.
    std::sort(jobs.begin(), jobs.end(), [&](const auto& a, const auto& b) {
        return plans[a.first][a.second].count > plans[b.first][b.second].count;
    });
    std::vector<std::vector<RunIndices>> done(nm);
    for (size_t m = 0; m < nm; ++m) done[m].resize(plans[m].size());
    parallel_for(jobs.size(), 0, [&](size_t j) {
        const auto [m, k] = jobs[j];
        done[m][k] = strip_index_run(meshes[m], plans[m][k]);
    });
    std::vector<IndexRuns> prepared(nm);
    for (size_t m = 0; m < nm; ++m)
        prepared[m] = assemble_index_runs(meshes[m], std::move(plans[m]), done[m]);
    return prepared;
}

}  // namespace cad2sg::detail
