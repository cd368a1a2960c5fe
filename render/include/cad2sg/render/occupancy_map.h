#pragma once
/// The occupancy map of thesis 5.2 (and its batch form of 6.3): one bit per screen tile in
/// 256 x 32-bit words (1024 bytes, a few cache lines).
///
/// Tile grid. The W x H viewport is covered by kColumns x kRows = 128 x 64 tiles of equal size
/// tile_width() = ceil(W / 128) by tile_height() = ceil(H / 64) pixels, starting at the
/// bottom-left pixel (GL window convention, as ScreenBox). Tile (c, r) covers pixel columns
/// [c * tw, (c + 1) * tw) and rows [r * th, (r + 1) * th); the last used column / row may
/// reach past the window (e.g. 1140 x 755: 9 x 12 pixel tiles, 127 x 63 tiles used, the last
/// column holds 6 window pixels, the last row 11); tiles wholly outside the window are never
/// touched. A row of tiles is 4 words; bit (c & 31) of word r * 4 + c / 32 is tile (c, r).
///
/// What a bit means. A box "touches" tile t when one of the pixels of its ScreenBox pixel
/// range [x0, x1) x [y0, y1) lies in t. Used as in thesis 5.2, a bit is set iff the screen box
/// of a part drawn since the last clear() touched the tile. Each drawn part rasterizes only
/// pixels inside its screen box (ScreenBox is conservative: never smaller than the projection),
/// so an unset tile is one where no fragment has been written since the clear: every depth
/// there still holds the clear value. A box touching an unset tile therefore reaches a region
/// with nothing in front of it and is declared visible without a query. The test is
/// conservative in the only sense that matters for the image: the map never declares anything
/// occluded, it only skips queries by answering "visible", and a part declared visible is
/// drawn. (It is not exact: the box's rectangle may touch the tile where its silhouette does
/// not; the thesis accepts those extra draws.) Keeping the map in step with the depth buffer is
/// the caller's contract: set() after every drawn part (occluder) and clear() with the depth
/// buffer; transparent parts, which never occlude, may be left out.
///
/// Used as in thesis 6.3, the map holds the boxes of one query batch instead:
/// claim_if_free() adds a box only when none of its tiles is set, so the boxes of a batch touch
/// disjoint tiles and hence disjoint pixels, and no member of a batch can hide another.
#include <array>
#include <cstdint>

#include "cad2sg/render/screen_box.h"

namespace cad2sg::render {

class OccupancyMap {
public:
    static constexpr int kWords = 256;
    static constexpr int kColumns = 128;
    static constexpr int kRows = 64;
    static constexpr int kWordsPerRow = kColumns / 32;

    /// A map for a `width` x `height` viewport (both clamped to at least 1), all bits unset.
    explicit OccupancyMap(int width = 1, int height = 1) { resize(width, height); }
    /// New viewport size; clears the map.
    void resize(int width, int height);

    [[nodiscard]] int width() const { return width_; }
    [[nodiscard]] int height() const { return height_; }
    [[nodiscard]] int tile_width() const { return tile_w_; }
    [[nodiscard]] int tile_height() const { return tile_h_; }
    /// Tiles holding at least one window pixel: ceil(W / tile_width()) x ceil(H / tile_height()).
    [[nodiscard]] int used_columns() const { return used_cols_; }
    [[nodiscard]] int used_rows() const { return used_rows_; }

    /// All bits unset (start of a frame, or of a batch in 6.3).
    void clear() { bits_.fill(0u); }

    /// Sets every tile that the pixel range of `b` touches (an invisible box touches none).
    void set(const ScreenBox& b) { set_pixels(b.x0, b.y0, b.x1, b.y1, b.visible); }
    /// True when the pixel range of `b` touches at least one unset tile: the box reaches an
    /// area where nothing has been drawn and is visible without a query. False for an
    /// invisible box (it touches no tile).
    [[nodiscard]] bool touches_unset(const ScreenBox& b) const {
        return touches_unset_pixels(b.x0, b.y0, b.x1, b.y1, b.visible);
    }
    /// True when every tile `b` touches is set (and `b` touches one): "possibly occluded".
    [[nodiscard]] bool all_set(const ScreenBox& b) const {
        return b.visible && b.x1 > b.x0 && b.y1 > b.y0 && !touches_unset(b);
    }
    /// Batch membership (thesis 6.3 with the no-overlap rule of DESIGN.md): when no tile of
    /// `b` is set, sets them all and returns true; otherwise changes nothing and returns false.
    /// An invisible box is never claimed.
    bool claim_if_free(const ScreenBox& b) { return claim_pixels(b.x0, b.y0, b.x1, b.y1, b.visible); }

    /// The same operations on a pixel range [x0, x1) x [y0, y1), clamped to the window; an
    /// empty range touches no tile.
    void set_pixels(int x0, int y0, int x1, int y1, bool nonempty = true);
    [[nodiscard]] bool touches_unset_pixels(int x0, int y0, int x1, int y1,
                                            bool nonempty = true) const;
    bool claim_pixels(int x0, int y0, int x1, int y1, bool nonempty = true);

    /// Tile (column, row) state; out-of-grid tiles read as unset.
    [[nodiscard]] bool tile(int column, int row) const;
    /// Number of set bits.
    [[nodiscard]] int count_set() const;
    [[nodiscard]] const std::array<uint32_t, kWords>& words() const { return bits_; }

private:
    struct Span {
        int r0, r1;                          ///< tile rows, inclusive
        uint32_t mask[kWordsPerRow];         ///< tile columns of the span, per word of a row
    };
    /// Tiles touched by a pixel range; false when it touches none.
    [[nodiscard]] bool span(int x0, int y0, int x1, int y1, bool nonempty, Span& s) const;

    std::array<uint32_t, kWords> bits_{};
    int width_ = 1, height_ = 1;
    int tile_w_ = 1, tile_h_ = 1;
    int used_cols_ = 1, used_rows_ = 1;
};

}  // namespace cad2sg::render
