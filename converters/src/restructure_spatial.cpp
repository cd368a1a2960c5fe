// The spatial builders: the thesis's octree-like graph (Section 6.5.1) and a binned SAH BVH
// (Wald, "On fast construction of SAH-based bounding volume hierarchies", 2007).
// Both sort an index array in place (counting sort into octants / partition by bin), keep
// their work on an explicit stack, and emit the output in pre-order as they go: popping a
// cell emits its node, then its children are pushed in reverse order, so a subtree is
// complete before its next sibling is popped.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "restructure_internal.h"

namespace cad2sg::detail {
namespace {

/// A cube's subdivision depth beyond which a double midpoint no longer separates centres
/// (2^-52 of the root cube): the unlimited octree stops there even for distinct centres.
constexpr uint32_t kMaxOctreeLevel = 52;

uint32_t root_id_or_group(PreorderEmitter& em, bool is_root, int32_t parent, std::string name) {
    return is_root ? 0u : em.add_group(parent, std::move(name));
}

double half_area(const glm::dvec3& mn, const glm::dvec3& mx) {
    const glm::dvec3 d = mx - mn;
    return d.x * d.y + d.y * d.z + d.z * d.x;
}

}  // namespace

void build_octree(const Scene& in, const PartBoxes& parts, const Structure& st, Scene& out) {
    const auto n = static_cast<uint32_t>(parts.node.size());
    PreorderEmitter em(out, n + n / 2 + 2);
    em.add_group(-1, in.name[0]);
    out.source_path[0] = in.source_path[0];

    // The scene's bounding cube: centred on the box, side = its largest extent.
    const glm::dvec3 size = parts.bounds.size();
    const double root_half = 0.5 * std::max({size.x, size.y, size.z});
    const glm::dvec3 root_centre = n ? parts.bounds.center() : glm::dvec3(0.0);

    std::vector<uint32_t> idx(n), scratch(n);
    for (uint32_t i = 0; i < n; ++i) idx[i] = i;

    struct Cell {
        uint32_t begin, end;
        int32_t parent;     // output id of the node this cell's node hangs under
        uint32_t depth;     // output depth this cell's node would have
        uint32_t level;     // subdivision level of the geometric cell
        bool is_root;       // the cell's contents go straight under node 0
        glm::dvec3 centre;
        double half;
        uint64_t ix, iy, iz;  // integer cell coordinates at `level` (for names)
    };
    std::vector<Cell> stack;
    stack.push_back({0, n, -1, 0, 0, true, root_centre, root_half, 0, 0, 0});
    const uint32_t k = st.leaf_size;
    const uint32_t max_depth = st.max_depth;  // 0 = unlimited

    auto emit_parts = [&](uint32_t b, uint32_t e, int32_t parent) {
        for (uint32_t j = b; j < e; ++j) {
            const uint32_t src = parts.node[idx[j]];
            em.copy_node(in, src, parent, in.world[src]);
        }
    };

    while (!stack.empty()) {
        const Cell c = stack.back();
        stack.pop_back();
        const uint32_t count = c.end - c.begin;
        if (count == 0) continue;
        if (!c.is_root && count == 1) {  // a one-part cell collapses into its part
            emit_parts(c.begin, c.end, c.parent);
            continue;
        }
        // A cell's node at depth D has sub-cell nodes at D+1 and their parts at D+2.
        bool split = count > k && (max_depth == 0 || c.depth + 2 <= max_depth) &&
                     c.level < kMaxOctreeLevel && c.half > 0.0;
        if (split) {
            // Coincident centres can never be separated: such a cell stays a leaf.
            glm::dvec3 mn = parts.centre[idx[c.begin]], mx = mn;
            for (uint32_t j = c.begin + 1; j < c.end; ++j) {
                mn = glm::min(mn, parts.centre[idx[j]]);
                mx = glm::max(mx, parts.centre[idx[j]]);
            }
            split = mn != mx;
        }
        const std::string name =
            c.is_root ? std::string() : fmt::format("octree L{} [{},{},{}]", c.level, c.ix, c.iy, c.iz);
        if (!split) {
            const uint32_t g = root_id_or_group(em, c.is_root, c.parent, name);
            emit_parts(c.begin, c.end, static_cast<int32_t>(g));
            continue;
        }
        // Counting sort of the range into the 8 octants (stable: pre-order kept per octant).
        std::array<uint32_t, 9> start{};
        for (uint32_t j = c.begin; j < c.end; ++j) {
            const glm::dvec3& p = parts.centre[idx[j]];
            const uint32_t o = (p.x >= c.centre.x ? 1u : 0u) | (p.y >= c.centre.y ? 2u : 0u) |
                               (p.z >= c.centre.z ? 4u : 0u);
            ++start[o + 1];
        }
        uint32_t nonempty = 0;
        for (uint32_t o = 0; o < 8; ++o) nonempty += start[o + 1] > 0;
        for (uint32_t o = 0; o < 8; ++o) start[o + 1] += start[o];
        std::array<uint32_t, 8> fill{};
        for (uint32_t o = 0; o < 8; ++o) fill[o] = c.begin + start[o];
        for (uint32_t j = c.begin; j < c.end; ++j) {
            const glm::dvec3& p = parts.centre[idx[j]];
            const uint32_t o = (p.x >= c.centre.x ? 1u : 0u) | (p.y >= c.centre.y ? 2u : 0u) |
                               (p.z >= c.centre.z ? 4u : 0u);
            scratch[fill[o]++] = idx[j];
        }
        std::copy(scratch.begin() + c.begin, scratch.begin() + c.end, idx.begin() + c.begin);

        const double h = 0.5 * c.half;
        auto child = [&](uint32_t o, int32_t parent, uint32_t depth, bool is_root) {
            Cell s;
            s.begin = c.begin + start[o];
            s.end = c.begin + start[o + 1];
            s.parent = parent;
            s.depth = depth;
            s.level = c.level + 1;
            s.is_root = is_root;
            s.centre = c.centre + glm::dvec3((o & 1) ? h : -h, (o & 2) ? h : -h, (o & 4) ? h : -h);
            s.half = h;
            s.ix = 2 * c.ix + (o & 1);
            s.iy = 2 * c.iy + ((o >> 1) & 1);
            s.iz = 2 * c.iz + ((o >> 2) & 1);
            return s;
        };
        if (nonempty == 1) {
            // A cell with one non-empty octant collapses: the octant takes its place.
            for (uint32_t o = 0; o < 8; ++o)
                if (start[o + 1] > start[o]) stack.push_back(child(o, c.parent, c.depth, c.is_root));
            continue;
        }
        const uint32_t g = root_id_or_group(em, c.is_root, c.parent, name);
        for (uint32_t o = 8; o-- > 0;)
            if (start[o + 1] > start[o])
                stack.push_back(child(o, static_cast<int32_t>(g), c.depth + 1, false));
    }
    em.finish();
}

void build_bvh(const Scene& in, const PartBoxes& parts, const Structure& st, Scene& out) {
    const auto n = static_cast<uint32_t>(parts.node.size());
    PreorderEmitter em(out, 2 * n + 1);
    em.add_group(-1, in.name[0]);
    out.source_path[0] = in.source_path[0];

    std::vector<uint32_t> idx(n);
    for (uint32_t i = 0; i < n; ++i) idx[i] = i;
    const uint32_t nb = st.bvh_bins;
    struct Bin {
        glm::dvec3 mn, mx;
        uint32_t count;
    };
    std::vector<Bin> bins(nb);
    std::vector<double> right_area(nb);
    std::vector<uint32_t> right_count(nb);

    struct Range {
        uint32_t begin, end;
        int32_t parent;
        bool is_root;
    };
    std::vector<Range> stack;
    stack.push_back({0, n, -1, true});
    uint64_t serial = 0;
    constexpr double inf = std::numeric_limits<double>::infinity();

    while (!stack.empty()) {
        const Range r = stack.back();
        stack.pop_back();
        const uint32_t count = r.end - r.begin;
        if (count == 0) continue;
        if (!r.is_root && count == 1) {
            const uint32_t src = parts.node[idx[r.begin]];
            em.copy_node(in, src, r.parent, in.world[src]);
            continue;
        }
        const std::string name = r.is_root ? std::string() : fmt::format("bvh {}", serial++);
        if (count <= st.leaf_size) {
            const uint32_t g = root_id_or_group(em, r.is_root, r.parent, name);
            for (uint32_t j = r.begin; j < r.end; ++j) {
                const uint32_t src = parts.node[idx[j]];
                em.copy_node(in, src, static_cast<int32_t>(g), in.world[src]);
            }
            continue;
        }
        glm::dvec3 cmin(inf), cmax(-inf);
        for (uint32_t j = r.begin; j < r.end; ++j) {
            cmin = glm::min(cmin, parts.centre[idx[j]]);
            cmax = glm::max(cmax, parts.centre[idx[j]]);
        }
        // Binned SAH: for each axis with extent, bin the centres, sweep the bins from both
        // ends and take the split minimising area(L)·n(L) + area(R)·n(R).
        int best_axis = -1;
        uint32_t best_split = 0;  // bins [0, best_split] go left
        double best_cost = inf;
        for (int a = 0; a < 3; ++a) {
            const double ext = cmax[a] - cmin[a];
            if (!(ext > 0.0)) continue;
            const double scale = nb / ext;
            for (Bin& b : bins) b = {glm::dvec3(inf), glm::dvec3(-inf), 0};
            for (uint32_t j = r.begin; j < r.end; ++j) {
                const uint32_t p = idx[j];
                const auto bi = std::min(nb - 1, static_cast<uint32_t>((parts.centre[p][a] - cmin[a]) * scale));
                Bin& b = bins[bi];
                b.mn = glm::min(b.mn, parts.bmin[p]);
                b.mx = glm::max(b.mx, parts.bmax[p]);
                ++b.count;
            }
            glm::dvec3 mn(inf), mx(-inf);
            uint32_t cnt = 0;
            for (uint32_t b = nb; b-- > 1;) {
                mn = glm::min(mn, bins[b].mn);
                mx = glm::max(mx, bins[b].mx);
                cnt += bins[b].count;
                right_area[b] = cnt ? half_area(mn, mx) : 0.0;
                right_count[b] = cnt;
            }
            mn = glm::dvec3(inf);
            mx = glm::dvec3(-inf);
            cnt = 0;
            for (uint32_t b = 0; b + 1 < nb; ++b) {
                mn = glm::min(mn, bins[b].mn);
                mx = glm::max(mx, bins[b].mx);
                cnt += bins[b].count;
                if (cnt == 0 || right_count[b + 1] == 0) continue;
                const double cost = half_area(mn, mx) * cnt + right_area[b + 1] * right_count[b + 1];
                if (cost < best_cost) {
                    best_cost = cost;
                    best_axis = a;
                    best_split = b;
                }
            }
        }
        uint32_t mid = r.begin + count / 2;
        if (best_axis >= 0) {
            const int a = best_axis;
            const double scale = nb / (cmax[a] - cmin[a]);
            const double lo = cmin[a];
            auto* m = std::partition(idx.data() + r.begin, idx.data() + r.end, [&](uint32_t p) {
                return std::min(nb - 1, static_cast<uint32_t>((parts.centre[p][a] - lo) * scale)) <= best_split;
            });
            mid = static_cast<uint32_t>(m - idx.data());
            if (mid == r.begin || mid == r.end) mid = r.begin + count / 2;  // cannot happen; be safe
        }
        // Coincident centres: an even split by index keeps the leaf size and terminates.
        const uint32_t g = root_id_or_group(em, r.is_root, r.parent, name);
        stack.push_back({mid, r.end, static_cast<int32_t>(g), false});
        stack.push_back({r.begin, mid, static_cast<int32_t>(g), false});
    }
    em.finish();
}

}  // namespace cad2sg::detail
