#pragma once
/// The exact-visibility oracle (issue 12 section 2): which parts show at least one pixel in a
/// frame. An id pass draws the candidate parts' opaque primitives with the depth test into an
/// R32UI target of its own, each writing its node id + 1, and reads the ids back. Parts with
/// a transparent primitive are then drawn under a query against that depth (they never
/// occlude and are drawn last, so this is exact for them too). Ties: two parts at exactly equal
/// depth in a pixel go to the one drawn first in the renderer's order, as in the image.
///
/// It is the lower bound of every culling method's frame (`--cull oracle`: draw only that set)
/// and the reference that says which parts a method drew in vain (wasted) or missed.
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <vector>

#include "cad2sg/render/cull.h"

namespace cad2sg::render {

class SceneRenderer;
class Frame;

class VisibilityOracle {
  public:
    /// A current GL context is required; `r` must outlive the oracle.
    VisibilityOracle(SceneRenderer& r, int width, int height);
    ~VisibilityOracle();
    VisibilityOracle(const VisibilityOracle&) = delete;
    VisibilityOracle& operator=(const VisibilityOracle&) = delete;

    /// Appends to `visible` the parts of `candidates` (Geometry node ids) that show in `f`,
    /// in the order of `candidates`. Restores the bound framebuffer and the viewport.
    /// Waits for the GL (reads the id image back).
    void compute(const FrameContext& f, std::span<const uint32_t> candidates,
                 std::vector<uint32_t>& visible);

    /// The box bound (`--cull oracle:box`): appends the parts of `candidates` whose query box
    /// (Frame::query_box, the inflated box every query-based method tests) and the query
    /// boxes of all its ancestors show a sample in front of the frame's FINAL opaque depth
    /// (a box that holds the eye or crosses the near plane passes, Frame::needs_no_test).
    /// A hierarchical walk that tests these boxes against the depth of the parts drawn so far
    /// (a subset of the final depth) finds each of them visible too, so no such method draws
    /// fewer parts; the gap between this set and compute()'s is what boxes cost. Hi-Z's
    /// octant refinement tests pieces of boxes and can go below it. Waits for the GL.
    void compute_box_bound(Frame& fr, std::span<const uint32_t> candidates,
                           std::vector<uint32_t>& visible);

  private:
    static constexpr uint32_t kNoTicket = ~0u;
    /// Draws `candidates`' ids and depth into the oracle's target, runs `while_bound` with that
    /// target bound (the queries and read-backs of compute / compute_box_bound), then restores
    /// the bound framebuffers and the viewport.
    void id_pass(const FrameContext& f, std::span<const uint32_t> candidates,
                 const std::function<void()>& while_bound);
    void new_stamp();

    SceneRenderer& renderer_;
    int width_, height_;
    uint32_t fbo_ = 0, ids_ = 0, depth_ = 0;
    std::vector<uint32_t> pixels_;
    std::vector<uint32_t> seen_stamp_;
    std::vector<uint32_t> queried_, tickets_;
    uint32_t stamp_ = 0;
};

}  // namespace cad2sg::render
