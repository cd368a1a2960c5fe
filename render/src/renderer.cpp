#include <epoxy/gl.h>
// (epoxy first: it must precede any other GL header)
#include "cad2sg/render/renderer.h"

#include <fmt/format.h>
#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <cmath>

#include "cad2sg/render/camera.h"
#include "cad2sg/render/errors.h"
#include "gl_mesh_buffers.h"
#include "gl_program.h"

namespace cad2sg::render {
namespace {


// Headlight: the light sits at the eye (eye space origin). abs(): vertex normals of CAD
// tessellations may disagree with the winding; both sides are lit alike.
constexpr const char* kFragmentShader = R"(#version 450 core
in vec3 v_position;
in vec3 v_normal;
layout(location = 3) uniform vec4 u_color;
out vec4 o_color;
void main() {
    vec3 n = normalize(v_normal);
    vec3 l = normalize(-v_position);
    float d = abs(dot(n, l));
    vec3 c = u_color.rgb * (0.2 + 0.8 * d);
    o_color = vec4(pow(c, vec3(1.0 / 2.2)), u_color.a);
}
)";

// Counting pass: positions only, every fragment adds 1 (additive blending, no depth test).
constexpr const char* kCountVertexShader = R"(#version 450 core
layout(location = 0) in vec3 a_position;
layout(location = 0) uniform mat4 u_model_view;
layout(location = 1) uniform mat4 u_projection;
void main() { gl_Position = u_projection * (u_model_view * vec4(a_position, 1.0)); }
)";
constexpr const char* kCountFragmentShader = R"(#version 450 core
out vec4 o_color;
void main() { o_color = vec4(1.0); }
)";

// Query boxes: unit-cube corners (0/1) mapped to the camera-relative box [u_lo, u_hi]; mix()
// returns u_lo and u_hi exactly for 0 and 1. No color output (color writes are off).
constexpr const char* kBoxVertexShader = R"(#version 450 core
layout(location = 0) in vec3 a_corner;
layout(location = 0) uniform mat4 u_view_rotation;
layout(location = 1) uniform mat4 u_projection;
layout(location = 2) uniform vec3 u_lo;
layout(location = 3) uniform vec3 u_hi;
layout(location = 4) uniform mat4 u_frame;  // identity for world AABBs; camera-relative world matrix for oriented boxes
void main() { gl_Position = u_projection * (u_view_rotation * (u_frame * vec4(mix(u_lo, u_hi, a_corner), 1.0))); }
)";
constexpr const char* kBoxFragmentShader = R"(#version 450 core
void main() {}
)";

// Oracle id pass: every fragment writes its part's node id + 1 (0 = background).
constexpr const char* kIdFragmentShader = R"(#version 450 core
layout(location = 4) uniform uint u_id;
out uint o_id;
void main() { o_id = u_id; }
)";

struct Draw {
    uint64_t key;
    uint32_t node;
    uint32_t prim;
};

}  // namespace

struct SceneRenderer::Impl {
    const Scene& scene;
    GLuint program = 0, count_program = 0;
    detail::MeshBuffers mesh;  // every mesh, one range each
    GLuint box_program = 0, box_vao = 0, box_vbo = 0, box_ibo = 0, id_program = 0;
    std::vector<uint8_t> transparent_part;  // per node: has a transparent primitive
    std::vector<Draw> draws;
    std::vector<Draw> deferred;  // transparent draws of this frame, drawn by end_frame
    std::vector<uint32_t> counted_stamp;  // per node: frame stamp when counted in DrawCounts::parts
    uint32_t frame_stamp = 0;
    // A GL query object keeps the target of its first glBeginQuery: one pool per target.
    // Ticket = pool << 30 | index.
    static constexpr int kPools = 3;  // SamplesPassed, AnySamples (conservative), exact any-samples
    std::vector<GLuint> query_pool[kPools];
    size_t pool_used[kPools] = {0, 0, 0};
    size_t queries_used = 0;
    Material default_material;

    bool reversed = true;  // RenderSettings::reverse_z, fixed at construction

    explicit Impl(const Scene& s, bool reverse_z) : scene(s), reversed(reverse_z) {}

