// Two-phase Hi-Z culling (hierarchical z-buffer, Greene, Kass, Miller 1993; the two-phase
// GPU-driven form of Haar and Aaltonen, "GPU-Driven Rendering Pipelines", SIGGRAPH 2015), on
// the frame runner (issue 12 section 2, "beyond the thesis").
//
//  Phase 1 draws the parts visible in the last frame that pass the immediate stages (a walk
//          that enters only last frame's visible subtrees).
//  Pyramid: a farthest-depth pyramid of the depth drawn so far. `hiz:gpu`: a compute shader
//          reduces the depth texture in place (GpuDepthPyramid, hiz_gpu.h); `hiz:readback`: the
//          depth buffer is read back (SceneRenderer::read_depth) and reduced on the CPU
//          (DepthPyramid). Plain `hiz` takes the compute shader on a GPU and the read-back on a
//          software GL: on llvmpipe the "GPU" is these CPU cores and the shader's texel fetches
//          cost more than the read-back plus a C++ loop (docs/benchmarks-occlusion.md).
//  Phase 2 tests the rest against the pyramid (hiz_box_hidden: the box, then its octants,
//          against the farthest depth over their screen rectangles): a node behind it is
//          skipped with its subtree; a visible part not drawn yet is drawn and joins next
//          frame's set. After every max(24, phase-1 parts / 3) parts drawn in phase 2 the
//          pyramid is rebuilt (cold start, camera jumps; `hiz:readback`: after max(4, n / 3),
//          then twice as many each time, kRebuildFirst); `hiz:readback` rebuilds it
//          incrementally: only the screen rectangle those parts cover is read back and reduced
//          (DepthPyramid::update; the same levels as a full build; on picker orbit the rectangle
//          is a fifth of the screen on average). `hiz:readback` walks the hierarchy
//          front to back (a priority queue on the nearest box distance, thesis 4.5) with one CPU
//          test per node; `hiz:gpu` walks the same order but tests the nearest nodes of the
//          queue in batches, one compute dispatch each, re-testing waiting parts after rebuilds.
// Conservative: the pyramid holds only depth drawn this frame (a prefix of the final image's
// depth, which only gets nearer), the box's (and each octant's) nearest depth is exact at a
// corner (the projection is monotonic in view depth), boxes are inflated like query boxes
// (inflate_query_box) and compared with a margin (DepthConvention::kMargin); boxes crossing the
// near plane or holding the eye are visible without a test. So the image equals --cull none.
// Phase-1 parts are re-tested: a drawn part always passes a pyramid holding its own depth, so
// without a re-test a part that became hidden would stay in the set until it left the frustum.
// The interval grows with the part's visible history, as in chc.cpp (CHC++'s re-query of
// visible nodes, Mattausch et al. 2008, 4.4): after k visible tests in a row a part skips
// min(k, kRetestInterval) - 1 frames, so a part that just became visible is tested again on the
// next frame. Measured (800x600, one run each, shared machine): parts drawn per frame picker
// orbit 270 -> 155 (odt 68.5), bigcity walk 201 -> 117 (whole-box tests, interval up to 3-5).
// With the octant tests, picker orbit (4 interleaved runs, load 3.7-4.8): intervals up to 3-5
// (TemporalCoherence::skip_frames, spread) and rebuilds after max(32, n / 2) drew 70-72 parts,
// up to 3 frames 63-64, up to 3 with rebuilds after max(24, n / 3) 58.7-61 (kept; odt 68.6),
// up to 2 with rebuilds after max(16, n / 4) 56-58 but more frame time (more read-backs);
// bigcity walk 115 -> 108 parts.
// Every depth comparison goes through DepthConvention, taken from SceneRenderer::depth_reversed().
// The kept state is a hint only (no world data cached): moving scenes need nothing from here.
#include <algorithm>
#include <chrono>

#include <fmt/format.h>

#include "cad2sg/graph/errors.h"
#include "cad2sg/render/chc.h"
#include "cad2sg/render/frame_runner.h"
#include "cad2sg/render/hiz_gpu.h"
#include "cad2sg/render/renderer.h"
#include "cad2sg/render/temporal_coherence.h"
#include "front_to_back.h"
#include "occlusion_techniques.h"

