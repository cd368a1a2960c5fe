// Triangle strips: a triangle list as one TRIANGLE_STRIP (glTF mode 5), the strips joined by
// degenerate triangles (glTF has no primitive restart).
//
// Greedy strip growth, as SGI's tomesh and its successors do it, with two additions that
// matter on CAD tessellations (Delaunay triangulations of face patches, whose quad rows have
// their diagonals both ways):
// * swaps: where the strip's natural next triangle (across the edge of its last two
//   vertices) is gone but the one across the other edge of the newest vertex is free, one
//   repeated vertex turns the strip (1 index instead of a new strip's 5 or 6);
// * growth both ways: a strip grown forward from its start triangle is reversed and grown
//   on (a reversal keeps the winding when the strip has an even number of indices, else it
//   starts at an odd position, which flips every triangle back).
// Each start triangle is tried in its three rotations and the one with the most triangles
// per index kept. Starts: a free neighbour of the last strip with the fewest free
// neighbours (strips follow each other, the leftovers are taken before they are isolated),
// else the next triangle in order of fewest neighbours.
// Orientation: strip position k draws (s[k], s[k+1], s[k+2]) for even k and
// (s[k+1], s[k], s[k+2]) for odd k, so every triangle keeps its winding.
#include <algorithm>
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "cad2sg/converters/mesh_ops.h"

namespace cad2sg {
namespace {

class Stripifier {
public:
    Stripifier(std::span<const uint32_t> list, uint32_t vertex_count) : tri_(list) {
        const auto nt = static_cast<uint32_t>(list.size() / 3);
        mark_.assign(nt, kFree);
        // Directed edges a -> b of each triangle, grouped by a (CSR): (b, triangle).
        start_.assign(size_t(vertex_count) + 1, 0);
        for (uint32_t t = 0; t < nt; ++t) {
            const uint32_t a = list[3 * t], b = list[3 * t + 1], c = list[3 * t + 2];
            if (a == b || b == c || a == c || a >= vertex_count || b >= vertex_count ||
                c >= vertex_count) {
                mark_[t] = kDone;  // draws nothing (or is invalid): left out
                ++dropped_;
                continue;
            }
            ++start_[a + 1];
            ++start_[b + 1];
            ++start_[c + 1];
        }
        for (size_t v = 1; v < start_.size(); ++v) start_[v] += start_[v - 1];
        edges_.resize(start_.back());
        std::vector<uint32_t> fill(start_.begin(), start_.end() - 1);
        for (uint32_t t = 0; t < nt; ++t) {
            if (mark_[t] == kDone) continue;
            const uint32_t* v = &list[3 * t];
            for (int k = 0; k < 3; ++k) edges_[fill[v[k]]++] = {v[(k + 1) % 3], t};
        }
        // Sorted by end vertex: a lookup is a binary search, so the hub of a big fan (an
        // OBJ polygon of 100k corners) costs log(degree), not degree, per step.
        for (size_t v = 0; v + 1 < start_.size(); ++v)
            if (start_[v + 1] - start_[v] > 1)
                std::sort(edges_.begin() + start_[v], edges_.begin() + start_[v + 1],
                          [](const Edge& x, const Edge& y) {
                              return x.to < y.to || (x.to == y.to && x.tri < y.tri);
                          });
    }

    StripResult run() {
        StripResult r;
        r.dropped_degenerate = dropped_;
        const auto nt = static_cast<uint32_t>(mark_.size());
        // Static order: fewest free neighbours first (counting sort on 0..3).
        std::vector<uint32_t> order;
        order.reserve(nt);
        {
            std::array<std::vector<uint32_t>, 4> bucket;
            for (uint32_t t = 0; t < nt; ++t)
                if (mark_[t] == kFree) bucket[size_t(free_neighbours(t))].push_back(t);
            for (auto& b : bucket) order.insert(order.end(), b.begin(), b.end());
        }
        size_t next = 0;
        std::vector<uint32_t> strip, best, taken, best_taken, near;
        uint32_t trial = 0;
        while (true) {
            uint32_t t0 = kFree;
            int fewest = 4;
            for (uint32_t t : near) {
                if (mark_[t] != kDone) {
                    const int n = free_neighbours(t);
                    if (n < fewest) fewest = n, t0 = t;
                }
            }
            if (t0 == kFree) {
                while (next < order.size() && mark_[order[next]] == kDone) ++next;
                if (next == order.size()) break;
                t0 = order[next];
            }
            bool best_odd = false;
            double best_score = -1.0;
            for (int rot = 0; rot < kRotations; ++rot) {
                ++trial;  // marks of this trial: mark_ == trial
                bool odd = false;
                grow(t0, rot, trial, strip, taken, odd);
                const double score = double(taken.size()) / double(strip.size());
                if (score > best_score) {
                    best_score = score;
                    best.swap(strip);
                    best_taken.swap(taken);
                    best_odd = odd;
                }
            }
            for (uint32_t t : best_taken) mark_[t] = kDone;
            append(r.indices, best, best_odd);
            ++r.strips;
            r.triangles += best_taken.size();
            near.clear();
            for (uint32_t t : best_taken) {
                const uint32_t* v = &tri_[3 * size_t(t)];
                for (int k = 0; k < 3; ++k)
                    for_each_with_edge(v[(k + 1) % 3], v[k], [&](uint32_t s) {
                        if (mark_[s] != kDone) near.push_back(s);
                        return false;
                    });
            }
        }
        return r;
    }

private:
    static constexpr uint32_t kFree = 0xFFFFFFFFu;
    static constexpr int kRotations = 3;  // 1.58 -> 1.42 indices per triangle on as1_motor
    static constexpr uint32_t kDone = 0xFFFFFFFEu;
    struct Edge {
        uint32_t to, tri;
    };

