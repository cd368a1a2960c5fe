#pragma once
/// Depth complexity: how many surfaces lie under each pixel, measured from a set of views.
///
/// Every part is drawn with the depth test and face culling off and additive blending of 1.0
/// into an R32F render target (exact counts up to 2^24), then read back. Per view: the mean
/// over covered pixels (count > 0), the mean over all pixels, the maximum and the covered
/// fraction; over the views: their means. A closed box seen from outside counts 2 where it
/// covers (front and back face), k nested closed boxes 2k.
#include <glm/glm.hpp>

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "cad2sg/graph/scene.h"
#include "cad2sg/render/camera.h"
#include "cad2sg/render/cull.h"

namespace cad2sg::render {

class SceneRenderer;

/// Per-pixel surface counts of one view, rows top to bottom (as Image).
struct CountImage {
    int width = 0;
    int height = 0;
    std::vector<uint32_t> counts;
    [[nodiscard]] uint32_t at(int x, int y) const { return counts[size_t(y) * size_t(width) + size_t(x)]; }
};

struct DepthComplexityView {
    Camera camera;
    double mean_covered = 0.0;   ///< mean count over pixels with count > 0 (0 if none)
    double mean_all = 0.0;       ///< mean count over every pixel of the view
    uint32_t max = 0;
    double coverage = 0.0;       ///< covered pixels / all pixels
    uint64_t covered_pixels = 0;
    uint64_t triangles = 0;      ///< triangles drawn for the view
};

struct DepthComplexityResult {
    std::string gl_description;  ///< empty when measured in a caller's context
    int width = 0, height = 0;
    std::vector<DepthComplexityView> views;
    double mean_covered = 0.0;   ///< mean over views of mean_covered (the usual "depth complexity")
    double mean_all = 0.0;       ///< mean over views of mean_all
    uint32_t max = 0;            ///< max over views
    double coverage = 0.0;       ///< mean over views
};

struct DepthComplexityOptions {
    int views = 8;               ///< cameras at u = i / views on the orbit (CameraPath::orbit)
    int width = 256;
    int height = 192;
    glm::dvec3 up{0.0, 1.0, 0.0};
    int egl_device = -1;         ///< as HeadlessOptions::egl_device
    /// Optional: view-frustum culling before counting (never changes the counts: parts outside
    /// the frustum add nothing). Off by default.
    bool frustum_cull = false;
};

/// Counts surfaces per pixel in the current GL context (reuses a SceneRenderer's meshes).
class DepthComplexityCounter {
public:
    /// `r` must outlive the counter. Throws RenderError if the R32F target cannot be made.
    DepthComplexityCounter(SceneRenderer& r, int width, int height);
    ~DepthComplexityCounter();
    DepthComplexityCounter(const DepthComplexityCounter&) = delete;
    DepthComplexityCounter& operator=(const DepthComplexityCounter&) = delete;

    /// Draws `parts` (Geometry node ids) seen from `f` and returns the counts. `f.width` and
    /// `f.height` must be the counter's size. `triangles`, if given, receives the triangles drawn.
    [[nodiscard]] CountImage count(const FrameContext& f, std::span<const uint32_t> parts,
                                   uint64_t* triangles = nullptr);
    [[nodiscard]] int width() const { return width_; }
    [[nodiscard]] int height() const { return height_; }

private:
    SceneRenderer& renderer_;
    int width_, height_;
    uint32_t fbo_ = 0, color_ = 0;
};

/// Statistics of one count image (camera left default).
[[nodiscard]] DepthComplexityView summarize_counts(const CountImage& img);
/// Averages `views` into a result (width/height/gl_description left to the caller).
[[nodiscard]] DepthComplexityResult combine_views(std::vector<DepthComplexityView> views);

/// The default view set: `views` cameras evenly spaced on CameraPath::orbit(bounds, up).
[[nodiscard]] std::vector<Camera> orbit_views(const Aabb& bounds, const glm::dvec3& up, int views);

/// Measures `s` from `cameras` in the current context with `r` (clip planes are fitted to the
/// scene bounds when a camera's are 0).
[[nodiscard]] DepthComplexityResult measure_depth_complexity(const Scene& s, SceneRenderer& r,
                                                             std::span<const Camera> cameras, int width,
                                                             int height, bool frustum_cull = false);
/// Creates a headless context and measures `s` from opt.views orbit views: what `cad2sg depth`
/// and `cad2sg samples --describe` report. Throws RenderError (no context), UsageError
/// (views < 1 or bad size).
[[nodiscard]] DepthComplexityResult measure_depth_complexity(const Scene& s,
                                                             const DepthComplexityOptions& opt = {});

}  // namespace cad2sg::render