namespace cad2sg::render {

namespace {

/// Reduces texels [tx0, tx1) x [ty0, ty1) of a level (lw wide) from the level below (pw x ph):
/// texel (x, y) = the farthest of (2x .. min(2x + 1, pw - 1), 2y .. min(2y + 1, ph - 1)), in
/// DepthConvention::farther's exact expression (bit-identical to it and to the GPU reduction).
/// The convention is a template argument and the last odd column is peeled, so the inner loop
/// has no branch and no clamp (the compiler vectorizes it). With the copy and the per-level
/// reallocations gone, an 800x600 build went from 0.16-0.20 to 0.09-0.10 ms (best of 200, a
/// CPU loop alone) and, inside picker frames (glFinish between the pieces), from 1.12 to
/// 0.13-0.22 ms of reduction per frame (docs/benchmarks-occlusion.md).
template <bool Reversed>
void reduce_rect(const float* below, int pw, int ph, float* level, int lw, int tx0, int ty0, int tx1, int ty1) {
    auto far2 = [](float a, float b) { return Reversed ? (a < b ? a : b) : (a > b ? a : b); };
    const int full = std::min(tx1, pw / 2);  // texels with two columns below
    for (int y = ty0; y < ty1; ++y) {
        const float* r0 = below + size_t(2 * y) * size_t(pw);
        const float* r1 = below + size_t(std::min(2 * y + 1, ph - 1)) * size_t(pw);
        float* out = level + size_t(y) * size_t(lw);
        for (int x = tx0; x < full; ++x)
            out[x] = far2(far2(r0[2 * x], r0[2 * x + 1]), far2(r1[2 * x], r1[2 * x + 1]));
        for (int x = std::max(tx0, full); x < tx1; ++x) {  // the last column of an odd level
            const int c = std::min(2 * x + 1, pw - 1);
            out[x] = far2(far2(r0[2 * x], r0[c]), far2(r1[2 * x], r1[c]));
        }
    }
}

}  // namespace

std::span<float> DepthPyramid::begin_build(int w, int h, DepthConvention dc) {
    dc_ = dc;
    w = std::max(0, w);
    h = std::max(0, h);
    if (level_w_.empty() || level_w_[0] != w || level_h_[0] != h) {
        level_w_.clear();
        level_h_.clear();
        level_off_.clear();
        size_t total = 0;
        if (w > 0 && h > 0) {
            int lw = w, lh = h;
            for (;;) {
                level_w_.push_back(lw);
                level_h_.push_back(lh);
                level_off_.push_back(total);
                total += size_t(lw) * size_t(lh);
                if (lw == 1 && lh == 1) break;
                lw = (lw + 1) / 2;
                lh = (lh + 1) / 2;
            }
        }
        data_.assign(total, dc.farthest());
    }
    return {data_.data(), size_t(w) * size_t(h)};
}

void DepthPyramid::reduce() {
    if (level_w_.empty()) return;
    update_levels(0, 0, level_w_[0], level_h_[0]);
}

void DepthPyramid::update_levels(int x0, int y0, int x1, int y1) {
    for (size_t l = 1; l < level_w_.size(); ++l) {
        // The texels of level l over the changed texels [x0, x1) x [y0, y1) of level l - 1.
        x0 >>= 1;
        y0 >>= 1;
        x1 = ((x1 - 1) >> 1) + 1;
        y1 = ((y1 - 1) >> 1) + 1;
        const float* below = &data_[level_off_[l - 1]];
        float* level = &data_[level_off_[l]];
        if (dc_.reversed)
            reduce_rect<true>(below, level_w_[l - 1], level_h_[l - 1], level, level_w_[l], x0, y0, x1, y1);
        else
            reduce_rect<false>(below, level_w_[l - 1], level_h_[l - 1], level, level_w_[l], x0, y0, x1, y1);
    }
}

void DepthPyramid::build(std::span<const float> depth, int w, int h, DepthConvention dc) {
    const std::span<float> l0 = begin_build(w, h, dc);
    std::copy_n(depth.begin(), std::min(depth.size(), l0.size()), l0.begin());
    reduce();
}

void DepthPyramid::update(int x0, int y0, int x1, int y1, std::span<const float> depth) {
    if (level_w_.empty()) return;
    const int rw = x1 - x0;
    const int cx0 = std::max(0, x0), cy0 = std::max(0, y0);
    const int cx1 = std::min(level_w_[0], x1), cy1 = std::min(level_h_[0], y1);
    if (cx1 <= cx0 || cy1 <= cy0) return;
    for (int y = cy0; y < cy1; ++y)
        std::copy_n(depth.begin() + std::ptrdiff_t(size_t(y - y0) * size_t(rw) + size_t(cx0 - x0)), cx1 - cx0,
                    data_.begin() + std::ptrdiff_t(size_t(y) * size_t(level_w_[0]) + size_t(cx0)));
    update_levels(cx0, cy0, cx1, cy1);
}

float DepthPyramid::farthest(int x0, int y0, int x1, int y1) const {
    if (level_w_.empty()) return dc_.farthest();
    return pyramid_farthest(dc_, levels(), level_w_[0], level_h_[0], 0,
                            [this](int l, int x, int y) { return at(l, x, y); }, x0, y0, x1, y1);
}

namespace {

class HizTraversal final : public Traversal {
public:
    /// Where pyramid and tests run: Gpu = compute shaders (GpuDepthPyramid; phase2_batched),
    /// Readback = glReadPixels + DepthPyramid and CPU tests (phase2_front_to_back), Chosen =
    /// Gpu unless the GL is a software rasterizer (GpuDepthPyramid::pays_on_this_gl), decided
    /// at the first build.
    enum class Pyramid : uint8_t { Chosen, Gpu, Readback };
    HizTraversal(SceneRenderer* r, Pyramid p) : renderer_(r), requested_(p), mode_(p) {}
    std::string name() const override {
        return requested_ == Pyramid::Chosen ? "hiz" : (requested_ == Pyramid::Gpu ? "hiz:gpu" : "hiz:readback");
    }
    void prepare(const Scene& s) override {
        vis_stamp_.assign(s.node_count(), 0);
        recheck_.assign(s.node_count(), 0);
        vis_run_.assign(s.node_count(), 0);
        run_ = 1;
        scene_ = &s;
    }

