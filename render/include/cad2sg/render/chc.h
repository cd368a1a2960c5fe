#pragma once
/// CHC++ (Mattausch, Bittner, Wimmer, "CHC++: Coherent Hierarchical Culling Revisited",
/// Eurographics 2008) and two-phase Hi-Z: the pure parts that unit tests check without GL.
/// The traversals themselves are `--cull chc++` (chc.cpp) and `--cull hiz` (hiz.cpp).
#include <cstdint>
#include <span>
#include <vector>

namespace cad2sg::render {

// --- CHC++ multiqueries (paper section 4.3) -----------------------------------------------

/// Probability that a node found invisible in each of the last `frames_invisible` frames
/// (>= 1) stays invisible in this one: the paper's fit p(i) = 0.99 - 0.7 e^(-i).
[[nodiscard]] double chc_stay_invisible_probability(int frames_invisible);

/// Splits a queue of previously invisible nodes, given their stay-invisible probabilities `p`
/// in queue order (sort it by decreasing p first for the paper's grouping), into consecutive
/// multiqueries. The cost of a multiquery M in queries is C(M) = 1 + (1 - prod_{i in M} p_i)|M|
/// (one query, plus one per node when it answers visible); its value is |M| / C(M) (single
/// queries saved per query spent). Each group is the prefix of what is left that maximizes the
/// value (the first maximum), at most `max_group` nodes. Appends the group sizes to `sizes`.
void chc_multiquery_sizes(std::span<const double> p, std::vector<uint32_t>& sizes, uint32_t max_group = 256);

// --- Hi-Z (two-phase hierarchical depth test) ------------------------------------------------

/// The depth convention every Hi-Z comparison goes through (one place): window depth in [0,1]
/// from NDC z by the GL default depth range (ndc * 0.5 + 0.5); `reversed` (reverse-Z: near = 1,
/// far = 0, test GREATER) flips the pyramid's reduction from max to min and the comparison.
/// Taken from SceneRenderer::depth_reversed().
struct DepthConvention {
    bool reversed = false;
    /// Margin of a "hidden" verdict with the usual convention, in window depth (16 units of a
    /// 24-bit depth buffer): covers the depth buffer's rounding and the GL's float arithmetic,
    /// beyond the query box's inflation.
    static constexpr double kMargin = 1.0 / double(1 << 20);
    /// With reverse-Z the float depth of a point at view distance z is about near / z: far
    /// parts have depths far below kMargin (1e-6 at z = 1e6 near), so an absolute margin would
    /// never call them hidden. Float depth keeps a relative precision of 2^-23 at every
    /// distance and the GL computes it with a relative error of the same order (camera.cpp,
    /// fit_far), so the margin there is relative: 2^-16 of the drawn depth (512 ulps). It also
    /// covers window_depth's 1 - classic in double (relative error <= 2^-52 / depth, under
    /// 1e-7 for the smallest depth the clip range allows, near >= far * 1e-9).
    static constexpr double kRelativeMargin = 1.0 / double(1 << 16);
    /// The cleared (farthest) depth.
    [[nodiscard]] float farthest() const { return reversed ? 0.0f : 1.0f; }
    /// The farther of two depths (the pyramid's reduction).
    [[nodiscard]] float farther(float a, float b) const { return reversed ? (a < b ? a : b) : (a > b ? a : b); }
    /// The nearer of two depths.
    [[nodiscard]] double nearer(double a, double b) const { return reversed ? (a > b ? a : b) : (a < b ? a : b); }
    /// The GL's window depth of a point whose CPU clip z / w is `ndc_z` (FrameContext's
    /// clip_from_world: classic OpenGL, -1 = near). With reverse-Z the GL draws with the same
    /// near and far planes (camera.h), and its window depth is exactly 1 minus the classic one;
    /// computed here in double, so the pyramid (the GL's own values) is compared unconverted.
    [[nodiscard]] double window_depth(double ndc_z) const {
        const double classic = ndc_z * 0.5 + 0.5;
        return reversed ? 1.0 - classic : classic;
    }
    /// True when geometry whose nearest window depth is `box_nearest` lies behind everything
    /// drawn over an area whose farthest drawn depth is `area_farthest` (strictly, by kMargin or,
    /// reversed, kRelativeMargin).
    [[nodiscard]] bool hidden(double box_nearest, float area_farthest) const {
        return reversed ? box_nearest < double(area_farthest) * (1.0 - kRelativeMargin)
                        : box_nearest > double(area_farthest) + kMargin;
    }
};

/// A farthest-depth pyramid (max for the usual convention): level 0 is the depth buffer, each
/// level above keeps the farthest of the 2x2 texels below (odd sizes round up: the last
/// column/row reduces what exists). farthest() answers for a pixel rectangle from the level
/// where it spans at most kSpan x kSpan texels (at most 1024 reads). Measured on picker at
/// 800x600 (orbit, llvmpipe): a 4x4 span left 453 parts drawn per frame, 16: 262, 64: 243;
/// the tests stay under a millisecond of CPU per frame.
class DepthPyramid {
public:
    static constexpr int kSpan = 32;
    /// `depth`: w*h window depths, rows bottom to top (glReadPixels order).
    void build(std::span<const float> depth, int w, int h, DepthConvention dc);
    /// build() without the copy: sizes the levels for a w x h buffer and returns level 0
    /// (w*h floats, rows bottom to top) for the caller to fill (a glReadPixels straight into
    /// the pyramid); reduce() then builds the levels above. Levels keep their storage between
    /// builds of the same size.
    [[nodiscard]] std::span<float> begin_build(int w, int h, DepthConvention dc);
    void reduce();
    /// Incremental rebuild (hiz.cpp's rebuilds after phase-2 draws): `depth` holds the new
    /// depth of pixels [x0, x1) x [y0, y1) ((x1 - x0) floats per row, rows bottom to top),
    /// which replaces level 0 there; only the texels above that rectangle are reduced again.
    /// When the rest of level 0 is unchanged since the last build the levels equal a full
    /// build's of the new buffer bit for bit (each texel is the same reduction of the same
    /// texels). Precondition: a build of this size before; the rectangle is clamped to it.
    void update(int x0, int y0, int x1, int y1, std::span<const float> depth);
    /// The farthest depth over pixels [x0,x1) x [y0,y1) (clamped to the buffer; a conservative
    /// bound: it may come from texels a little outside the rectangle).
    [[nodiscard]] float farthest(int x0, int y0, int x1, int y1) const;
    [[nodiscard]] int levels() const { return int(level_w_.size()); }
    [[nodiscard]] int level_width(int l) const { return level_w_[size_t(l)]; }
    [[nodiscard]] int level_height(int l) const { return level_h_[size_t(l)]; }
    [[nodiscard]] float at(int l, int x, int y) const {
        return data_[level_off_[size_t(l)] + size_t(y) * size_t(level_w_[size_t(l)]) + size_t(x)];
    }

private:
    /// Reduces the texels of levels 1.. above level 0's changed pixels [x0, x1) x [y0, y1).
    void update_levels(int x0, int y0, int x1, int y1);
    DepthConvention dc_;
    std::vector<float> data_;
    std::vector<int> level_w_, level_h_;
    std::vector<size_t> level_off_;
};

}  // namespace cad2sg::render
