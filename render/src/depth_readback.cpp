#include "cad2sg/render/depth_readback.h"

#include <algorithm>
#include <cmath>

#include "box_silhouette.h"

namespace cad2sg::render {

DepthReadback::DepthReadback(int width, int height, Fetch fetch, float clear_depth)
    : fetch_(std::move(fetch)), clear_depth_(clear_depth) {
    resize(width, height);
}

void DepthReadback::resize(int width, int height) {
    width_ = std::max(1, width);
    height_ = std::max(1, height);
    cols_ = (width_ + kTile - 1) / kTile;
    rows_ = (height_ + kTile - 1) / kTile;
    state_.assign(size_t(cols_) * rows_, kUnused);
    depth_.assign(state_.size() * kTile * kTile, clear_depth_);
    scratch_.resize(size_t(kTile) * kTile);
}

void DepthReadback::begin_frame() { std::fill(state_.begin(), state_.end(), kUnused); }

void DepthReadback::on_drawn(const ScreenBox& b) {
    if (!b.visible) return;
    const int x0 = std::max(0, b.x0), y0 = std::max(0, b.y0);
    const int x1 = std::min(width_, b.x1), y1 = std::min(height_, b.y1);
    if (x1 <= x0 || y1 <= y0) return;
    for (int r = y0 / kTile; r <= (y1 - 1) / kTile; ++r)
        for (int c = x0 / kTile; c <= (x1 - 1) / kTile; ++c) state_[idx(c, r)] = kInvalid;
}

float DepthReadback::depth_at(int x, int y, Result& res) {
    const int c = x / kTile, r = y / kTile;
    const size_t t = idx(c, r);
    if (state_[t] == kUnused) return clear_depth_;
    float* tile = &depth_[t * kTile * kTile];
    if (state_[t] == kInvalid) {
        const int tx = c * kTile, ty = r * kTile;
        const int tw = std::min(kTile, width_ - tx), th = std::min(kTile, height_ - ty);
        fetch_(tx, ty, tw, th, scratch_.data());
        for (int j = 0; j < th; ++j)
            std::copy_n(&scratch_[size_t(j) * tw], tw, &tile[size_t(j) * kTile]);
        state_[t] = kValid;
        ++res.tiles_fetched;
        ++total_fetches_;
    }
    return tile[size_t(y - r * kTile) * kTile + (x - c * kTile)];
}

DepthReadback::Result DepthReadback::test(const Aabb& box, const glm::dmat4& clip_from_world) {
    Result res;
    const detail::BoxSilhouette s = detail::make_box_silhouette(box, clip_from_world, width_, height_);
    if (!s.valid || !s.has_area()) return res;  // visible: near plane, or nothing to rasterize
    const double m = kCoverageMargin;
    // Pixels whose centre (x + 0.5, y + 0.5) can be within m of the hull's bounding rectangle.
    const double W = width_, H = height_;
    const int x0 = int(std::clamp(std::floor(s.lo.x - 0.5 - m), 0.0, W));
    const int x1 = int(std::clamp(std::ceil(s.hi.x - 0.5 + m), -1.0, W - 1));
    const int y0 = int(std::clamp(std::floor(s.lo.y - 0.5 - m), 0.0, H));
    const int y1 = int(std::clamp(std::ceil(s.hi.y - 0.5 + m), -1.0, H - 1));
    res.visible = false;
    for (int y = y0; y <= y1; ++y) {
        const double cy = y + 0.5;
        // Pixels whose centre square [c - m, c + m]^2 overlaps the hull: one span per row.
        double xmin, xmax;
        if (!s.band_extent(cy - m, cy + m, xmin, xmax)) continue;
        const int xa = std::max(x0, int(std::clamp(std::ceil(xmin - m - 0.5), -1.0, W)));
        const int xb = std::min(x1, int(std::clamp(std::floor(xmax + m - 0.5), -1.0, W)));
        for (int x = xa; x <= xb; ++x) {
            const double cx = x + 0.5;
            const double lb = s.lower_bound(cx - m, cy - m, cx + m, cy + m);
            ++res.pixels_tested;
            // Hidden when lb >= D + margin; a front beyond the far plane (clipped by GL) is
            // hidden by this rule too, as D <= 1.
            if (lb < double(depth_at(x, y, res)) + kDepthMargin) {
                res.visible = true;
                return res;
            }
        }
    }
    return res;
}

}  // namespace cad2sg::render