    /// `auto` ran another side the frame before: its drawn parts become last frame's visible
    /// set (a hint: phase 1 draws them, phase 2 tests the rest). Half of them (by a hash) are
    /// re-tested in the first frame, the other half in the second: the other side's set holds
    /// the parts it drew in vain too (odt's and CHC++'s boxes pass more than Hi-Z's octant
    /// tests), and phase 1 keeps drawing a part until its re-test. With the re-tests spread
    /// over 2-4 frames as after a test of our own, auto's Hi-Z drew 107-117 parts for 4 frames
    /// after each switch on picker orbit where the fixed Hi-Z run drew 50-57 (quiet machine).
    /// All due at once would leave phase 1 nothing to draw and phase 2 an empty pyramid.
    void resume(std::span<const uint32_t> last_drawn) override {
        if (!scene_ || vis_stamp_.size() != scene_->node_count()) return;
        cur_ = ++run_;
        for (const uint32_t p : last_drawn) {
            if (p >= vis_stamp_.size() || !is_part(*scene_, p)) continue;
            mark_visible(*scene_, p);
            recheck_[p] = cur_ + 1 + int64_t(TemporalCoherence::spread(p, cur_, 0, 1));
        }
    }

    void run(Frame& fr) override {
        const Scene& s = fr.scene();
        const uint32_t n = uint32_t(s.node_count());
        if (n == 0) return;
        if (vis_stamp_.size() != n) prepare(s);
        cur_ = ++run_;
        const DepthConvention dc{renderer_ && renderer_->depth_reversed()};

        // Phase 1: last frame's visible parts (not due for a re-test), in pre-order.
        phase1(fr);
        fr.flush();

        build_pyramid(fr, dc, /*from_clear=*/true);
        built_upto_ = fr.drawn().size();

        // Phase 2: everything else against the pyramid, the pyramid rebuilt when phase 2 has
        // drawn many parts (a cold start or a jump of the camera: last frame's set says little,
        // and a pyramid of nothing culls nothing).
        const size_t phase1_parts = fr.drawn().size();
        if (mode_ == Pyramid::Gpu && gpu_)
            phase2_batched(fr, dc, std::max<size_t>(kRebuildMin, phase1_parts / 3));
        else
            phase2_front_to_back(fr, dc, std::max<size_t>(kRebuildFirst, phase1_parts / 3));
    }

private:
    struct Entry {
        uint32_t end;
        uint32_t state[CullPipeline::kMaxStages];
    };
    static bool is_part(const Scene& s, uint32_t i) { return s.kind[i] == NodeKind::Geometry && s.mesh[i] >= 0; }
    void mark_visible(const Scene& s, uint32_t i) {
        for (int64_t a = i; a >= 0 && vis_stamp_[size_t(a)] != cur_; a = s.parent[size_t(a)]) vis_stamp_[size_t(a)] = cur_;
    }

