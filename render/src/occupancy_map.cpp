#include "cad2sg/render/occupancy_map.h"

#include <algorithm>
#include <bit>

namespace cad2sg::render {

void OccupancyMap::resize(int width, int height) {
    width_ = std::max(1, width);
    height_ = std::max(1, height);
    tile_w_ = (width_ + kColumns - 1) / kColumns;
    tile_h_ = (height_ + kRows - 1) / kRows;
    used_cols_ = (width_ + tile_w_ - 1) / tile_w_;
    used_rows_ = (height_ + tile_h_ - 1) / tile_h_;
    clear();
}

bool OccupancyMap::span(int x0, int y0, int x1, int y1, bool nonempty, Span& s) const {
    if (!nonempty) return false;
    x0 = std::max(x0, 0);
    y0 = std::max(y0, 0);
    x1 = std::min(x1, width_);
    y1 = std::min(y1, height_);
    if (x1 <= x0 || y1 <= y0) return false;
    const int c0 = x0 / tile_w_, c1 = (x1 - 1) / tile_w_;  // inclusive tile columns
    s.r0 = y0 / tile_h_;
    s.r1 = (y1 - 1) / tile_h_;
    for (int w = 0; w < kWordsPerRow; ++w) {
        const int lo = std::max(c0, w * 32) - w * 32;
        const int hi = std::min(c1, w * 32 + 31) - w * 32;
        s.mask[w] = lo > hi ? 0u : (~0u >> (31 - hi)) & (~0u << lo);
    }
    return true;
}

void OccupancyMap::set_pixels(int x0, int y0, int x1, int y1, bool nonempty) {
    Span s;
    if (!span(x0, y0, x1, y1, nonempty, s)) return;
    for (int r = s.r0; r <= s.r1; ++r)
        for (int w = 0; w < kWordsPerRow; ++w) bits_[r * kWordsPerRow + w] |= s.mask[w];
}

bool OccupancyMap::touches_unset_pixels(int x0, int y0, int x1, int y1, bool nonempty) const {
    Span s;
    if (!span(x0, y0, x1, y1, nonempty, s)) return false;
    for (int r = s.r0; r <= s.r1; ++r)
        for (int w = 0; w < kWordsPerRow; ++w)
            if (~bits_[r * kWordsPerRow + w] & s.mask[w]) return true;
    return false;
}

bool OccupancyMap::claim_pixels(int x0, int y0, int x1, int y1, bool nonempty) {
    Span s;
    if (!span(x0, y0, x1, y1, nonempty, s)) return false;
    for (int r = s.r0; r <= s.r1; ++r)
        for (int w = 0; w < kWordsPerRow; ++w)
            if (bits_[r * kWordsPerRow + w] & s.mask[w]) return false;
    for (int r = s.r0; r <= s.r1; ++r)
        for (int w = 0; w < kWordsPerRow; ++w) bits_[r * kWordsPerRow + w] |= s.mask[w];
    return true;
}

bool OccupancyMap::tile(int column, int row) const {
    if (column < 0 || column >= kColumns || row < 0 || row >= kRows) return false;
    return (bits_[row * kWordsPerRow + column / 32] >> (column & 31)) & 1u;
}

int OccupancyMap::count_set() const {
    int n = 0;
    for (uint32_t w : bits_) n += std::popcount(w);
    return n;
}

}  // namespace cad2sg::render
