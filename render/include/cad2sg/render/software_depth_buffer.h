#pragma once
/// The software depth buffer of thesis 5.3: a low-resolution depth buffer filled with the
/// boxes of nodes that a hardware occlusion query found occluded; a later box that lies behind
/// it everywhere is occluded without a query.
///
/// Cells. The W x H viewport is divided into cells of cell_size x cell_size pixels from the
/// bottom-left (GL window convention); edge cells hold only the window pixels they reach.
/// Each cell stores s, window depth in the CPU convention (camera.h: [0,1], 0 = near; the
/// reverse-Z GL buffer holds 1 - that), with the invariant
///     D(p) <= s(cell) for every pixel p of the cell,
/// where D is the frame's real GL depth buffer. clear() sets s = 1, the depth clear value,
/// which is trivially such a bound. The invariant survives the rest of the frame because D
/// only gets nearer (the "nearer" depth test, writes only where a fragment passed): a bound on D stays
/// a bound. clear() must therefore come with every clear of the GL depth buffer.
///
/// Insert (insert_occluded). A query that found box B occluded rasterized B's faces at every
/// pixel whose centre lies inside B's projected silhouette, and no fragment passed: at each
/// such pixel, D(p) <= front_B(p), the depth of B's front surface there. So a cell may be
/// written only when *every pixel centre of it* lies inside the silhouette (cell rectangle of
/// pixel centres, grown by kCoverageMargin pixels for the rasterizer's sub-pixel snapping,
/// strictly inside the hull), and its new value is min(s, max over the cell of front_B +
/// kDepthMargin): the maximum is exact because front_B is convex (box_silhouette.h). Cells the
/// silhouette only partly covers are left alone: some of their pixels were never tested.
/// B must be the box the query drew or lie inside it (a query box inflated for safety only
/// strengthens the conclusion: it covers more pixels and its front surface is nearer). Boxes
/// touching the near plane are never inserted (they are visible without a query).
///
/// Test (occluded). Geometry inside a tested box T can only produce fragments at pixels of T's
/// ScreenBox pixel range, at depths >= T.min_depth (its nearest point). If for every cell that
/// range touches T.min_depth >= s(cell) + kDepthMargin, then every such fragment has depth >=
/// D(p) and fails the depth test: T is occluded, the same answer a query would give. The two
/// margins (each 2^-20, about 16 steps of a 24-bit depth buffer) absorb GL's float arithmetic
/// and depth quantization on either side of the comparison.
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "cad2sg/graph/aabb.h"
#include "cad2sg/render/screen_box.h"

namespace cad2sg::render {

class SoftwareDepthBuffer {
public:
    static constexpr double kDepthMargin = 1.0 / (1 << 20);
    static constexpr double kCoverageMargin = 1.0 / 16.0;
    /// Default cell edge in pixels (1140 x 755 gives 143 x 95 cells).
    static constexpr int kDefaultCellSize = 8;

    explicit SoftwareDepthBuffer(int width = 1, int height = 1, int cell_size = kDefaultCellSize) {
        resize(width, height, cell_size);
    }
    /// New viewport or cell size (each clamped to at least 1); clears.
    void resize(int width, int height, int cell_size = kDefaultCellSize);
    /// Every cell back to 1 (nothing known). Call with every clear of the GL depth buffer.
    void clear();

    /// Records box `box` (world coordinates) that an occlusion query drawn with
    /// `clip_from_world` found occluded. Returns the number of cells whose bound got nearer.
    int insert_occluded(const Aabb& box, const glm::dmat4& clip_from_world);
    /// True when `b` (the ScreenBox of a node's box) is certainly hidden by what has been drawn
    /// this frame: its nearest depth lies behind every cell it touches. False for boxes that
    /// are invisible or touch the near plane.
    [[nodiscard]] bool occluded(const ScreenBox& b) const;

    [[nodiscard]] int width() const { return width_; }
    [[nodiscard]] int height() const { return height_; }
    [[nodiscard]] int cell_size() const { return cell_; }
    [[nodiscard]] int columns() const { return cols_; }
    [[nodiscard]] int rows() const { return rows_; }
    /// The bound s of cell (column, row).
    [[nodiscard]] double cell(int column, int row) const { return depth_[size_t(row) * cols_ + column]; }
    /// Cells with a bound nearer than 1.
    [[nodiscard]] int count_written() const;

private:
    int width_ = 1, height_ = 1, cell_ = kDefaultCellSize, cols_ = 1, rows_ = 1;
    std::vector<double> depth_;
};

}  // namespace cad2sg::render
