// Benchmark (not a test): time to build each structure of cad2sg::restructure on synthetic
// CAD-like scenes of the thesis's part counts (Table 6.3: 306, 530, 13,270, 30,385 parts;
// 1,900 for the City) and 100,000 to show the growth. Prints one table: ms per structure
// and part count (the best of R runs: other processes share the machine), node count,
// depth and inner-volume ratio, and the growth exponent b of t ~ n^b between sizes
// (n log n gives b slightly above 1).
//
// By default the process keeps freed memory (mallopt: no mmap for big blocks, no trim), as a
// long-running converter would after its first scene; on this project's sandboxed 2-core
// machines a first-touch page fault costs tens of microseconds and otherwise dominates
// every figure. --cold keeps glibc's defaults and measures that too.
//
//   restructure_bench [--reps R] [--max-parts N] [--markdown] [--cold]
#include <fmt/format.h>
#include <malloc.h>
#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "cad2sg/converters/restructure.h"
#include "cad2sg/graph/scene.h"

namespace {

using namespace cad2sg;

Mesh small_box(glm::vec3 size) {
    Mesh m;
    const glm::vec3 h = 0.5f * size;
    for (int i = 0; i < 8; ++i)
        m.positions.emplace_back((i & 1) ? h.x : -h.x, (i & 2) ? h.y : -h.y, (i & 4) ? h.z : -h.z);
    m.indices = {0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4,
                 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4, 6, 1, 3, 5, 3, 7, 5};
    m.compute_bounds();
    m.ensure_primitive();
    return m;
}

/// A machine-like assembly: a chassis box with sub-assemblies (3 levels of transforms)
/// whose parts cluster around their sub-assembly's centre, many small parts (bolts,
/// spindles) instancing ~300 shared meshes, a few large ones; about 3 nodes per part like
/// the Cotton Picker (13,270 parts, 40,724 nodes).
Scene machine_scene(uint32_t parts, uint32_t seed = 1) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::normal_distribution<double> g(0.0, 1.0);
    SceneBuilder b("machine");
    const uint32_t meshes = std::min<uint32_t>(300, parts);
    for (uint32_t m = 0; m < meshes; ++m) {
        const float s = m % 50 == 0 ? 2.0f : 0.02f + 0.2f * static_cast<float>(u(rng));
        b.add_mesh(small_box(glm::vec3(s, s * 0.7f, s * 1.3f)));
    }
    const double extent = 10.0 * std::cbrt(parts / 1000.0 + 1.0);
    uint32_t made = 0, asm_id = 0;
    while (made < parts) {
        const glm::dvec3 c(u(rng) * extent, u(rng) * extent * 0.6, u(rng) * extent * 0.4);
        glm::dmat4 l = glm::translate(glm::dmat4(1.0), c);
        l = glm::rotate(l, u(rng) * 6.28, glm::dvec3(0, 0, 1));
        const uint32_t a = b.add_node(0, NodeKind::Transform, fmt::format("asm{}", asm_id++), l);
        const uint32_t subs = 2 + static_cast<uint32_t>(u(rng) * 6);
        const double spread = 0.3 + u(rng) * 1.5;
        for (uint32_t s = 0; s < subs && made < parts; ++s) {
            const glm::dmat4 sl = glm::translate(glm::dmat4(1.0), spread * glm::dvec3(g(rng), g(rng), g(rng)));
            const uint32_t sa = b.add_node(a, NodeKind::Transform, "sub", sl);
            const uint32_t count = 1 + static_cast<uint32_t>(u(rng) * 12);
            for (uint32_t p = 0; p < count && made < parts; ++p, ++made) {
                glm::dmat4 pl = glm::translate(glm::dmat4(1.0), 0.3 * spread * glm::dvec3(g(rng), g(rng), g(rng)));
                pl = glm::rotate(pl, u(rng) * 3.0, glm::dvec3(1, 0, 0));
                const auto mesh = static_cast<int32_t>(rng() % meshes);
                b.add_node(sa, NodeKind::Geometry, fmt::format("part{}", made), pl, mesh,
                           fmt::format("0:1:{}/{}", asm_id, made));
            }
        }
    }
    return b.build("machine.synthetic");
}

struct Cell {
    double ms = 0;
    RestructureReport rep;
};

}  // namespace