    /// The depth test that passes fragments nearer than the stored depth (`or_equal`: or as
    /// near): GREATER / GEQUAL under reverse-Z (1 = near), LESS / LEQUAL otherwise (0 = near).
    GLenum nearer(bool or_equal) const {
        return reversed ? (or_equal ? GL_GEQUAL : GL_GREATER) : (or_equal ? GL_LEQUAL : GL_LESS);
    }
    /// Clip-space depth range of the convention: [0, w] under reverse-Z, [-w, w] otherwise.
    /// Global context state; set before every pass (other code in the process may change it).
    void set_clip_control() const {
        glClipControl(GL_LOWER_LEFT, reversed ? GL_ZERO_TO_ONE : GL_NEGATIVE_ONE_TO_ONE);
    }
    /// The projection the GL draws with: f.projection (CPU convention) or its reverse-Z twin
    /// (same x, y, w rows: both rasterize and clip alike; camera.h states the conventions).
    glm::mat4 gl_projection(const FrameContext& f) const {
        if (!reversed) return glm::mat4(f.projection);
        return glm::mat4(reversed_z_projection(f.camera, double(f.width) / double(std::max(f.height, 1))));
    }
    ~Impl() {
        if (program) glDeleteProgram(program);
        if (count_program) glDeleteProgram(count_program);
        if (box_program) glDeleteProgram(box_program);
        if (id_program) glDeleteProgram(id_program);
        if (box_vao) glDeleteVertexArrays(1, &box_vao);
        if (box_vbo) glDeleteBuffers(1, &box_vbo);
        if (box_ibo) glDeleteBuffers(1, &box_ibo);
        for (auto& p : query_pool)
            if (!p.empty()) glDeleteQueries(GLsizei(p.size()), p.data());
    }