    /// Calls f(t) for the triangles holding the directed edge a -> b until f returns true.
    template <class F>
    bool for_each_with_edge(uint32_t a, uint32_t b, F&& f) const {
        const auto end = edges_.begin() + start_[a + 1];
        auto e = std::lower_bound(edges_.begin() + start_[a], end, b,
                                  [](const Edge& x, uint32_t to) { return x.to < to; });
        for (; e != end && e->to == b; ++e)
            if (f(e->tri)) return true;
        return false;
    }
    /// A triangle holding a -> b that is neither done nor taken by trial `trial`.
    uint32_t free_with_edge(uint32_t a, uint32_t b, uint32_t trial) const {
        uint32_t found = kFree;
        for_each_with_edge(a, b, [&](uint32_t t) {
            if (mark_[t] == kDone || mark_[t] == trial) return false;
            found = t;
            return true;
        });
        return found;
    }
    /// The free triangle a strip position draws from its last two indices (u, v): it holds
    /// u -> v at an even position, v -> u at an odd one.
    uint32_t free_at(uint32_t u, uint32_t v, bool even, uint32_t trial) const {
        return even ? free_with_edge(u, v, trial) : free_with_edge(v, u, trial);
    }
    int free_neighbours(uint32_t t) const {
        const uint32_t* v = &tri_[3 * size_t(t)];
        int n = 0;
        for (int k = 0; k < 3; ++k) n += free_with_edge(v[(k + 1) % 3], v[k], kDone) != kFree;
        return n;
    }
    /// The corner of triangle t that is not on its edge a -> b.
    uint32_t third(uint32_t t, uint32_t a, uint32_t b) const {
        const uint32_t* v = &tri_[3 * size_t(t)];
        for (int k = 0; k < 3; ++k)
            if (v[k] == a && v[(k + 1) % 3] == b) return v[(k + 2) % 3];
        return v[0];  // unreachable: t holds a -> b
    }

    /// Grows the strip from t0 (rotated by `rot`) forward, then from its start backward.
    /// `odd`: the strip must start at an odd position.
    void grow(uint32_t t0, int rot, uint32_t trial, std::vector<uint32_t>& s,
              std::vector<uint32_t>& taken, bool& odd) {
        const uint32_t* v = &tri_[3 * size_t(t0)];
        s.assign({v[rot], v[(rot + 1) % 3], v[(rot + 2) % 3]});
        taken.assign(1, t0);
        mark_[t0] = trial;
        odd = false;
        extend(s, taken, trial, false);
        // Reversed, position k becomes n-3-k: the same parity (windings kept) iff n is even;
        // an odd n starts at an odd position instead, which may cost a pad index when joined,
        // so the reversal is kept only if the strip grows at its old start.
        const size_t before = taken.size();
        std::reverse(s.begin(), s.end());
        const bool reversed_odd = s.size() % 2 == 1;
        extend(s, taken, trial, reversed_odd);
        if (taken.size() > before)
            odd = reversed_odd;
        else
            std::reverse(s.begin(), s.end());
    }

    /// Extends s at its end; positions are counted from an odd start when `odd`.
    void extend(std::vector<uint32_t>& s, std::vector<uint32_t>& taken, uint32_t trial, bool odd) {
        const size_t shift = odd ? 1 : 0;
        while (true) {
            const size_t k = s.size() - 2 + shift;  // position of the next triangle
            const uint32_t p = s[s.size() - 2], q = s.back();
            const bool even = k % 2 == 0;
            const uint32_t t = free_at(p, q, even, trial);
            if (t == kFree) return;
            const uint32_t x = even ? third(t, p, q) : third(t, q, p);
            mark_[t] = trial;
            taken.push_back(t);
            // Next position k+1 with (q, x); if nothing is there but something is across
            // (p, x) at position k+2 (the same parity as k), swap: emit p, x.
            if (free_at(q, x, !even, trial) == kFree && free_at(p, x, even, trial) != kFree)
                s.push_back(p);
            s.push_back(x);
        }
    }

    /// Appends strip s (starting at an odd position if `odd`) to out, joined by degenerate
    /// triangles: the last index and s's first repeated, and one more for the parity.
    static void append(std::vector<uint32_t>& out, const std::vector<uint32_t>& s, bool odd) {
        if (!out.empty()) {
            out.push_back(out.back());
            out.push_back(s.front());
        }
        if ((out.size() % 2 == 1) != odd) out.push_back(s.front());
        out.insert(out.end(), s.begin(), s.end());
    }

    std::span<const uint32_t> tri_;
    std::vector<uint32_t> mark_;  ///< kFree, kDone, or the trial that took it
    std::vector<uint32_t> start_;
    std::vector<Edge> edges_;
    size_t dropped_ = 0;
};

}  // namespace

StripResult triangle_strip(std::span<const uint32_t> list, uint32_t vertex_count) {
    if (list.size() < 3) return {};
    return Stripifier(list.first(list.size() - list.size() % 3), vertex_count).run();
}

}  // namespace cad2sg
