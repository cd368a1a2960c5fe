#pragma once
/// The query-avoidance stages of thesis chapter 5 for the frame runner (frame_runner.h):
/// `om` (OccupancyMap), `sdb` (SoftwareDepthBuffer), `tc` and `tc:aggressive`
/// (TemporalCoherence). Each answers from CPU state before an occlusion test is spent; the
/// runner counts what each saved (FrameStats::saved, Table 5.5). `--cull` knows them as
/// om, sdb[:CELL], tc[:aggressive] (registered in cpu_avoidance.cpp).
#include <memory>

#include "cad2sg/render/frame_runner.h"

namespace cad2sg::render {

/// `om`: a node whose screen box touches a tile no drawn part has touched this frame is
/// visible without a test (thesis 5.2; occupancy_map.h argues why that is conservative).
/// Its map is set by the after-draw hook from every opaque part drawn.
[[nodiscard]] std::unique_ptr<QueryAvoidance> make_occupancy_map_avoidance();
/// `sdb[:CELL]`: a node whose box lies behind boxes that tests found occluded this frame is
/// occluded without a test (thesis 5.3; software_depth_buffer.h). CELL = cell edge in pixels
/// (default 8). Fed only by occlusion tests' "occluded" answers, never by guesses.
[[nodiscard]] std::unique_ptr<QueryAvoidance> make_software_depth_buffer_avoidance(int cell_size = 8);
/// `tc` / `tc:aggressive` (thesis 5.4; temporal_coherence.h): visible nodes skip their test for
/// 2-4 frames; aggressive: occluded nodes stay occluded 2 frames while their screen box lies
/// over tiles that drawn parts have occupied (its own occupancy map, as the thesis's pre-test).
[[nodiscard]] std::unique_ptr<QueryAvoidance> make_temporal_coherence_avoidance(bool aggressive);

}  // namespace cad2sg::render