    void count_test(Frame& fr, bool visible) {
        ++fr.stats().queries;
        ++(visible ? fr.stats().queries_visible : fr.stats().queries_occluded);
    }

    /// Draws part `p` found visible in phase 2; it joins next frame's set. Visible history (as
    /// chc++): seen in phase 1's set last frame and visible again = one more in a row; re-tested
    /// after min(run, kRetestInterval) frames.
    void draw_found(Frame& fr, uint32_t p) {
        fr.draw(p);
        vis_run_[p] = vis_stamp_[p] == cur_ - 1 ? std::min(vis_run_[p] + 1, 1 << 20) : 1;
        mark_visible(fr.scene(), p);
        recheck_[p] = cur_ + std::min<int64_t>(vis_run_[p], kRetestInterval);
    }

    /// Phase 2 on the CPU: the whole hierarchy front to back (thesis 4.5's order), one box test
    /// (hiz_box_hidden against DepthPyramid) per node, the pyramid rebuilt (incrementally) after
    /// `rebuild_after` parts drawn, then after twice as many, and so on: the first parts drawn
    /// into a sparse pyramid add the most occluders, and the doubling keeps the rebuilds
    /// logarithmic in the parts drawn (see kRebuildFirst).
    void phase2_front_to_back(Frame& fr, const DepthConvention& dc, size_t rebuild_after) {
        const Scene& sc = fr.scene();
        const FrameContext& f = fr.context();
        size_t since_build = 0;
        queue_.clear();
        queue_.push(TraversalEntry::root(fr));
        while (!queue_.empty()) {
            const TraversalEntry e = queue_.pop();
            TraversalEntry child;
            if (!fr.cull_stages(e.node, e.state, child.state)) continue;
            const bool part = is_part(sc, e.node);
            if (!(part && fr.was_drawn(e.node))) {
                bool visible = fr.needs_no_test(e.node);
                if (!visible) {
                    const Aabb q = fr.query_box(e.node);
                    visible = !q.empty() &&
                              !hiz_box_hidden(q, f.clip_from_world, f.width, f.height, dc, kRefineDepth,
                                              [this](int x0, int y0, int x1, int y1) {
                                                  return pyramid_.farthest(x0, y0, x1, y1);
                                              },
                                              pieces_);
                }
                count_test(fr, visible);
                if (!visible) continue;
                if (part) {
                    draw_found(fr, e.node);
                    if (++since_build >= rebuild_after && !queue_.empty()) {
                        fr.flush();
                        rebuild_pyramid(fr, dc);
                        since_build = 0;
                        rebuild_after *= 2;
                    }
                }
            }
            const uint32_t end = e.node + sc.subtree_size[e.node];
            for (uint32_t c = e.node + 1; c < end; c += sc.subtree_size[c]) {
                child.node = c;
                child.dist = fr.nearest_distance(c);
                queue_.push(child);
            }
        }
    }