    void build_box() {
        box_program = link(kBoxVertexShader, kBoxFragmentShader);
        const float corners[24] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1};
        const uint32_t tris[36] = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4,
                                   3, 7, 6, 3, 6, 2, 0, 4, 7, 0, 7, 3, 1, 2, 6, 1, 6, 5};
        glCreateVertexArrays(1, &box_vao);
        glCreateBuffers(1, &box_vbo);
        glCreateBuffers(1, &box_ibo);
        glNamedBufferStorage(box_vbo, sizeof corners, corners, 0);
        glNamedBufferStorage(box_ibo, sizeof tris, tris, 0);
        glVertexArrayVertexBuffer(box_vao, 0, box_vbo, 0, 3 * sizeof(float));
        glVertexArrayElementBuffer(box_vao, box_ibo);
        glEnableVertexArrayAttrib(box_vao, 0);
        glVertexArrayAttribFormat(box_vao, 0, 3, GL_FLOAT, GL_FALSE, 0);
        glVertexArrayAttribBinding(box_vao, 0, 0);
    }

    /// Sets the state of query-box drawing: no color/depth/stencil writes, depth test "nearer
    /// or equal" (GEQUAL under reverse-Z), no face culling, polygon offset toward the eye
    /// (see inflate_query_box): +4 units under reverse-Z, where larger depth is nearer.
    void begin_boxes(const FrameContext& f) {
        set_clip_control();
        glUseProgram(box_program);
        glBindVertexArray(box_vao);
        glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
        glDepthMask(GL_FALSE);
        glStencilMask(0);
        glEnable(GL_DEPTH_TEST);
        glDepthFunc(nearer(true));
        glDisable(GL_CULL_FACE);
        glDisable(GL_BLEND);
        glEnable(GL_POLYGON_OFFSET_FILL);
        glPolygonOffset(reversed ? 1.0f : -1.0f, reversed ? 4.0f : -4.0f);
        glUniformMatrix4fv(0, 1, GL_FALSE, glm::value_ptr(glm::mat4(view_rotation(f.camera))));
        glUniformMatrix4fv(1, 1, GL_FALSE, glm::value_ptr(gl_projection(f)));
        reset_frame();
    }
    /// An oriented box: its corners about its own centre under the camera-relative world
    /// matrix (the centre carried to the world and the eye subtracted in double, then float,
    /// as model_view does for the parts), so the floats are of the box's size, not of its
    /// distance from its frame's origin (a group far from its own origin, or a world AABB as
    /// {box, identity} in a multiquery). Leaves u_frame set: callers reset it (see box_query).
    void draw_oriented_box(const FrameContext& f, const OrientedBox& b) {
        const glm::dvec3 c = 0.5 * (b.local.min + b.local.max), half = 0.5 * (b.local.max - b.local.min);
        glm::dmat4 w = b.world;
        w[3] = glm::dvec4(glm::dvec3(b.world * glm::dvec4(c, 1.0)) - f.camera.eye, 1.0);
        glUniformMatrix4fv(4, 1, GL_FALSE, glm::value_ptr(glm::mat4(w)));
        const glm::vec3 lo(-half), hi(half);
        glUniform3f(2, lo.x, lo.y, lo.z);
        glUniform3f(3, hi.x, hi.y, hi.z);
        glDrawElements(GL_TRIANGLES, 36, GL_UNSIGNED_INT, nullptr);
    }
    void reset_frame() { glUniformMatrix4fv(4, 1, GL_FALSE, glm::value_ptr(glm::mat4(1.0f))); }
    void draw_box(const FrameContext& f, const Aabb& b) {
        const glm::vec3 lo(b.min - f.camera.eye), hi(b.max - f.camera.eye);
        glUniform3f(2, lo.x, lo.y, lo.z);
        glUniform3f(3, hi.x, hi.y, hi.z);
        glDrawElements(GL_TRIANGLES, 36, GL_UNSIGNED_INT, nullptr);
    }
    void end_boxes() {
        glDisable(GL_POLYGON_OFFSET_FILL);
        glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
        glDepthMask(GL_TRUE);
        glStencilMask(0xff);
        glDepthFunc(nearer(false));
    }

    static GLuint link(const char* vsrc, const char* fsrc) { return detail::link_program("renderer", vsrc, fsrc); }
    void build_program() { program = link(detail::kMeshVertexShader, kFragmentShader); }

    /// Camera-relative model-view of `node`: translate by (world - eye) in double, then rotate.
    glm::dmat4 model_view(uint32_t node, const glm::dmat4& rot, const glm::dvec3& eye) const {
        glm::dmat4 w = scene.world[node];
        w[3] = glm::dvec4(glm::dvec3(w[3]) - eye, 1.0);
        return rot * w;
    }

    void upload() {
        detail::upload_meshes(scene.meshes, {}, mesh);
        transparent_part.assign(scene.node_count(), 0);
        counted_stamp.assign(scene.node_count(), 0);
        for (size_t i = 0; i < scene.node_count(); ++i) {
            if (scene.mesh[i] < 0) continue;
            for (const Primitive& p : scene.meshes[scene.mesh[i]].primitives)
                if (p.index_count > 0 && material_of(uint32_t(i), p).opacity < 0.999f) transparent_part[i] = 1;
        }
    }

    /// Appends the draws of `parts` to `opaque` and `transparent` (unsorted), counting parts.
    void collect(const FrameContext& f, std::span<const uint32_t> parts, std::vector<Draw>& opaque,
                 std::vector<Draw>& transparent, DrawCounts& counts, bool count_once = true) {
        const Scene& s = scene;
        // Sort keys: [transparent:1][distance bucket:7][material:20][mesh:36]; the key depends
        // only on the node and the camera, so culling never reorders the other draws.
        const glm::dvec3 eye = f.camera.eye;
        const double scale = std::max(f.camera.near_clip, 1e-9);
        for (uint32_t node : parts) {
            const int32_t mi = s.mesh[node];
            if (mi < 0) continue;
            const Mesh& m = s.meshes[mi];
            const Aabb& b = s.world_bounds[node];
            const double dist = glm::length(glm::clamp(eye, b.min, b.max) - eye);
            const int bucket = std::clamp(int(std::log2(std::max(dist / scale, 1.0))), 0, 126);
            if (!count_once) {
                ++counts.parts;
            } else if (counted_stamp[node] != frame_stamp) {
                counted_stamp[node] = frame_stamp;
                ++counts.parts;
            }
            for (uint32_t p = 0; p < m.primitives.size(); ++p) {
                const Primitive& pr = m.primitives[p];
                if (pr.index_count == 0) continue;
                const Material& mat = material_of(node, pr);
                const bool is_transparent = mat.opacity < 0.999f;
                // Transparent draws go back to front: invert the bucket.
                const uint64_t bk = is_transparent ? uint64_t(126 - bucket) : uint64_t(bucket);
                const uint64_t mat_key = uint64_t(material_id(node, pr) + 1) & 0xfffff;
                const uint64_t key = (uint64_t(is_transparent) << 63) | (bk << 56) | (mat_key << 36) |
                                     (uint64_t(mi) & 0xfffffffffull);
                (is_transparent ? transparent : opaque).push_back({key, node, p});
            }
        }
    }
    static void sort_draws(std::vector<Draw>& d) {
        std::sort(d.begin(), d.end(), [](const Draw& a, const Draw& b) {
            return a.key != b.key ? a.key < b.key : (a.node != b.node ? a.node < b.node : a.prim < b.prim);
        });
    }
    void draw_range(uint32_t node, const Primitive& pr, DrawCounts& counts) {
        const detail::MeshRange& r = mesh.ranges[scene.mesh[node]];
        glDrawElementsBaseVertex(GL_TRIANGLES, GLsizei(pr.index_count), GL_UNSIGNED_INT,
                                 reinterpret_cast<const void*>((r.first_index + pr.first_index) * sizeof(uint32_t)),
                                 r.base_vertex);
        ++counts.draw_calls;
        counts.triangles += pr.index_count / 3;
    }

    /// Issues sorted draws with the shading program (or the id program: `ids`).
    void issue(const FrameContext& f, const std::vector<Draw>& list, bool face_culling, DrawCounts& counts,
               bool ids = false, bool probe = false) {
        if (list.empty()) return;
        const Scene& s = scene;
        glUseProgram(ids ? id_program : program);
        glBindVertexArray(mesh.vao);
        glUniformMatrix4fv(1, 1, GL_FALSE, glm::value_ptr(gl_projection(f)));
        const glm::dmat4 rot = view_rotation(f.camera);
        const glm::dvec3 eye = f.camera.eye;
        uint32_t last_node = UINT32_MAX;
        int cull_state = -1, front_state = -1, blend_state = -1;
        const Material* last_mat = nullptr;
        for (const Draw& d : list) {
            const Mesh& m = s.meshes[s.mesh[d.node]];
            const Primitive& pr = m.primitives[d.prim];
            if (d.node != last_node) {
                last_node = d.node;
                // Camera-relative: translate by (world - eye) in double, then convert.
                const glm::dmat4 mv = model_view(d.node, rot, eye);
                glUniformMatrix4fv(0, 1, GL_FALSE, glm::value_ptr(glm::mat4(mv)));
                if (ids) {
                    glUniform1ui(4, d.node + 1);
                } else {
                    const glm::mat3 nm = glm::mat3(glm::transpose(glm::inverse(glm::dmat3(mv))));
                    glUniformMatrix3fv(2, 1, GL_FALSE, glm::value_ptr(nm));
                }
                // From the current world matrix (a moving scene may mirror a node).
                const int front = glm::determinant(glm::dmat3(s.world[d.node])) < 0.0 ? 1 : 0;
                if (front != front_state) {
                    glFrontFace(front ? GL_CW : GL_CCW);
                    front_state = front;
                }
            }
            const Material& mat = material_of(d.node, pr);
            if (&mat != last_mat) {
                last_mat = &mat;
                if (!ids) glUniform4f(3, mat.base_color.r, mat.base_color.g, mat.base_color.b, mat.opacity);
                const int cull = face_culling && !mat.double_sided ? 1 : 0;
                if (cull != cull_state) {
                    cull ? glEnable(GL_CULL_FACE) : glDisable(GL_CULL_FACE);
                    cull_state = cull;
                }
                    const int blend = !ids && mat.opacity < 0.999f ? 1 : 0;
                if (blend != blend_state && !probe) {
                    if (blend) {
                        glEnable(GL_BLEND);
                        glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
                        glDepthMask(GL_FALSE);
                    } else {
                        glDisable(GL_BLEND);
                        glDepthMask(GL_TRUE);
                    }
                    blend_state = blend;
                }
            }
            draw_range(d.node, pr, counts);
        }
        if (!probe) glDepthMask(GL_TRUE);
        glDisable(GL_BLEND);
        glFrontFace(GL_CCW);
    }

    /// A free query object of pool `k` and its ticket.
    GLuint next_query(int k, QueryTicket& ticket) {
        std::vector<GLuint>& pool = query_pool[k];
        size_t& used = pool_used[k];
        if (used == pool.size()) {
            const size_t grow = std::max<size_t>(256, pool.size());
            pool.resize(pool.size() + grow);
            glGenQueries(GLsizei(grow), pool.data() + used);
        }
        ticket = QueryTicket((uint32_t(k) << 30) | uint32_t(used));
        ++queries_used;
        return pool[used++];
    }
    GLuint query_of(QueryTicket t) const { return query_pool[t >> 30].at(t & 0x3fffffffu); }

    const Material& material_of(uint32_t node, const Primitive& p) const {
        int32_t m = scene.material_override[node] >= 0 ? scene.material_override[node] : p.material;
        if (m >= 0 && size_t(m) < scene.materials.size()) return scene.materials[m];
        return default_material;
    }
    int32_t material_id(uint32_t node, const Primitive& p) const {
        int32_t m = scene.material_override[node] >= 0 ? scene.material_override[node] : p.material;
        return (m >= 0 && size_t(m) < scene.materials.size()) ? m : -1;
    }
};

