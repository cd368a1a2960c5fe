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
#include <vector>

#include "cad2sg/graph/scene.h"
#include "cad2sg/render/cull.h"
#include "cad2sg/render/image.h"

namespace cad2sg::render {

struct RenderSettings {
    /// Back faces of single-sided materials are culled by GL (glTF doubleSided semantics).
    /// Off: every face is drawn, and the backface stage culls nothing.
    bool gl_face_culling = true;
    glm::vec3 background{0.18f, 0.2f, 0.23f};
    /// Depth test GL_LEQUAL instead of GL_LESS: at an exact depth tie the part drawn last wins
    /// instead of the first. Rendering a reference both ways finds the tie pixels, whose colour
    /// depends on the draw order only (bench --compare-to none reports them apart).
    bool ties_to_last = false;
    /// Reverse-Z (default): the GL draws with reversed_z_projection and glClipControl
    /// GL_ZERO_TO_ONE, depth cleared to 0 (far), test GREATER (GEQUAL with ties_to_last), so
    /// window depth 1 is the near plane. Meant for a Framebuffer with DepthFormat::Float32,
    /// whose float keeps the same relative precision at every distance. Off: the classic
    /// convention (clear 1, LESS / LEQUAL, 0 = near), kept to measure what reverse-Z buys
    /// (docs/hard-cases.md). Fixed at construction.
    bool reverse_z = true;
};

struct DrawCounts {
    uint64_t parts = 0;
    uint64_t draw_calls = 0;
    uint64_t triangles = 0;
};

/// Depth planes of a Framebuffer: 32-bit float (for reverse-Z, the default) or 24-bit fixed.
enum class DepthFormat : uint8_t { Float32, Fixed24 };

/// An offscreen render target: an RGBA8 color renderbuffer and a depth + 8-bit stencil texture
/// (GL_DEPTH32F_STENCIL8 or GL_DEPTH24_STENCIL8; the stencil test of thesis 4.3 needs the
/// stencil planes; Hi-Z's compute shader reads the depth as a texture, hiz_gpu.h).
class Framebuffer {
public:
    Framebuffer(int width, int height, DepthFormat depth = DepthFormat::Float32);
    ~Framebuffer();
    Framebuffer(const Framebuffer&) = delete;
    Framebuffer& operator=(const Framebuffer&) = delete;
    void bind() const;
    [[nodiscard]] Image read() const;
    /// Copies this framebuffer's color into the framebuffer currently bound for drawing.
    void blit_to_bound() const;
    [[nodiscard]] int width() const { return width_; }
    [[nodiscard]] int height() const { return height_; }

private:
    int width_, height_;
    uint32_t fbo_ = 0, color_ = 0, depth_ = 0;
};

/// What a box query counts (thesis 3.3): `SamplesPassed` = GL_SAMPLES_PASSED (the pixel count
/// of NV_occlusion_query), `AnySamples` = GL_ANY_SAMPLES_PASSED_CONSERVATIVE (a boolean, the
/// successor of HP_occlusion_test; "conservative" lets the GL answer from coarse tiles).
enum class QueryKind : uint8_t { SamplesPassed, AnySamples };

/// A ticket for a query issued by SceneRenderer::query_boxes; valid until the next begin_frame.
using QueryTicket = uint32_t;


class SceneRenderer {
public:
    /// Uploads every mesh of `s` (kept by reference: `s` must outlive the renderer).
    /// Throws RenderError if shaders fail to build.
    explicit SceneRenderer(const Scene& s, RenderSettings settings = {});
    ~SceneRenderer();
    SceneRenderer(const SceneRenderer&) = delete;
    SceneRenderer& operator=(const SceneRenderer&) = delete;

    /// Clears the bound framebuffer (viewport f.width x f.height) and draws `parts`
    /// (Geometry node ids) seen from `f.camera`: begin_frame + draw_parts + end_frame.
    DrawCounts draw_frame(const FrameContext& f, std::span<const uint32_t> parts);