    /// Phase 2 on the GPU (`hiz:gpu`; the GPU-driven form of Haar and Aaltonen 2015): front to
    /// back like the CPU walk, but the nearest max(kGpuBatch, queue / 4) nodes of the queue are
    /// tested in ONE dispatch (GpuDepthPyramid::test_world_boxes: hiz_box_hidden in the shader),
    /// the children of visible nodes going back into the queue; visible parts wait in `found_`.
    /// When `rebuild_after` parts wait (or the walk is done) the nearest of them are drawn, the
    /// pyramid is rebuilt, and the parts still waiting are re-tested with the next batch, in the
    /// same dispatch. One wait per batch instead of one CPU test per node; the tests see the
    /// depth the CPU's would or a nearer one, so the image is the same.
    void phase2_batched(Frame& fr, const DepthConvention& dc, size_t rebuild_after) {
        const Scene& s = fr.scene();
        const FrameContext& f = fr.context();
        found_.clear();
        queue_.clear();
        queue_.push(TraversalEntry::root(fr));
        bool rebuilt = false;  // found_ waits for a re-test against the rebuilt pyramid
        auto expand = [&](const TraversalEntry& e) {
            const uint32_t end = e.node + s.subtree_size[e.node];
            TraversalEntry ch = e;
            for (uint32_t c = e.node + 1; c < end; c += s.subtree_size[c]) {
                ch.node = c;
                ch.dist = fr.nearest_distance(c);
                queue_.push(ch);
            }
        };
        while (!queue_.empty() || !found_.empty()) {
            batch_.clear();
            boxes_.clear();
            const size_t take = std::max(kGpuBatch, queue_.size() / 4);
            for (size_t t = 0; t < take && !queue_.empty(); ++t) {
                const TraversalEntry e = queue_.pop();
                TraversalEntry handed = e;  // the handed-down state words travel with the node from here
                if (!fr.cull_stages(e.node, e.state, handed.state)) continue;
                const bool part = is_part(s, e.node);
                if (part && fr.was_drawn(e.node)) {  // drawn in phase 1: no test
                    expand(handed);
                    continue;
                }
                if (fr.needs_no_test(e.node)) {
                    count_test(fr, true);
                    if (part) found_.push_back({e.dist, e.node, false});
                    expand(handed);
                    continue;
                }
                const Aabb q = fr.query_box(e.node);
                if (q.empty()) {
                    count_test(fr, false);
                    continue;
                }
                batch_.push_back(handed);
                boxes_.push_back(q);
            }
            const size_t level_tests = boxes_.size();
            retest_.clear();
            if (rebuilt)
                for (size_t j = 0; j < found_.size(); ++j)
                    if (found_[j].retest) {
                        retest_.push_back(j);
                        boxes_.push_back(fr.query_box(found_[j].node));
                    }
            rebuilt = false;
            test_on_gpu(fr, f);
            for (size_t k = 0; k < retest_.size(); ++k) {
                const bool visible = hidden_[level_tests + k] == 0;
                count_test(fr, visible);
                if (!visible) found_[retest_[k]].node = kDropped;
            }
            found_.erase(std::remove_if(found_.begin(), found_.end(), [](const Found& x) { return x.node == kDropped; }),
                         found_.end());
            for (size_t i = 0; i < level_tests; ++i) {
                count_test(fr, hidden_[i] == 0);
                if (hidden_[i] != 0) continue;
                if (is_part(s, batch_[i].node)) found_.push_back({batch_[i].dist, batch_[i].node, true});
                expand(batch_[i]);
            }
            if (found_.size() < rebuild_after && !queue_.empty()) continue;
            // Draw the nearest waiting parts (thesis 4.5's order); rebuild if work is left.
            std::sort(found_.begin(), found_.end(), [](const Found& a, const Found& b) {
                return a.dist != b.dist ? a.dist < b.dist : a.node < b.node;
            });
            const size_t n = std::min(found_.size(), rebuild_after);
            for (size_t i = 0; i < n; ++i) draw_found(fr, found_[i].node);
            found_.erase(found_.begin(), found_.begin() + std::ptrdiff_t(n));
            if (!found_.empty() || !queue_.empty()) {
                fr.flush();
                build_pyramid(fr, dc);
                rebuilt = true;
            }
        }
    }