SceneRenderer::SceneRenderer(const Scene& s, RenderSettings settings)
    : impl_(std::make_unique<Impl>(s, settings.reverse_z)), settings_(settings) {
    impl_->build_program();
    impl_->upload();
}

SceneRenderer::~SceneRenderer() = default;

DrawCounts SceneRenderer::draw_frame(const FrameContext& f, std::span<const uint32_t> parts) {
    begin_frame(f);
    DrawCounts c = draw_parts(f, parts);
    const DrawCounts t = end_frame(f);
    c.draw_calls += t.draw_calls;
    c.triangles += t.triangles;
    return c;
}

void SceneRenderer::begin_frame(const FrameContext& f) {
    Impl& im = *impl_;
    if (++im.frame_stamp == 0) {  // wrapped: forget every stamp
        std::fill(im.counted_stamp.begin(), im.counted_stamp.end(), 0u);
        im.frame_stamp = 1;
    }
    im.deferred.clear();
    im.queries_used = 0;
    for (size_t& u : im.pool_used) u = 0;
    glViewport(0, 0, f.width, f.height);
    glClearColor(settings_.background.r, settings_.background.g, settings_.background.b, 1.0f);
    im.set_clip_control();
    glClearDepth(im.reversed ? 0.0 : 1.0);  // the far plane's depth
    glClearStencil(0);
    glDepthMask(GL_TRUE);
    glStencilMask(0xff);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glDisable(GL_SCISSOR_TEST);
    glDisable(GL_STENCIL_TEST);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(im.nearer(settings_.ties_to_last));
    glDisable(GL_BLEND);
    glCullFace(GL_BACK);
}

