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
    /// Nodes whose world matrix or bounds were recomputed before this frame (a moving scene:
    /// the moved subtrees plus their ancestors; 0 on a static scene).
    uint64_t nodes_updated = 0;
    std::vector<uint64_t> culled;  ///< subtrees culled, per stage (the pipeline's order)
    uint64_t parts_drawn = 0;
    uint64_t triangles = 0;
    uint64_t draw_calls = 0;
    /// Pixels differing from the no-culling reference, tie pixels not counted; -1 = not compared.
    int64_t diff_pixels = -1;
    /// Reference pixels at exact depth ties (colour set by the draw order alone; see
    /// count_differing_pixels_except_ties); -1 = not compared.
    int64_t tie_pixels = -1;

    // Occlusion culling (issue 12 section 5; thesis Tables 5.5, 6.2).
    uint64_t queries = 0;           ///< occlusion tests issued (hardware queries or software tests)
    uint64_t queries_visible = 0;   ///< ... that answered visible
    uint64_t queries_occluded = 0;  ///< ... that answered occluded
    uint64_t free_visible = 0;      ///< boxes crossing the near plane: visible without a test
    std::vector<uint64_t> saved;    ///< tests avoided, per avoidance stage (the runner's order)
    uint64_t batches = 0;           ///< query batches (odt: stage-2 rounds + brute-force batches)
    int64_t max_tests = -1;         ///< odt's max_tests used this frame; -1 = not applicable
    double query_wait_ms = 0.0;     ///< CPU time blocked on test results
    double oracle_ms = 0.0;         ///< the oracle's id pass (timed apart, not in wall_ms)
    /// CPU time blocked in a glFinish inside the frame (auto's cost measurement; in wall_ms,
    /// not in cull_ms).
    double finish_ms = 0.0;
    int64_t parts_wasted = -1;      ///< drawn parts the oracle calls invisible; -1 = not compared
    int64_t parts_missed = -1;      ///< parts the oracle calls visible that were not drawn

    // Passes run (issue 15 "Pay only for what the scene needs"): a pass the scene does not
    // need is not run and shows here as a zero.
    /// GL query objects begun this frame (SceneRenderer::queries_issued at the frame's end):
    /// 0 when no occlusion stage ran, e.g. plain vfc or `auto` on its vfc side.
    uint64_t gl_queries = 0;
    /// 1 when the deferred transparent pass drew (a transparent part was kept), else 0.
    uint32_t transparent_passes = 0;
    /// 1 when the animation update ran before this frame (a moving scene), else 0.
    uint32_t update_passes = 0;
    /// `--cull auto` (auto_cull.cpp): the side this frame ran, -1 = not auto, 0 = the plain
    /// traversal (vfc), 1 = the occlusion traversal (odt or f2b), 2 = two-phase Hi-Z, 3 = CHC++.
    int32_t auto_side = -1;
    bool auto_probe = false;  ///< the side ran as a probe (another side is the current choice)
    /// auto's estimate of (best other side's cost) / (current side's cost) after this frame;
    /// -1 = not auto or not yet measured.
    double auto_ratio = -1.0;
    /// auto's occlusion-potential gate on a plain frame (OcclusionPotential::share, auto_cull.h):
    /// the share of the frustum's parts that nearer parts' boxes could hide; -1 = not computed.
    double auto_occludable = -1.0;
    double auto_gate_ms = 0.0;  ///< CPU time of that estimate (in cull_ms)
};

struct Summary {
    double mean = 0.0, stddev = 0.0, min = 0.0, max = 0.0;
    double median = 0.0, p5 = 0.0, p95 = 0.0;  ///< nearest-rank percentiles
    size_t count = 0;
};
/// Mean, population standard deviation, min, max, median, p5 and p95 of `v` (all 0 when empty).
[[nodiscard]] Summary summarize(const std::vector<double>& v);

}  // namespace cad2sg::render