    /// One dispatch over boxes_ into hidden_ (timed as query_wait_ms, counted as a batch).
    void test_on_gpu(Frame& fr, const FrameContext& f) {
        hidden_.clear();
        if (boxes_.empty()) return;
        const auto t0 = std::chrono::steady_clock::now();
        gpu_->test_world_boxes(boxes_, f.clip_from_world, kRefineDepth, hidden_);
        fr.stats().query_wait_ms +=
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        ++fr.stats().batches;
    }

    /// The rectangle [x0, x1) x [y0, y1) holding every pixel the parts fr.drawn()[from..] can
    /// have rasterized: the union of their screen boxes (screen_box.h: they bound the part's
    /// pixels), padded by a pixel against the GL's float rounding, clamped to the viewport.
    /// False when it is empty.
    static bool drawn_rect(Frame& fr, size_t from, int& x0, int& y0, int& x1, int& y1) {
        const FrameContext& f = fr.context();
        x0 = f.width;
        y0 = f.height;
        x1 = 0;
        y1 = 0;
        const std::vector<uint32_t>& drawn = fr.drawn();
        for (size_t i = from; i < drawn.size(); ++i) {
            const ScreenBox& b = fr.screen_box(drawn[i]);
            if (!b.visible) continue;
            x0 = std::min(x0, b.x0);
            y0 = std::min(y0, b.y0);
            x1 = std::max(x1, b.x1);
            y1 = std::max(y1, b.y1);
        }
        x0 = std::max(0, x0 - 1);
        y0 = std::max(0, y0 - 1);
        x1 = std::min(f.width, x1 + 1);
        y1 = std::min(f.height, y1 + 1);
        return x1 > x0 && y1 > y0;
    }

    /// Builds the pyramid of the depth drawn so far (timed as query_wait_ms: it waits for the GL
    /// to finish the frame so far; counted as a batch). Gpu: the compute shader reduces the
    /// depth texture in place and levels 1 and up (a third of the buffer) are read back in one
    /// wait; Readback: the depth buffer is read back and reduced on the CPU. `from_clear` (the
    /// build after phase 1): the buffer held the cleared, farthest depth before this frame's
    /// parts, so only their rectangle (drawn_rect) is read back when it is under half the
    /// screen, the rest of level 0 is the farthest depth, and nothing is read (no wait) when
    /// phase 1 drew nothing on screen. The same levels as a full read-back when nothing but
    /// the parts wrote depth, and conservative in any case: a pixel left at the farthest depth
    /// can only hide less. Against the full read-back, interleaved (3 runs each, 800x600,
    /// shared machine, load 3.9-6.2; the same parts): frame time ratio full / partial picker
    /// orbit 1.00-1.09, city walk 0.90-1.23, bigcity walk 0.94-1.11.
    void build_pyramid(Frame& fr, const DepthConvention& dc, bool from_clear = false) {
        const FrameContext& f = fr.context();
        if (!renderer_) {
            pyramid_.build({}, 0, 0, dc);
            return;
        }
        const auto t0 = std::chrono::steady_clock::now();
        if (mode_ == Pyramid::Chosen) mode_ = GpuDepthPyramid::pays_on_this_gl() ? Pyramid::Gpu : Pyramid::Readback;
        if (mode_ == Pyramid::Gpu) {
            if (!gpu_) gpu_ = std::make_unique<GpuDepthPyramid>();
            gpu_->build_from_bound_framebuffer(f.width, f.height, dc);
        } else {
            const std::span<float> level0 = pyramid_.begin_build(f.width, f.height, dc);
            int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
            const bool any = !from_clear || drawn_rect(fr, 0, x0, y0, x1, y1);
            if (from_clear && (!any || int64_t(x1 - x0) * (y1 - y0) * 2 <= int64_t(f.width) * f.height)) {
                std::fill(level0.begin(), level0.end(), dc.farthest());
                if (any) {
                    depth_.resize(size_t(x1 - x0) * size_t(y1 - y0));
                    renderer_->read_depth(x0, y0, x1 - x0, y1 - y0, depth_.data());
                    for (int y = y0; y < y1; ++y)
                        std::copy_n(depth_.begin() + std::ptrdiff_t(size_t(y - y0) * size_t(x1 - x0)), x1 - x0,
                                    level0.begin() + std::ptrdiff_t(size_t(y) * size_t(f.width) + size_t(x0)));
                }
            } else {
                renderer_->read_depth(0, 0, f.width, f.height, level0.data());
            }
            pyramid_.reduce();
        }
        fr.stats().query_wait_ms +=
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        ++fr.stats().batches;
    }