DrawCounts SceneRenderer::draw_parts(const FrameContext& f, std::span<const uint32_t> parts) {
    Impl& im = *impl_;
    DrawCounts counts;
    im.draws.clear();
    im.collect(f, parts, im.draws, im.deferred, counts);
    Impl::sort_draws(im.draws);
    im.issue(f, im.draws, settings_.gl_face_culling, counts);
    return counts;
}

DrawCounts SceneRenderer::end_frame(const FrameContext& f) {
    Impl& im = *impl_;
    DrawCounts counts;
    Impl::sort_draws(im.deferred);
    im.issue(f, im.deferred, settings_.gl_face_culling, counts);
    im.deferred.clear();
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
    glFrontFace(GL_CCW);
    return counts;
}

namespace {
/// One query of `kind` around `draw_all()` (which draws the boxes) in the query-box state.
template <class Impl, class DrawAll>
QueryTicket box_query(Impl& im, const FrameContext& f, QueryKind kind, bool ties_to_last, DrawAll&& draw_all) {
    if (!im.box_program) im.build_box();
    QueryTicket t = 0;
    const GLuint q = im.next_query(kind == QueryKind::SamplesPassed ? 0 : 1, t);
    im.begin_boxes(f);
    const GLenum target = kind == QueryKind::SamplesPassed ? GL_SAMPLES_PASSED : GL_ANY_SAMPLES_PASSED_CONSERVATIVE;
    glBeginQuery(target, q);
    draw_all();
    glEndQuery(target);
    im.end_boxes();
    glDepthFunc(im.nearer(ties_to_last));
    return t;
}
}  // namespace

