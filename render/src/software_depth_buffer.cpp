#include "cad2sg/render/software_depth_buffer.h"

#include <algorithm>

#include "box_silhouette.h"

namespace cad2sg::render {

void SoftwareDepthBuffer::resize(int width, int height, int cell_size) {
    width_ = std::max(1, width);
    height_ = std::max(1, height);
    cell_ = std::max(1, cell_size);
    cols_ = (width_ + cell_ - 1) / cell_;
    rows_ = (height_ + cell_ - 1) / cell_;
    depth_.assign(size_t(cols_) * rows_, 1.0);
}

void SoftwareDepthBuffer::clear() { std::fill(depth_.begin(), depth_.end(), 1.0); }

int SoftwareDepthBuffer::insert_occluded(const Aabb& box, const glm::dmat4& clip_from_world) {
    const detail::BoxSilhouette s = detail::make_box_silhouette(box, clip_from_world, width_, height_);
    if (!s.valid || !s.has_area()) return 0;
    // Cells whose pixel centres can all lie inside the hull: within its bounding rectangle.
    if (s.hi.x < 0 || s.hi.y < 0 || s.lo.x > width_ || s.lo.y > height_) return 0;
    const int c0 = int(std::max(0.0, s.lo.x)) / cell_;
    const int c1 = std::min(cols_ - 1, int(std::min(s.hi.x, double(width_))) / cell_);
    const int r0 = int(std::max(0.0, s.lo.y)) / cell_;
    const int r1 = std::min(rows_ - 1, int(std::min(s.hi.y, double(height_))) / cell_);
    const double m = kCoverageMargin;
    int written = 0;
    for (int r = r0; r <= r1; ++r) {
        // Pixel centres of the row of cells: y0 + 0.5 .. y1 - 0.5.
        const double y0 = r * cell_ + 0.5 - m, y1 = std::min(height_, (r + 1) * cell_) - 0.5 + m;
        for (int c = c0; c <= c1; ++c) {
            const double x0 = c * cell_ + 0.5 - m, x1 = std::min(width_, (c + 1) * cell_) - 0.5 + m;
            if (!s.contains(x0, y0, x1, y1)) continue;
            const double bound = s.upper_bound(x0, y0, x1, y1) + kDepthMargin;
            double& d = depth_[size_t(r) * cols_ + c];
            if (bound < d) {
                d = bound;
                ++written;
            }
        }
    }
    return written;
}

bool SoftwareDepthBuffer::occluded(const ScreenBox& b) const {
    if (!b.visible || b.crosses_near || b.x1 <= b.x0 || b.y1 <= b.y0) return false;
    const int x0 = std::max(0, b.x0), y0 = std::max(0, b.y0);
    const int x1 = std::min(width_, b.x1), y1 = std::min(height_, b.y1);
    if (x1 <= x0 || y1 <= y0) return false;
    const double need = b.min_depth - kDepthMargin;  // every cell must satisfy s <= need
    for (int r = y0 / cell_; r <= (y1 - 1) / cell_; ++r) {
        const double* row = &depth_[size_t(r) * cols_];
        for (int c = x0 / cell_; c <= (x1 - 1) / cell_; ++c)
            if (!(row[c] <= need)) return false;
    }
    return true;
}

int SoftwareDepthBuffer::count_written() const {
    return int(std::count_if(depth_.begin(), depth_.end(), [](double d) { return d < 1.0; }));
}

}  // namespace cad2sg::render