    /// Rebuilds the pyramid after phase-2 draws. Readback: only the pixels the parts drawn
    /// since the last build can have changed (the union of their screen boxes, which bound
    /// every pixel a part rasterizes, screen_box.h; padded by a pixel against the GL's float
    /// rounding), so only that rectangle is read back and only the texels above it reduced
    /// (DepthPyramid::update: the same levels as a full build). A rectangle over half the
    /// screen is read in full (one read-back instead of rows). Gpu: a full build (in place).
    void rebuild_pyramid(Frame& fr, const DepthConvention& dc) {
        const FrameContext& f = fr.context();
        if (mode_ != Pyramid::Readback || !renderer_) {
            build_pyramid(fr, dc);
            built_upto_ = fr.drawn().size();
            return;
        }
        int x0, y0, x1, y1;
        const bool any = drawn_rect(fr, built_upto_, x0, y0, x1, y1);
        built_upto_ = fr.drawn().size();
        if (!any) return;  // nothing drawn on screen: the pyramid stands
        if (int64_t(x1 - x0) * (y1 - y0) * 2 > int64_t(f.width) * f.height) {
            build_pyramid(fr, dc);
            return;
        }
        const auto t0 = std::chrono::steady_clock::now();
        depth_.resize(size_t(x1 - x0) * size_t(y1 - y0));
        renderer_->read_depth(x0, y0, x1 - x0, y1 - y0, depth_.data());
        pyramid_.update(x0, y0, x1, y1, depth_);
        fr.stats().query_wait_ms +=
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        ++fr.stats().batches;
    }

    /// Phase 1: a pre-order walk into last frame's visible subtrees only, drawing their parts
    /// that pass the immediate stages and are not due for a re-test.
    void phase1(Frame& fr) {
        const Scene& s = fr.scene();
        const uint32_t n = uint32_t(s.node_count());
        stack_.clear();
        Entry root{n, {}};
        fr.root_states(root.state);
        stack_.push_back(root);
        uint32_t i = 0;
        while (i < n) {
            while (stack_.back().end <= i) stack_.pop_back();
            Entry e;
            if (vis_stamp_[i] != cur_ - 1 || !fr.cull_stages(i, stack_.back().state, e.state)) {
                i += s.subtree_size[i];
                continue;
            }
            if (is_part(s, i) && recheck_[i] > cur_) {
                fr.draw(i);
                mark_visible(s, i);
            }
            if (s.subtree_size[i] > 1) {
                e.end = i + s.subtree_size[i];
                stack_.push_back(e);
            }
            ++i;
        }
    }