QueryTicket SceneRenderer::query_boxes(const FrameContext& f, std::span<const Aabb> boxes, QueryKind kind) {
    Impl& im = *impl_;
    return box_query(im, f, kind, settings_.ties_to_last, [&] {
        for (const Aabb& b : boxes) im.draw_box(f, b);
    });
}

QueryTicket SceneRenderer::query_oriented_boxes(const FrameContext& f, std::span<const OrientedBox> boxes,
                                                QueryKind kind) {
    Impl& im = *impl_;
    return box_query(im, f, kind, settings_.ties_to_last, [&] {
        for (const OrientedBox& b : boxes) im.draw_oriented_box(f, b);
        im.reset_frame();
    });
}

QueryTicket SceneRenderer::query_part(const FrameContext& f, uint32_t node) {
    Impl& im = *impl_;
    if (!im.id_program) im.id_program = Impl::link(detail::kMeshVertexShader, kIdFragmentShader);
    std::vector<Draw> all, transparent;
    DrawCounts counts;
    im.collect(f, std::span<const uint32_t>(&node, 1), all, transparent, counts, false);
    all.insert(all.end(), transparent.begin(), transparent.end());
    QueryTicket t = 0;
    const GLuint q = im.next_query(2, t);
    glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
    glDepthMask(GL_FALSE);
    im.set_clip_control();
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(im.nearer(false));
    glDisable(GL_BLEND);
    glBeginQuery(GL_ANY_SAMPLES_PASSED, q);
    im.issue(f, all, settings_.gl_face_culling, counts, /*ids=*/true, /*probe=*/true);
    glEndQuery(GL_ANY_SAMPLES_PASSED);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glDepthMask(GL_TRUE);
    return t;
}

bool SceneRenderer::query_ready(QueryTicket t) {
    GLuint avail = 0;
    glGetQueryObjectuiv(impl_->query_of(t), GL_QUERY_RESULT_AVAILABLE, &avail);
    return avail != 0;
}

uint64_t SceneRenderer::query_result(QueryTicket t) {
    GLuint64 r = 0;
    glGetQueryObjectui64v(impl_->query_of(t), GL_QUERY_RESULT, &r);
    return r;
}

uint64_t SceneRenderer::queries_issued() const { return impl_->queries_used; }

namespace {
/// The stencil test's body around `draw()` (which draws the box in the query-box state).
template <class Impl, class Draw>
uint64_t stencil_pixels(Impl& im, const FrameContext& f, int x0, int y0, int x1, int y1, std::vector<uint8_t>* mask,
                        Draw&& draw) {
    x0 = std::clamp(x0, 0, f.width);
    x1 = std::clamp(x1, 0, f.width);
    y0 = std::clamp(y0, 0, f.height);
    y1 = std::clamp(y1, 0, f.height);
    if (x1 <= x0 || y1 <= y0) return 0;
    if (!im.box_program) im.build_box();
    glEnable(GL_SCISSOR_TEST);
    glScissor(x0, y0, x1 - x0, y1 - y0);
    glStencilMask(0xff);
    glClearStencil(0);
    glClear(GL_STENCIL_BUFFER_BIT);
    im.begin_boxes(f);
    glStencilMask(0xff);
    glEnable(GL_STENCIL_TEST);
    glStencilFunc(GL_ALWAYS, 1, 0xff);
    glStencilOp(GL_KEEP, GL_KEEP, GL_REPLACE);  // set where the box passes the depth test
    draw();
    glDisable(GL_STENCIL_TEST);
    im.end_boxes();
    glDisable(GL_SCISSOR_TEST);
    const int w = x1 - x0, h = y1 - y0;
    std::vector<uint8_t> st(size_t(w) * size_t(h));
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(x0, y0, w, h, GL_STENCIL_INDEX, GL_UNSIGNED_BYTE, st.data());
    uint64_t n = 0;
    for (uint8_t v : st) n += v != 0;
    if (mask) *mask = std::move(st);
    return n;
}
}  // namespace

uint64_t SceneRenderer::stencil_box_pixels(const FrameContext& f, const Aabb& box, int x0, int y0, int x1, int y1,
                                           std::vector<uint8_t>* mask) {
    Impl& im = *impl_;
    return stencil_pixels(im, f, x0, y0, x1, y1, mask, [&] { im.draw_box(f, box); });
}