    // --- The incremental frame API: culling traversals draw between queries (issue 12 §1).
    /// Clears color, depth and stencil of the bound framebuffer, sets the viewport and the
    /// draw state of `f`. Resets the query pool (earlier tickets become invalid).
    void begin_frame(const FrameContext& f);
    /// Draws the opaque primitives of `parts` now (sorted by the draw key inside the call:
    /// distance bucket, material, mesh), and defers the transparent ones to end_frame, which
    /// draws them back to front: transparent parts never write depth, so they never occlude a
    /// later query. A part counts once per frame in DrawCounts::parts however often passed.
    DrawCounts draw_parts(const FrameContext& f, std::span<const uint32_t> parts);
    /// Draws the deferred transparent primitives and restores the GL state.
    DrawCounts end_frame(const FrameContext& f);

    /// Draws `boxes` (world AABBs; already inflated by the caller, see inflate_query_box)
    /// camera-relative like the geometry, with color, depth and stencil writes off, the depth
    /// test "nearer or equal" (GL_GEQUAL under reverse-Z, GL_LEQUAL otherwise) and face culling off, all under ONE query of `kind` (several boxes =
    /// a multiquery, Mattausch et al. 2008). Does not wait. Returns the ticket.
    QueryTicket query_boxes(const FrameContext& f, std::span<const Aabb> boxes, QueryKind kind);
    /// query_boxes for oriented boxes (already inflated, see inflate_query_obb): each drawn as
    /// its local box under its world matrix, camera-relative.
    QueryTicket query_oriented_boxes(const FrameContext& f, std::span<const OrientedBox> boxes, QueryKind kind);
    /// True when the result of `t` can be read without waiting.
    [[nodiscard]] bool query_ready(QueryTicket t);
    /// The query's result (samples passed, or 0/1 for AnySamples); waits for the GL if needed.
    [[nodiscard]] uint64_t query_result(QueryTicket t);
    /// Queries issued since begin_frame.
    [[nodiscard]] uint64_t queries_issued() const;

    /// Stencil test (thesis 4.3): clears the stencil inside `rect` (window pixels
    /// [x0,x1) x [y0,y1)), draws `box` like a query box with the stencil op REPLACE(1) on depth
    /// pass, reads the stencil of `rect` back and returns the count of set pixels. Synchronous.
    /// `mask`, if given, receives the rectangle's stencil (rows bottom to top, 0 or 1).
    [[nodiscard]] uint64_t stencil_box_pixels(const FrameContext& f, const Aabb& box, int x0, int y0, int x1,
                                              int y1, std::vector<uint8_t>* mask = nullptr);
    /// The same for an oriented box, drawn as query_oriented_boxes draws it.
    [[nodiscard]] uint64_t stencil_box_pixels(const FrameContext& f, const OrientedBox& box, int x0, int y0, int x1,
                                              int y1, std::vector<uint8_t>* mask = nullptr);
    /// Reads the depth of window pixels [x, x+w) x [y, y+h) of the bound framebuffer as floats
    /// in [0,1], rows bottom to top (GL order), into `out` (w*h values). Waits for the GL.
    /// The values are the GL's: 1 = near plane, 0 = far / cleared when depth_reversed(); the
    /// CPU convention (0 = near) is 1 - value then.
    void read_depth(int x, int y, int w, int h, float* out);
    /// True when this renderer draws with reverse-Z (RenderSettings::reverse_z): the depth
    /// buffer holds 1 at the near plane and 0 at the far plane (clear value 0), and "nearer"
    /// means a greater depth. Consumers of GL depth (zread, Hi-Z) convert with it.
    [[nodiscard]] bool depth_reversed() const { return settings_.reverse_z; }

