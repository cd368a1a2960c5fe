#pragma once
/// The CPU side of the depth-buffer read-back occlusion test of thesis 4.2 (`zread`): a box's
/// screen footprint is rasterized in software against a lazily fetched copy of the GL depth
/// buffer, kept in 32 x 32 pixel tiles ("fragments" in the thesis) with two flags each.
///
///  * unused: no geometry has been drawn over the tile since begin_frame(); its depth is the
///    clear value everywhere, so it is never fetched (a box reaching it in front of the far
///    plane is visible at once).
///  * invalid: geometry has been drawn over the tile since it was last fetched; the copy is
///    stale and is fetched again the next time a test touches the tile.
/// The runner calls on_drawn() after every part it draws (its ScreenBox: the part rasterizes
/// only inside it), which clears `unused` and sets `invalid` on the tiles it touches. A tile is
/// fetched only when a test reaches one of its pixels and it is invalid; the fetch callback
/// (glReadPixels of GL_DEPTH_COMPONENT / GL_FLOAT in the runner) reads that rectangle and
/// hands it over in the CPU convention (camera.h: 0 = near; 1 - the GL value under reverse-Z).
///
/// Conservative rasterization. A pixel p can receive a fragment of geometry inside the box only
/// if its centre lies inside the box's silhouette; the test therefore visits every pixel whose
/// centre lies within kCoverageMargin pixels of the silhouette (convex hull of the projected
/// corners) and bounds the box's front depth there from below (max over the front faces'
/// planes, box_silhouette.h). The pixel is hidden when that bound >= D(p) + kDepthMargin: GL's
/// "nearer" depth test (GREATER under reverse-Z) fails there for every fragment of the box and of geometry inside it (a bound
/// beyond the far plane is hidden by the same rule, as D <= 1). The box is occluded when every visited pixel is hidden. The first visible
/// pixel ends the test (early exit, as in the thesis). A box touching the near plane, or one
/// whose silhouette has no area, is reported visible without a test.
#include <cstdint>
#include <functional>
#include <vector>

#include <glm/glm.hpp>

#include "cad2sg/graph/aabb.h"
#include "cad2sg/render/screen_box.h"

namespace cad2sg::render {

class DepthReadback {
public:
    static constexpr int kTile = 32;
    static constexpr double kDepthMargin = 1.0 / (1 << 20);
    static constexpr double kCoverageMargin = 1.0 / 16.0;

    /// Reads the depth of window pixels [x, x + w) x [y, y + h) (GL window coordinates, origin
    /// bottom-left) into `dst`, row y first, `w` floats per row, window depth in [0,1], 0 = near.
    using Fetch = std::function<void(int x, int y, int w, int h, float* dst)>;

    struct Result {
        bool visible = true;
        int64_t pixels_tested = 0;  ///< pixels compared before the answer
        int tiles_fetched = 0;      ///< fetches this test caused
    };

    DepthReadback(int width, int height, Fetch fetch, float clear_depth = 1.0f);
    /// New viewport size; every tile unused.
    void resize(int width, int height);
    /// Start of a frame (after the GL depth clear): every tile unused.
    void begin_frame();
    /// Geometry whose screen box is `drawn` has been drawn: its tiles are used and invalid.
    void on_drawn(const ScreenBox& drawn);
    /// Occlusion test of `box` (world coordinates) under `clip_from_world`.
    [[nodiscard]] Result test(const Aabb& box, const glm::dmat4& clip_from_world);

    [[nodiscard]] int tile_columns() const { return cols_; }
    [[nodiscard]] int tile_rows() const { return rows_; }
    [[nodiscard]] bool tile_unused(int column, int row) const { return state_[idx(column, row)] == kUnused; }
    [[nodiscard]] bool tile_invalid(int column, int row) const { return state_[idx(column, row)] == kInvalid; }
    /// Fetches since construction (all frames): the cost the lazy scheme saves.
    [[nodiscard]] int64_t total_fetches() const { return total_fetches_; }

private:
    enum State : uint8_t { kUnused, kInvalid, kValid };
    [[nodiscard]] size_t idx(int c, int r) const { return size_t(r) * cols_ + c; }
    /// Depth of pixel (x, y), fetching its tile first when needed.
    float depth_at(int x, int y, Result& res);

    int width_ = 1, height_ = 1, cols_ = 1, rows_ = 1;
    Fetch fetch_;
    float clear_depth_;
    std::vector<State> state_;
    std::vector<float> depth_;  ///< per tile, kTile * kTile floats, row-major from its bottom row
    std::vector<float> scratch_;
    int64_t total_fetches_ = 0;
};

}  // namespace cad2sg::render