uint64_t SceneRenderer::stencil_box_pixels(const FrameContext& f, const OrientedBox& box, int x0, int y0, int x1,
                                           int y1, std::vector<uint8_t>* mask) {
    Impl& im = *impl_;
    return stencil_pixels(im, f, x0, y0, x1, y1, mask, [&] {
        im.draw_oriented_box(f, box);
        im.reset_frame();
    });
}

void SceneRenderer::read_depth(int x, int y, int w, int h, float* out) {
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    glReadPixels(x, y, w, h, GL_DEPTH_COMPONENT, GL_FLOAT, out);
}

DrawCounts SceneRenderer::draw_ids(const FrameContext& f, std::span<const uint32_t> parts) {
    Impl& im = *impl_;
    if (!im.id_program) im.id_program = Impl::link(detail::kMeshVertexShader, kIdFragmentShader);
    DrawCounts counts;
    im.draws.clear();
    std::vector<Draw> transparent;
    im.collect(f, parts, im.draws, transparent, counts, /*count_once=*/false);
    Impl::sort_draws(im.draws);
    glViewport(0, 0, f.width, f.height);
    im.set_clip_control();
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(im.nearer(false));
    glDisable(GL_BLEND);
    glCullFace(GL_BACK);
    im.issue(f, im.draws, settings_.gl_face_culling, counts, true);
    return counts;
}

const Scene& SceneRenderer::scene() const { return impl_->scene; }

bool SceneRenderer::has_transparency(uint32_t node) const { return impl_->transparent_part[node] != 0; }

DrawCounts SceneRenderer::draw_counting(const FrameContext& f, std::span<const uint32_t> parts) {
    Impl& im = *impl_;
    const Scene& s = im.scene;
    if (!im.count_program) im.count_program = Impl::link(kCountVertexShader, kCountFragmentShader);
    DrawCounts counts;
    glViewport(0, 0, f.width, f.height);
    glDisable(GL_DEPTH_TEST);
    glDepthMask(GL_FALSE);
    glDisable(GL_CULL_FACE);
    glEnable(GL_BLEND);
    glBlendEquation(GL_FUNC_ADD);
    glBlendFunc(GL_ONE, GL_ONE);
    im.set_clip_control();
    glUseProgram(im.count_program);
    glBindVertexArray(im.mesh.vao);
    glUniformMatrix4fv(1, 1, GL_FALSE, glm::value_ptr(im.gl_projection(f)));
    const glm::dmat4 rot = view_rotation(f.camera);
    for (uint32_t node : parts) {
        const int32_t mi = s.mesh[node];
        if (mi < 0) continue;
        const Mesh& m = s.meshes[mi];
        ++counts.parts;
        glUniformMatrix4fv(0, 1, GL_FALSE, glm::value_ptr(glm::mat4(im.model_view(node, rot, f.camera.eye))));
        const detail::MeshRange& r = im.mesh.ranges[mi];
        for (const Primitive& pr : m.primitives) {
            if (pr.index_count == 0) continue;
            glDrawElementsBaseVertex(GL_TRIANGLES, GLsizei(pr.index_count), GL_UNSIGNED_INT,
                                     reinterpret_cast<const void*>((r.first_index + pr.first_index) * sizeof(uint32_t)),
                                     r.base_vertex);
            ++counts.draw_calls;
            counts.triangles += pr.index_count / 3;
        }
    }
    glDisable(GL_BLEND);
    glEnable(GL_DEPTH_TEST);
    glDepthMask(GL_TRUE);
    return counts;
}

