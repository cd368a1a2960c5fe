#include <epoxy/gl.h>
// (epoxy first: it must precede any other GL header)
#include "cad2sg/render/depth_complexity.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "cad2sg/graph/errors.h"
#include "cad2sg/render/camera_path.h"
#include "cad2sg/render/context.h"
#include "cad2sg/render/errors.h"
#include "cad2sg/render/frame_runner.h"
#include "cad2sg/render/renderer.h"

namespace cad2sg::render {

DepthComplexityCounter::DepthComplexityCounter(SceneRenderer& r, int width, int height)
    : renderer_(r), width_(width), height_(height) {
    if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
        throw RenderError(fmt::format("depth-complexity target {}x{} is out of range", width, height));
    glCreateFramebuffers(1, &fbo_);
    glCreateRenderbuffers(1, &color_);
    glNamedRenderbufferStorage(color_, GL_R32F, width, height);
    glNamedFramebufferRenderbuffer(fbo_, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_);
    const GLenum st = glCheckNamedFramebufferStatus(fbo_, GL_FRAMEBUFFER);
    if (st != GL_FRAMEBUFFER_COMPLETE) {
        glDeleteFramebuffers(1, &fbo_);
        glDeleteRenderbuffers(1, &color_);
        throw RenderError(fmt::format("R32F depth-complexity target {}x{} incomplete (status 0x{:x})", width,
                                      height, st));
    }
}

DepthComplexityCounter::~DepthComplexityCounter() {
    glDeleteFramebuffers(1, &fbo_);
    glDeleteRenderbuffers(1, &color_);
}

CountImage DepthComplexityCounter::count(const FrameContext& f, std::span<const uint32_t> parts,
                                         uint64_t* triangles) {
    if (f.width != width_ || f.height != height_)
        throw RenderError(fmt::format("depth-complexity frame {}x{} does not match the target {}x{}", f.width,
                                      f.height, width_, height_));
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    const GLfloat zero[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    glClearNamedFramebufferfv(fbo_, GL_COLOR, 0, zero);
    const DrawCounts dc = renderer_.draw_counting(f, parts);
    if (triangles) *triangles = dc.triangles;

    std::vector<float> tmp(size_t(width_) * size_t(height_));
    glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, width_, height_, GL_RED, GL_FLOAT, tmp.data());
    if (glGetError() != GL_NO_ERROR) throw RenderError("reading the depth-complexity target back failed");
    CountImage img{width_, height_, std::vector<uint32_t>(tmp.size())};
    const size_t row = size_t(width_);
    for (int y = 0; y < height_; ++y) {  // GL rows are bottom-up
        const float* src = &tmp[size_t(height_ - 1 - y) * row];
        uint32_t* dst = &img.counts[size_t(y) * row];
        for (size_t x = 0; x < row; ++x) dst[x] = uint32_t(std::lround(std::max(0.0f, src[x])));
    }
    return img;
}

DepthComplexityView summarize_counts(const CountImage& img) {
    DepthComplexityView v;
    uint64_t sum = 0;
    for (uint32_t c : img.counts) {
        sum += c;
        v.max = std::max(v.max, c);
        if (c > 0) ++v.covered_pixels;
    }
    const double all = double(img.counts.size());
    v.mean_all = all > 0 ? double(sum) / all : 0.0;
    v.mean_covered = v.covered_pixels > 0 ? double(sum) / double(v.covered_pixels) : 0.0;
    v.coverage = all > 0 ? double(v.covered_pixels) / all : 0.0;
    return v;
}

DepthComplexityResult combine_views(std::vector<DepthComplexityView> views) {
    DepthComplexityResult r;
    r.views = std::move(views);
    if (r.views.empty()) return r;
    for (const auto& v : r.views) {
        r.mean_covered += v.mean_covered;
        r.mean_all += v.mean_all;
        r.coverage += v.coverage;
        r.max = std::max(r.max, v.max);
    }
    const double n = double(r.views.size());
    r.mean_covered /= n;
    r.mean_all /= n;
    r.coverage /= n;
    return r;
}

std::vector<Camera> orbit_views(const Aabb& bounds, const glm::dvec3& up, int views) {
    if (views < 1) throw UsageError(fmt::format("depth complexity: views must be at least 1 (got {})", views));
    const CameraPath path = CameraPath::orbit(bounds, up);
    std::vector<Camera> cams;
    cams.reserve(size_t(views));
    // The orbit is closed (u = 0 and u = 1 coincide): views at i / views, none repeated.
    for (int i = 0; i < views; ++i) cams.push_back(path.sample(double(i) / double(views)));
    return cams;
}

DepthComplexityResult measure_depth_complexity(const Scene& s, SceneRenderer& r, std::span<const Camera> cameras,
                                               int width, int height, bool frustum_cull) {
    DepthComplexityCounter counter(r, width, height);
    const Aabb bounds = s.empty() ? Aabb{} : s.world_bounds[0];
    // The frame runner culls only (no renderer): its drawn() list is the frame's parts.
    FrameRunner runner(s, nullptr, frustum_cull ? "vfc" : "none");
    std::vector<DepthComplexityView> views;
    views.reserve(cameras.size());
    for (const Camera& cam0 : cameras) {
        const Camera cam = with_clip_planes(cam0, bounds);
        const FrameContext fc = FrameContext::make(s, cam, width, height);
        (void)runner.run(fc);
        uint64_t tris = 0;
        const CountImage img = counter.count(fc, runner.drawn(), &tris);
        DepthComplexityView v = summarize_counts(img);
        v.camera = cam;
        v.triangles = tris;
        spdlog::debug("depth complexity view {}: {:.3f} covered, {:.3f} all, max {}", views.size(), v.mean_covered,
                      v.mean_all, v.max);
        views.push_back(v);
    }
    DepthComplexityResult res = combine_views(std::move(views));
    res.width = width;
    res.height = height;
    return res;
}

DepthComplexityResult measure_depth_complexity(const Scene& s, const DepthComplexityOptions& opt) {
    if (opt.width <= 0 || opt.height <= 0 || opt.width > 16384 || opt.height > 16384)
        throw UsageError(fmt::format("depth complexity: size {}x{} is out of range", opt.width, opt.height));
    const Aabb bounds = s.empty() ? Aabb{} : s.world_bounds[0];
    const std::vector<Camera> cams = orbit_views(bounds, opt.up, opt.views);
    const std::unique_ptr<GlContext> ctx = create_headless_context({opt.egl_device});
    DepthComplexityResult res;
    {
        SceneRenderer renderer(s);
        res = measure_depth_complexity(s, renderer, cams, opt.width, opt.height, opt.frustum_cull);
    }
    res.gl_description = ctx->description();
    return res;
}

}  // namespace cad2sg::render