int main(int argc, char** argv) {
    int reps = 7;
    uint32_t max_parts = 100000;
    bool markdown = false;
    bool cold = false;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--reps") && i + 1 < argc) reps = std::max(1, std::atoi(argv[++i]));
        else if (!std::strcmp(argv[i], "--max-parts") && i + 1 < argc) max_parts = static_cast<uint32_t>(std::atoi(argv[++i]));
        else if (!std::strcmp(argv[i], "--markdown")) markdown = true;
        else if (!std::strcmp(argv[i], "--cold")) cold = true;
        else {
            fmt::print(stderr, "usage: restructure_bench [--reps R] [--max-parts N] [--markdown] [--cold]\n");
            return 64;
        }
    }
    if (!cold) {
        mallopt(M_MMAP_THRESHOLD, 1 << 30);
        mallopt(M_TRIM_THRESHOLD, 1 << 30);
        mallopt(M_TOP_PAD, 256 << 20);
    }
    const std::vector<uint32_t> sizes_all = {306, 530, 1900, 13270, 30385, 100000};
    std::vector<uint32_t> sizes;
    for (uint32_t s : sizes_all)
        if (s <= max_parts) sizes.push_back(s);
    const std::vector<std::string> specs = {"original", "flat", "depth:2", "depth:4", "octree:4",
                                            "octree:8", "octree", "bvh"};

    std::vector<std::vector<Cell>> table(specs.size(), std::vector<Cell>(sizes.size()));
    std::vector<size_t> in_nodes(sizes.size());
    for (size_t si = 0; si < sizes.size(); ++si) {
        const Scene in = machine_scene(sizes[si]);
        in_nodes[si] = in.node_count();
        for (size_t k = 0; k < specs.size(); ++k) {
            const Structure st = parse_structure(specs[k]);
            double best = 1e300;
            RestructureReport rep;
            for (int r = 0; r < reps; ++r) {
                const Scene out = restructure(in, st, &rep);
                best = std::min(best, rep.build_seconds);
            }
            table[k][si] = {best * 1e3, rep};
        }
    }

    const char* sep = markdown ? " | " : "  ";
    auto row = [&](const std::vector<std::string>& cols) {
        std::string line = markdown ? "| " : "";
        for (size_t i = 0; i < cols.size(); ++i) line += fmt::format("{:>12}{}", cols[i], i + 1 < cols.size() ? sep : "");
        fmt::print("{}{}\n", line, markdown ? " |" : "");
    };
    std::vector<std::string> head = {"structure"};
    for (size_t si = 0; si < sizes.size(); ++si) head.push_back(fmt::format("{} parts", sizes[si]));
    head.push_back("exponent");
    fmt::print("Build time, ms (best of {} runs, {} heap; input nodes:", reps, cold ? "cold" : "warm");
    for (size_t n : in_nodes) fmt::print(" {}", n);
    fmt::print(")\n\n");
    row(head);
    if (markdown) {
        std::vector<std::string> dash(head.size(), "---:");
        dash[0] = ":---";
        row(dash);
    }
    for (size_t k = 0; k < specs.size(); ++k) {
        std::vector<std::string> cols = {specs[k]};
        for (size_t si = 0; si < sizes.size(); ++si) cols.push_back(fmt::format("{:.2f}", table[k][si].ms));
        // Least-squares slope of log t over log n from 1,900 parts up (small sizes are
        // dominated by fixed costs).
        double sx = 0, sy = 0, sxx = 0, sxy = 0;
        int m = 0;
        for (size_t si = 0; si < sizes.size(); ++si) {
            if (sizes[si] < 1900) continue;
            const double x = std::log(sizes[si]), y = std::log(std::max(table[k][si].ms, 1e-6));
            sx += x, sy += y, sxx += x * x, sxy += x * y, ++m;
        }
        cols.push_back(m >= 2 ? fmt::format("{:.2f}", (m * sxy - sx * sy) / (m * sxx - sx * sx)) : "-");
        row(cols);
    }
    fmt::print("\nNodes / depth / inner-volume ratio (sum of inner boxes over the root box)\n\n");
    head.pop_back();
    row(head);
    if (markdown) {
        std::vector<std::string> dash(head.size(), "---:");
        dash[0] = ":---";
        row(dash);
    }
    for (size_t k = 0; k < specs.size(); ++k) {
        std::vector<std::string> cols = {specs[k]};
        for (size_t si = 0; si < sizes.size(); ++si) {
            const auto& r = table[k][si].rep;
            cols.push_back(fmt::format("{}/{}/{:.2f}", r.nodes, r.depth, r.inner_volume_ratio));
        }
        row(cols);
    }
    return 0;
}