    /// Id pass of the oracle: draws the opaque primitives of `parts` into the bound R32UI
    /// target with the depth test (GL_GREATER / GL_LESS by depth_reversed(), depth cleared by the
    /// caller to 0 / 1), each fragment writing
    /// the index of its part in `parts` plus 1. Transparent primitives are skipped.
    DrawCounts draw_ids(const FrameContext& f, std::span<const uint32_t> parts);
    /// Draws every primitive of part `node` under one GL_ANY_SAMPLES_PASSED query with color
    /// and depth writes off and the strict "nearer" depth test (the oracle's test of transparent parts
    /// against the opaque depth). Returns the ticket (query_result: 0 or 1).
    QueryTicket query_part(const FrameContext& f, uint32_t node);
    void set_ties_to_last(bool on) { settings_.ties_to_last = on; }
    /// True when part `node` has a transparent primitive (opacity < 0.999).
    [[nodiscard]] bool has_transparency(uint32_t node) const;
    /// Depth-complexity pass: draws `parts` into the bound framebuffer (viewport f.width x
    /// f.height, not cleared) with the depth test, depth writes and face culling off and
    /// additive blending, every fragment writing 1.0 to every channel; state restored after.
    DrawCounts draw_counting(const FrameContext& f, std::span<const uint32_t> parts);
    [[nodiscard]] const RenderSettings& settings() const { return settings_; }
    [[nodiscard]] const Scene& scene() const;
    void set_gl_face_culling(bool on) { settings_.gl_face_culling = on; }

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
    RenderSettings settings_;
};

/// Blocks until GL has finished all work (glFinish): frame timings are bounded by it.
void gl_finish();
/// Binds the default framebuffer (a window's) for drawing and reading.
void bind_default_framebuffer();

/// The box a query draws for `box` seen from `eye` with vertical field of view `fov_y_deg` in a
/// viewport `height_px` high: `box` grown on every side by
///   delta = 2^-16 * (D + O) + 0.5 * D * 2 tan(fov/2) / height_px,
/// D = the largest |corner - eye| (max norm), O = `origin_spread` (the largest distance of a
/// geometry descendant's world origin from the box, see SceneRenderer's camera-relative
/// matrices). Why this is enough (conservative queries): a part's vertices lie inside `box`
/// in exact arithmetic; GL sees them as float(rot * (W - eye)) * v, whose rounding error is a
/// few float ulps (2^-24) of |W_lin v| + |t - eye| <= 2 D + O, and the box corners as
/// float(corner - eye) with an error of one ulp of D. 2^-16 is 2^8 such ulps. The second term
/// keeps half a pixel between the silhouettes at the box's farthest depth, so sub-pixel vertex
/// snapping (1/256 px on llvmpipe, 1/16 px at worst on GPUs) and the rasterizer's tie rules
/// cannot drop a pixel the part covers. Depth: the query's "nearer or equal" test and a polygon
/// offset of 4 depth units toward the eye (+4 under reverse-Z; a float depth buffer's unit is
/// 2^-23 of the primitive's largest depth, so the offset is relative, as the error is) keep the box's depth at or in front of the part's at every pixel.
/// Checked by the runner test QueryBoxes.InflationCoversEveryPixelOfThePart.
[[nodiscard]] Aabb inflate_query_box(const Aabb& box, const glm::dvec3& eye, double origin_spread,
                                     double fov_y_deg, int height_px);
/// The oriented query box of a node's own box `local` under its world matrix `world`, grown so
/// that it holds every point within inflate_query_box's delta (taken for the world AABB of
/// the oriented box) of the node's geometry: in the local frame by delta * ||L^-1||_F on each
/// side (L = the linear part of `world`; the Frobenius norm bounds 1 / the smallest singular
/// value, so a world offset of delta is at most that much in local units, whatever the
/// scale or shear). Its corners are rounded like the part's vertices (a float matrix times a
/// float point), so the same 2^-16 margin covers them. Returns false, and leaves `out`, when
/// the box is empty or L is (nearly) singular or not finite: test the world AABB then.
[[nodiscard]] bool inflate_query_obb(const Aabb& local, const glm::dmat4& world, const glm::dvec3& eye,
                                     double origin_spread, double fov_y_deg, int height_px, OrientedBox& out);

}  // namespace cad2sg::render