    static constexpr size_t kRebuildMin = 24;  ///< hiz:gpu: phase-2 parts drawn before a pyramid rebuild
    /// hiz:readback: phase-2 parts drawn before the first rebuild (at least a third of phase 1's
    /// parts), doubled after each. Against a rebuild after every max(24, n / 3) parts (both with
    /// incremental rebuilds), interleaved in one run each (800x600, shared machine, load 3.6-5.1):
    /// parts per frame picker orbit 59.1 -> 55.3, city walk 58.4 -> 53.5, bigcity walk 107.6 ->
    /// 110; frame time ratio old / new over 7 runs picker 1.00-1.14, city 0.87-1.19 (5 of 7 at or
    /// above 1), bigcity 1.00-1.04. First rebuilds after 8 or 12 parts, or doubling capped at
    /// max(24, n / 3), were no better (docs/benchmarks-occlusion.md).
    static constexpr size_t kRebuildFirst = 4;
    static constexpr int64_t kRetestInterval = 3;  ///< longest re-test interval of a visible part
    /// Smallest batch of phase2_batched. Whole hierarchy levels per dispatch tested 15,274 boxes
    /// a frame on bigcity's walk (a level is tested before the parts in front of it are drawn)
    /// and drew 126.7 parts; front-to-back batches of 64 / 256 / 1024 tested 1,102 / 1,454 /
    /// 3,751 and drew 110.2 / 109.5 / 120.6 (the CPU walk: 734 and 108.3); picker 141-156 tests,
    /// 54.7 parts at every size. 256 keeps the dispatches few for a GPU.
    static constexpr size_t kGpuBatch = 256;
    /// Octant levels of a box test (hiz_box_hidden). Measured on picker's orbit (800x600,
    /// llvmpipe, shared machine, load 4.5; depths interleaved in one bench run): parts drawn per
    /// frame 160.5 (whole box only), 82.5 (two levels), 68.4 (three; odt drew 68.5 in the same
    /// run, the oracle draws 42.9), frame time 13.8, 9.98, 9.48 ms (odt 9.62); box tests per
    /// frame 1027 -> 140 (hidden groups stop the walk sooner), CPU in the traversal about
    /// 0.8 ms at every depth; four levels drew no fewer parts.
    static constexpr int kRefineDepth = 3;
    std::vector<HizPiece> pieces_;  ///< hiz_box_hidden's scratch
    struct Found {
        double dist;
        uint32_t node;
        bool retest;  ///< found by a test (not free): re-tested after a rebuild
    };
    static constexpr uint32_t kDropped = UINT32_MAX;
    std::vector<TraversalEntry> batch_;  ///< phase2_batched: the nodes of the dispatch
    std::vector<Found> found_;
    std::vector<Aabb> boxes_;
    std::vector<uint8_t> hidden_;
    std::vector<size_t> retest_;
    FrontToBackQueue queue_;

    SceneRenderer* renderer_;
    Pyramid requested_, mode_;
    std::unique_ptr<GpuDepthPyramid> gpu_;  ///< made at the first build (needs the GL)
    const Scene* scene_ = nullptr;  ///< the scene of prepare()
    std::vector<int64_t> vis_stamp_, recheck_;
    std::vector<int> vis_run_;  ///< visible tests in a row (a part's visible history)
    int64_t run_ = 1, cur_ = 1;
    std::vector<Entry> stack_;
    std::vector<float> depth_;  ///< the read-back rectangle of a partial build
    size_t built_upto_ = 0;     ///< parts of fr.drawn() whose depth the pyramid holds

    DepthPyramid pyramid_;
};

}  // namespace

std::unique_ptr<Traversal> make_hiz_traversal(SceneRenderer* r) {
    return std::make_unique<HizTraversal>(r, HizTraversal::Pyramid::Chosen);
}

void add_hiz_technique(std::vector<Technique>& t) {
    Technique h;
    h.name = "hiz";
    h.kind = Technique::Kind::Traversal;
    h.needs_gl = true;
    h.forbids_test = true;
    h.help = "hiz[:gpu|:readback] two-phase Hi-Z: last frame's visible parts, a farthest-depth pyramid of their "
             "depth, the rest tested against it, box and octants (conservative; combines only with immediate "
             "stages). :gpu builds the pyramid and tests a hierarchy level per dispatch with compute shaders, "
             ":readback reads the depth back and tests on the CPU; plain hiz is :readback on a software GL "
             "(llvmpipe: faster there), else :gpu";
    h.make_traversal = [](const std::string& arg, const TechniqueEnv& env) -> std::unique_ptr<Traversal> {
        if (arg.empty()) return std::make_unique<HizTraversal>(env.renderer, HizTraversal::Pyramid::Chosen);
        if (arg == "gpu") return std::make_unique<HizTraversal>(env.renderer, HizTraversal::Pyramid::Gpu);
        if (arg == "readback") return std::make_unique<HizTraversal>(env.renderer, HizTraversal::Pyramid::Readback);
        throw UsageError(fmt::format("--cull: 'hiz:{}' is not known (hiz, hiz:gpu or hiz:readback)", arg));
    };
    t.push_back(std::move(h));
}

}  // namespace cad2sg::render
