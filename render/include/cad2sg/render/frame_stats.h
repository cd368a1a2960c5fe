#pragma once
/// Per-frame statistics of a rendered or culled frame, and their summaries.
#include <cstdint>
#include <string>
#include <vector>

namespace cad2sg::render {

struct FrameStats {
    int frame = 0;
    double wall_ms = 0.0;     ///< whole frame, clear to glFinish (wall clock)
    double cull_ms = 0.0;     ///< CPU time in traversal + culling
    double draw_ms = 0.0;     ///< CPU time issuing the draws (before glFinish)
    uint64_t nodes_visited = 0;
    std::vector<uint64_t> culled;  ///< subtrees culled, per stage (the pipeline's order)
    uint64_t parts_drawn = 0;
    uint64_t triangles = 0;
    uint64_t draw_calls = 0;
    int64_t diff_pixels = -1;  ///< pixels differing from the no-culling reference; -1 = not compared
};

struct Summary {
    double mean = 0.0, stddev = 0.0, min = 0.0, max = 0.0;
    size_t count = 0;
};
/// Mean, population standard deviation, min and max of `v` (all 0 when empty).
[[nodiscard]] Summary summarize(const std::vector<double>& v);

}  // namespace cad2sg::render
