#pragma once
/// Draws a Scene's parts with OpenGL 4.5 (a current context is required by everything here).
///
/// Meshes are uploaded once into one vertex and one index buffer (each unique mesh a range;
/// every instance draws the same range with glDrawElementsBaseVertex). One draw per
/// (part, primitive), headlight shading with the primitive's material base color (the node's
/// material_override wins). Matrices are composed in double relative to the eye and only then
/// converted to float (camera-relative rendering: parts 1e6 m from the origin do not jitter).
/// Draws are sorted front to back in distance buckets (factor 2 per bucket), by material and
/// mesh inside a bucket; the order depends only on the node and the camera, so dropping a
/// culled node never reorders the others (conservative culling stays pixel-exact).
/// Negative-determinant world matrices flip glFrontFace for their draws.
#include <glm/glm.hpp>

#include <cstdint>
#include <memory>
#include <span>

#include "cad2sg/graph/scene.h"
#include "cad2sg/render/cull.h"
#include "cad2sg/render/image.h"

namespace cad2sg::render {

struct RenderSettings {
    /// Back faces of single-sided materials are culled by GL (glTF doubleSided semantics).
    /// Off: every face is drawn, and the backface stage culls nothing.
    bool gl_face_culling = true;
    glm::vec3 background{0.18f, 0.2f, 0.23f};
};

struct DrawCounts {
    uint64_t parts = 0;
    uint64_t draw_calls = 0;
    uint64_t triangles = 0;
};

/// An offscreen render target: RGBA8 color and 24-bit depth renderbuffers.
class Framebuffer {
public:
    Framebuffer(int width, int height);
    ~Framebuffer();
    Framebuffer(const Framebuffer&) = delete;
    Framebuffer& operator=(const Framebuffer&) = delete;
    void bind() const;
    [[nodiscard]] Image read() const;
    [[nodiscard]] int width() const { return width_; }
    [[nodiscard]] int height() const { return height_; }

private:
    int width_, height_;
    uint32_t fbo_ = 0, color_ = 0, depth_ = 0;
};

class SceneRenderer {
public:
    /// Uploads every mesh of `s` (kept by reference: `s` must outlive the renderer).
    /// Throws RenderError if shaders fail to build.
    explicit SceneRenderer(const Scene& s, RenderSettings settings = {});
    ~SceneRenderer();
    SceneRenderer(const SceneRenderer&) = delete;
    SceneRenderer& operator=(const SceneRenderer&) = delete;

    /// Clears the bound framebuffer (viewport f.width x f.height) and draws `parts`
    /// (Geometry node ids) seen from `f.camera`.
    DrawCounts draw_frame(const FrameContext& f, std::span<const uint32_t> parts);
    /// Depth-complexity pass: draws `parts` into the bound framebuffer (viewport f.width x
    /// f.height, not cleared) with the depth test, depth writes and face culling off and
    /// additive blending, every fragment writing 1.0 to every channel; state restored after.
    DrawCounts draw_counting(const FrameContext& f, std::span<const uint32_t> parts);
    [[nodiscard]] const RenderSettings& settings() const { return settings_; }
    void set_gl_face_culling(bool on) { settings_.gl_face_culling = on; }

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
    RenderSettings settings_;
};

/// Blocks until GL has finished all work (glFinish): frame timings are bounded by it.
void gl_finish();

}  // namespace cad2sg::render