Framebuffer::Framebuffer(int width, int height, DepthFormat depth) : width_(width), height_(height) {
    if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
        throw RenderError(fmt::format("framebuffer size {}x{} is out of range", width, height));
    glCreateFramebuffers(1, &fbo_);
    glCreateRenderbuffers(1, &color_);
    glNamedRenderbufferStorage(color_, GL_RGBA8, width, height);
    // Depth + stencil as a texture, not a renderbuffer: Hi-Z's compute shader reads it in place
    // (hiz_gpu.cpp; a renderbuffer would need a copy first). Sampled with texelFetch only.
    glCreateTextures(GL_TEXTURE_2D, 1, &depth_);
    glTextureStorage2D(depth_, 1, depth == DepthFormat::Float32 ? GL_DEPTH32F_STENCIL8 : GL_DEPTH24_STENCIL8, width,
                       height);
    glTextureParameteri(depth_, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTextureParameteri(depth_, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTextureParameteri(depth_, GL_DEPTH_STENCIL_TEXTURE_MODE, GL_DEPTH_COMPONENT);
    glNamedFramebufferRenderbuffer(fbo_, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_);
    glNamedFramebufferTexture(fbo_, GL_DEPTH_STENCIL_ATTACHMENT, depth_, 0);
    const GLenum st = glCheckNamedFramebufferStatus(fbo_, GL_FRAMEBUFFER);
    if (st != GL_FRAMEBUFFER_COMPLETE)
        throw RenderError(fmt::format("framebuffer {}x{} incomplete (status 0x{:x})", width, height, st));
}

Framebuffer::~Framebuffer() {
    glDeleteFramebuffers(1, &fbo_);
    glDeleteRenderbuffers(1, &color_);
    glDeleteTextures(1, &depth_);
}

void Framebuffer::bind() const { glBindFramebuffer(GL_FRAMEBUFFER, fbo_); }

Image Framebuffer::read() const {
    Image img{width_, height_, std::vector<uint8_t>(size_t(width_) * height_ * 4)};
    std::vector<uint8_t> tmp(img.rgba.size());
    glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo_);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, width_, height_, GL_RGBA, GL_UNSIGNED_BYTE, tmp.data());
    const size_t row = size_t(width_) * 4;
    for (int y = 0; y < height_; ++y)  // GL rows are bottom-up, PNG rows top-down
        std::copy_n(&tmp[size_t(height_ - 1 - y) * row], row, &img.rgba[size_t(y) * row]);
    return img;
}

void Framebuffer::blit_to_bound() const {
    GLint draw = 0;
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &draw);
    glBlitNamedFramebuffer(fbo_, GLuint(draw), 0, 0, width_, height_, 0, 0, width_, height_, GL_COLOR_BUFFER_BIT,
                           GL_NEAREST);
}

void gl_finish() { glFinish(); }

void bind_default_framebuffer() { glBindFramebuffer(GL_FRAMEBUFFER, 0); }

namespace {
/// inflate_query_box's delta for a world box.
double query_box_delta(const Aabb& box, const glm::dvec3& eye, double origin_spread, double fov_y_deg, int height_px) {
    const glm::dvec3 far = glm::max(glm::abs(box.min - eye), glm::abs(box.max - eye));
    const double d = std::max({far.x, far.y, far.z});
    const double pixel = 2.0 * std::tan(glm::radians(fov_y_deg) * 0.5) / double(std::max(height_px, 1));
    return std::ldexp(d + origin_spread, -16) + 0.5 * d * pixel;
}
}  // namespace

Aabb inflate_query_box(const Aabb& box, const glm::dvec3& eye, double origin_spread, double fov_y_deg,
                       int height_px) {
    if (box.empty()) return box;
    const double delta = query_box_delta(box, eye, origin_spread, fov_y_deg, height_px);
    return Aabb{box.min - glm::dvec3(delta), box.max + glm::dvec3(delta)};
}

bool inflate_query_obb(const Aabb& local, const glm::dmat4& world, const glm::dvec3& eye, double origin_spread,
                       double fov_y_deg, int height_px, OrientedBox& out) {
    if (local.empty()) return false;
    const glm::dmat3 lin(world);
    const double det = glm::determinant(lin);
    const double scale = std::max({glm::length(lin[0]), glm::length(lin[1]), glm::length(lin[2])});
    // Nearly singular (a flattened node) or not finite: the inverse below would be meaningless.
    if (!std::isfinite(det) || !(std::abs(det) > 1e-9 * scale * scale * scale)) return false;
    const glm::dmat3 inv = glm::inverse(lin);
    double frob2 = 0.0;
    for (int c = 0; c < 3; ++c) frob2 += glm::dot(inv[c], inv[c]);
    if (!std::isfinite(frob2)) return false;
    const Aabb world_box = local.transformed(world);
    const double delta = query_box_delta(world_box, eye, origin_spread, fov_y_deg, height_px);
    const glm::dvec3 grow(delta * std::sqrt(frob2));
    out.local = Aabb{local.min - grow, local.max + grow};
    out.world = world;
    return true;
}

}  // namespace cad2sg::render
