#include <epoxy/gl.h>
// (epoxy first: it must precede any other GL header)
#include "cad2sg/render/picture.h"

#include <fmt/format.h>
#include <glm/gtc/type_ptr.hpp>
#include <stb_image_write.h>  // implementation lives in libstb

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <limits>
#include <numeric>

#include "cad2sg/graph/atomic_file.h"
#include "cad2sg/graph/errors.h"
#include "cad2sg/render/camera.h"
#include "cad2sg/render/errors.h"
#include "gl_mesh_buffers.h"
#include "gl_program.h"

namespace cad2sg::render {
namespace {

// Surfaces: a key light from the viewer's upper left, a hemisphere ambient between a cool sky
// along the world up and a warm ground below (Akenine-Moeller et al., Real-Time Rendering,
// 4th ed., 10.3, "hemisphere lighting"), a Blinn-Phong highlight. Colours are linear; the
// output is gamma-encoded (sRGB approximation). Normals are turned towards the viewer: CAD
// tessellations are not always consistently wound and faces are drawn from both sides.
constexpr const char* kSurfaceFS = R"(#version 450 core
in vec3 v_position;
in vec3 v_normal;
layout(location = 3) uniform vec4 u_color;
layout(location = 4) uniform vec3 u_up;  // world up in eye space
out vec4 o_color;
void main() {
    vec3 n = normalize(v_normal);
    vec3 v = normalize(-v_position);
    if (dot(n, v) < 0.0) n = -n;
    const vec3 key = normalize(vec3(-0.45, 0.65, 0.62));
    float hemi = 0.5 + 0.5 * dot(n, u_up);
    vec3 ambient = mix(vec3(0.20, 0.19, 0.18), vec3(0.46, 0.49, 0.54), hemi);
    float diffuse = max(dot(n, key), 0.0);
    float spec = pow(max(dot(n, normalize(key + v)), 0.0), 40.0) * 0.22;
    vec3 c = u_color.rgb * (ambient + 0.78 * diffuse) + vec3(spec);
    o_color = vec4(pow(clamp(c, 0.0, 1.0), vec3(1.0 / 2.2)), u_color.a);
}
)";

// Edges as GL_LINES. Each line carries its edge's midpoint and the normals of its two faces;
// a line is kept when it is a feature edge (flag 1: boundary, non-manifold or crease) or a
// silhouette from this eye (the two faces face opposite ways at the midpoint), else clipped
// away by gl_ClipDistance. The view-dependent test on the GPU needs no per-view CPU pass.
constexpr const char* kEdgeVS = R"(#version 450 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_mid;
layout(location = 2) in vec3 a_n1;
layout(location = 3) in vec3 a_n2;
layout(location = 4) in float a_feature;
layout(location = 0) uniform mat4 u_model_view;
layout(location = 1) uniform mat4 u_projection;
layout(location = 2) uniform mat3 u_normal_matrix;
out float gl_ClipDistance[1];
void main() {
    vec3 m = (u_model_view * vec4(a_mid, 1.0)).xyz;
    float f1 = dot(u_normal_matrix * a_n1, -m);
    float f2 = dot(u_normal_matrix * a_n2, -m);
    gl_ClipDistance[0] = (a_feature > 0.5 || f1 * f2 < 0.0) ? 1.0 : -1.0;
    gl_Position = u_projection * (u_model_view * vec4(a_position, 1.0));
}
)";
constexpr const char* kEdgeFS = R"(#version 450 core
layout(location = 3) uniform vec4 u_color;
out vec4 o_color;
void main() { o_color = u_color; }
)";

// Background: one full-screen triangle, vertical gradient.
constexpr const char* kBackgroundVS = R"(#version 450 core
out float v_t;
void main() {
    vec2 p = vec2((gl_VertexID << 1) & 2, gl_VertexID & 2) * 2.0 - 1.0;
    v_t = p.y * 0.5 + 0.5;
    gl_Position = vec4(p, 0.0, 1.0);
}
)";
constexpr const char* kBackgroundFS = R"(#version 450 core
in float v_t;
layout(location = 0) uniform vec3 u_top;
layout(location = 1) uniform vec3 u_bottom;
out vec4 o_color;
void main() { o_color = vec4(mix(u_bottom, u_top, clamp(v_t, 0.0, 1.0)), 1.0); }
)";

GLuint link_program(const char* vsrc, const char* fsrc) { return detail::link_program("picture", vsrc, fsrc); }


/// One edge line as uploaded: 2 vertices x (position, midpoint, n1, n2, feature flag).
constexpr int kEdgeFloats = 13;

/// Appends the edges of `m` worth drawing to `out` (kEdgeFloats per line vertex): feature
/// edges (boundary, non-manifold, dihedral angle over `crease_deg`) flagged 1, smooth edges
/// that can become silhouettes (their faces not coplanar) flagged 0. Vertices are welded by
/// position first (B-rep faces are tessellated separately, so face borders are split in the
/// index topology), on a grid of 1e-6 of the mesh's box diagonal. Face normals are oriented by
/// the mesh's vertex normals, which come from the B-rep where the winding may not agree.
/// Returns the number of lines appended.
size_t append_mesh_edges(const Mesh& m, const std::vector<glm::vec3>& vnormals, double crease_deg,
                         std::vector<float>& out) {
    const size_t nt = m.indices.size() / 3;
    if (nt == 0) return 0;
    // Weld: sort vertex ids by quantized position, equal runs share one id.
    const glm::dvec3 lo = m.bounds.empty() ? glm::dvec3(0.0) : m.bounds.min;
    const double diag = m.bounds.empty() ? 1.0 : glm::length(m.bounds.size());
    const double cell = std::max(diag * 1e-6, 1e-12);
    const size_t nv = m.positions.size();
    std::vector<std::array<int64_t, 3>> q(nv);
    for (size_t v = 0; v < nv; ++v)
        for (int c = 0; c < 3; ++c)
            q[v][size_t(c)] = int64_t(std::llround((double(m.positions[v][c]) - lo[c]) / cell));
    std::vector<uint32_t> order(nv);
    std::iota(order.begin(), order.end(), 0u);
    std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return q[a] < q[b]; });
    std::vector<uint32_t> weld(nv);
    for (size_t k = 0; k < nv; ++k)
        weld[order[k]] = (k > 0 && q[order[k]] == q[order[k - 1]]) ? weld[order[k - 1]] : order[k];

    std::vector<glm::vec3> fn(nt);
    for (size_t t = 0; t < nt; ++t) {
        const uint32_t* i = &m.indices[3 * t];
        glm::vec3 n = glm::cross(m.positions[i[1]] - m.positions[i[0]], m.positions[i[2]] - m.positions[i[0]]);
        const float l = glm::length(n);
        n = l > 0.0f ? n / l : glm::vec3(0.0f);
        if (glm::dot(n, vnormals[i[0]] + vnormals[i[1]] + vnormals[i[2]]) < 0.0f) n = -n;
        fn[t] = n;
    }
    struct HalfEdge {
        uint64_t key;  // (min welded id, max welded id)
        uint32_t tri;
        uint32_t a, b;  // original vertex ids (positions)
    };
    std::vector<HalfEdge> he;
    he.reserve(3 * nt);
    for (size_t t = 0; t < nt; ++t) {
        if (fn[t] == glm::vec3(0.0f)) continue;  // degenerate triangle
        for (int e = 0; e < 3; ++e) {
            const uint32_t a = m.indices[3 * t + size_t(e)], b = m.indices[3 * t + size_t((e + 1) % 3)];
            const uint32_t wa = weld[a], wb = weld[b];
            if (wa == wb) continue;
            he.push_back({(uint64_t(std::min(wa, wb)) << 32) | std::max(wa, wb), uint32_t(t), a, b});
        }
    }
    std::sort(he.begin(), he.end(), [](const HalfEdge& x, const HalfEdge& y) {
        return x.key != y.key ? x.key < y.key : x.tri < y.tri;
    });
    const float cos_crease = float(std::cos(crease_deg * M_PI / 180.0));
    const float cos_flat = 0.99999f;  // coplanar within 0.26 deg: never a silhouette
    size_t lines = 0;
    for (size_t k = 0; k < he.size();) {
        size_t e = k + 1;
        while (e < he.size() && he[e].key == he[k].key) ++e;
        const size_t count = e - k;
        glm::vec3 n1 = fn[he[k].tri], n2 = n1;
        float feature = 1.0f;
        if (count == 2) {
            n2 = fn[he[k + 1].tri];
            const float c = glm::dot(n1, n2);
            if (c >= cos_flat) {
                k = e;
                continue;
            }
            feature = c < cos_crease ? 1.0f : 0.0f;
        }
        const glm::vec3 pa = m.positions[he[k].a], pb = m.positions[he[k].b];
        const glm::vec3 mid = 0.5f * (pa + pb);
        for (const glm::vec3& p : {pa, pb})
            out.insert(out.end(), {p.x, p.y, p.z, mid.x, mid.y, mid.z, n1.x, n1.y, n1.z, n2.x,
                                   n2.y, n2.z, feature});
        ++lines;
        k = e;
    }
    return lines;
}

struct Range {
    GLint base_vertex = 0;
    size_t first_index = 0;
    GLint first_edge_vertex = 0;
    GLsizei edge_vertices = 0;
};

}  // namespace

const char* to_string(ViewPreset v) {
    switch (v) {
        case ViewPreset::Iso: return "iso";
        case ViewPreset::Front: return "front";
        case ViewPreset::Back: return "back";
        case ViewPreset::Left: return "left";
        case ViewPreset::Right: return "right";
        case ViewPreset::Top: return "top";
        case ViewPreset::Bottom: return "bottom";
    }
    return "?";
}

std::optional<ViewPreset> parse_view_preset(std::string_view s) {
    for (ViewPreset v : {ViewPreset::Iso, ViewPreset::Front, ViewPreset::Back, ViewPreset::Left,
                         ViewPreset::Right, ViewPreset::Top, ViewPreset::Bottom})
        if (s == to_string(v)) return v;
    return std::nullopt;
}

std::vector<ViewPreset> parse_view_list(std::string_view s) {
    std::vector<ViewPreset> out;
    size_t start = 0;
    while (start <= s.size()) {
        const size_t comma = std::min(s.find(',', start), s.size());
        const std::string_view item = s.substr(start, comma - start);
        const auto v = parse_view_preset(item);
        if (!v)
            throw UsageError(fmt::format(
                "--view {}: unknown view '{}' (iso, front, back, left, right, top, bottom; "
                "comma-separated for several)", s, item));
        if (std::find(out.begin(), out.end(), *v) == out.end()) out.push_back(*v);
        start = comma + 1;
    }
    return out;
}

glm::dvec3 scene_up(const Scene& scene) {
    return scene.up_axis == UpAxis::Z ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0);
}

void view_direction(ViewPreset v, const Scene& scene, glm::dvec3& to_eye, glm::dvec3& up) {
    // In a Z-up frame (front = -Y side, right = +X, top = +Z) ...
    glm::dvec3 d, u(0, 0, 1);
    switch (v) {
        case ViewPreset::Iso: d = glm::normalize(glm::dvec3(1, -1, 1)); break;
        case ViewPreset::Front: d = {0, -1, 0}; break;
        case ViewPreset::Back: d = {0, 1, 0}; break;
        case ViewPreset::Left: d = {-1, 0, 0}; break;
        case ViewPreset::Right: d = {1, 0, 0}; break;
        case ViewPreset::Top: d = {0, 0, 1}, u = {0, 1, 0}; break;
        case ViewPreset::Bottom: d = {0, 0, -1}, u = {0, 1, 0}; break;
    }
    // ... mapped to Y-up (front = +Z) by (x, y, z) -> (x, z, -y).
    if (scene.up_axis == UpAxis::Y) {
        d = {d.x, d.z, -d.y};
        u = {u.x, u.z, -u.y};
    }
    to_eye = d;
    up = u;
}

Camera fit_to_view(const Scene& scene, ViewPreset view, double fov_y_deg, double aspect,
                   double margin) {
    glm::dvec3 to_eye, up;
    view_direction(view, scene, to_eye, up);
    const glm::dvec3 fwd = -to_eye;
    const glm::dvec3 right = glm::normalize(glm::cross(fwd, up));
    const glm::dvec3 cam_up = glm::cross(right, fwd);
    const double shrink = std::clamp(1.0 - margin, 0.05, 1.0);
    const double ty = std::tan(fov_y_deg * M_PI / 360.0) * shrink;
    const double tx = ty * aspect;
    // For a point at (x, y, z) in the camera basis (z along the view), an eye at (ex, ey, ez)
    // sees it inside the frustum iff |x - ex| <= tx (z - ez) and |y - ey| <= ty (z - ez):
    // ex - tx ez >= max(x - tx z) = ax and ex + tx ez <= min(x + tx z) = bx (same for y). The
    // closest eye on each axis is ex = (ax + bx) / 2, ez = (bx - ax) / (2 tx); the tighter
    // axis wins.
    constexpr double inf = std::numeric_limits<double>::infinity();
    double ax = -inf, bx = inf, ay = -inf, by = inf, zmin = inf, zmax = -inf;
    size_t points = 0;
    auto add = [&](const glm::dvec3& p) {
        const double x = glm::dot(p, right), y = glm::dot(p, cam_up), z = glm::dot(p, fwd);
        ax = std::max(ax, x - tx * z);
        bx = std::min(bx, x + tx * z);
        ay = std::max(ay, y - ty * z);
        by = std::min(by, y + ty * z);
        zmin = std::min(zmin, z);
        zmax = std::max(zmax, z);
        ++points;
    };
    for (size_t i = 0; i < scene.node_count(); ++i) {
        if (scene.kind[i] != NodeKind::Geometry || scene.mesh[i] < 0) continue;
        const Mesh& m = scene.meshes[size_t(scene.mesh[i])];
        const glm::dmat4& w = scene.world[i];
        for (const glm::vec3& p : m.positions) add(glm::dvec3(w * glm::dvec4(glm::dvec3(p), 1.0)));
    }
    Camera c;
    c.fov_y_deg = fov_y_deg;
    c.up = cam_up;
    if (points == 0) {
        c.target = glm::dvec3(0.0);
        c.eye = to_eye * 3.0;
        c.near_clip = 0.1;
        c.far_clip = 10.0;
        return c;
    }
    const double ezx = (bx - ax) / (2.0 * tx), ezy = (by - ay) / (2.0 * ty);
    const double ez = std::min(ezx, ezy);
    const double ex = 0.5 * (ax + bx), ey = 0.5 * (ay + by);
    c.eye = ex * right + ey * cam_up + ez * fwd;
    const double depth = std::max(zmax - zmin, 1e-9);
    const double to_centre = std::max(0.5 * (zmin + zmax) - ez, 1e-9);
    c.target = c.eye + fwd * to_centre;
    c.far_clip = (zmax - ez) + 0.01 * depth;
    c.near_clip = std::max((zmin - ez) - 0.01 * depth, c.far_clip * 1e-5);
    return c;
}

struct PictureRenderer::Impl {
    const Scene& scene;
    PictureOptions opt;
    GLuint surface = 0, edge = 0, background = 0;
    detail::MeshBuffers mesh;  // the drawn meshes (triangles)
    GLuint edge_vao = 0, edge_vbo = 0, empty_vao = 0;
    GLuint msaa_fbo = 0, msaa_color = 0, msaa_depth = 0, fbo = 0, color = 0;
    GLuint ms_color_tex = 0, ms_depth_tex = 0;
    int samples = 1;
    /// Supersampling factor per axis: 2 where the GL gives a multisampled framebuffer that
    /// does not multisample (then the picture is drawn 2x2 larger and box-filtered).
    int ss = 1;
    size_t edges = 0;
    std::vector<Range> ranges;
    Material default_material;

    Impl(const Scene& s, PictureOptions o) : scene(s), opt(o) {}
    ~Impl() {
        for (GLuint p : {surface, edge, background})
            if (p) glDeleteProgram(p);
        for (GLuint a : {edge_vao, empty_vao})
            if (a) glDeleteVertexArrays(1, &a);
        for (GLuint b : {edge_vbo})
            if (b) glDeleteBuffers(1, &b);
        for (GLuint f : {msaa_fbo, fbo})
            if (f) glDeleteFramebuffers(1, &f);
        for (GLuint r : {msaa_color, msaa_depth, color})
            if (r) glDeleteRenderbuffers(1, &r);
        for (GLuint t : {ms_color_tex, ms_depth_tex})
            if (t) glDeleteTextures(1, &t);
    }

    void upload() {
        std::vector<float> edge_verts;
        ranges.resize(scene.meshes.size());
        // Only meshes some node draws (LOD meshes are not drawn).
        std::vector<uint8_t> drawn(scene.meshes.size(), 0);
        for (size_t i = 0; i < scene.node_count(); ++i)
            if (scene.mesh[i] >= 0) drawn[size_t(scene.mesh[i])] = 1;
        detail::upload_meshes(scene.meshes, drawn, mesh, [&](size_t k, const std::vector<glm::vec3>& normals) {
            ranges[k].base_vertex = mesh.ranges[k].base_vertex;
            ranges[k].first_index = mesh.ranges[k].first_index;
            if (opt.edges) {
                ranges[k].first_edge_vertex = GLint(edge_verts.size() / kEdgeFloats);
                const size_t lines = append_mesh_edges(scene.meshes[k], normals, opt.crease_angle_deg, edge_verts);
                ranges[k].edge_vertices = GLsizei(2 * lines);
                edges += lines;
            }
        });
        glCreateVertexArrays(1, &empty_vao);
        if (opt.edges) {
            glCreateVertexArrays(1, &edge_vao);
            glCreateBuffers(1, &edge_vbo);
            glNamedBufferStorage(edge_vbo,
                                 std::max<GLsizeiptr>(4, GLsizeiptr(edge_verts.size() * sizeof(float))),
                                 edge_verts.empty() ? nullptr : edge_verts.data(), 0);
            glVertexArrayVertexBuffer(edge_vao, 0, edge_vbo, 0, kEdgeFloats * sizeof(float));
            for (GLuint a = 0; a < 5; ++a) {
                glEnableVertexArrayAttrib(edge_vao, a);
                glVertexArrayAttribFormat(edge_vao, a, a == 4 ? 1 : 3, GL_FLOAT, GL_FALSE,
                                          a * 3 * sizeof(float));
                glVertexArrayAttribBinding(edge_vao, a, 0);
            }
        }
        if (glGetError() != GL_NO_ERROR) throw RenderError("uploading meshes failed (out of GPU memory?)");
    }

    void make_targets() {
        GLint max_samples = 1;
        glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
        samples = std::clamp(opt.samples, 1, std::max(1, int(max_samples)));
        const int w = opt.width, h = opt.height;
        if (w <= 0 || h <= 0 || w > 16384 || h > 16384)
            throw RenderError(fmt::format("picture size {}x{} is out of range", w, h));
        glCreateFramebuffers(1, &msaa_fbo);
        if (samples > 1) {
            // Multisample textures (fixed sample locations), resolved by a blit.
            glCreateTextures(GL_TEXTURE_2D_MULTISAMPLE, 1, &ms_color_tex);
            glCreateTextures(GL_TEXTURE_2D_MULTISAMPLE, 1, &ms_depth_tex);
            glTextureStorage2DMultisample(ms_color_tex, samples, GL_RGBA8, w, h, GL_TRUE);
            glTextureStorage2DMultisample(ms_depth_tex, samples, GL_DEPTH_COMPONENT32F, w, h, GL_TRUE);
            glNamedFramebufferTexture(msaa_fbo, GL_COLOR_ATTACHMENT0, ms_color_tex, 0);
            glNamedFramebufferTexture(msaa_fbo, GL_DEPTH_ATTACHMENT, ms_depth_tex, 0);
            GLint got = 0;
            glBindFramebuffer(GL_FRAMEBUFFER, msaa_fbo);
            glGetIntegerv(GL_SAMPLES, &got);
            glBindFramebuffer(GL_FRAMEBUFFER, 0);
            if (glCheckNamedFramebufferStatus(msaa_fbo, GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE ||
                got <= 1) {
                // No working multisampling: 2x2 supersampling instead.
                glDeleteTextures(1, &ms_color_tex);
                glDeleteTextures(1, &ms_depth_tex);
                ms_color_tex = ms_depth_tex = 0;
                glDeleteFramebuffers(1, &msaa_fbo);
                glCreateFramebuffers(1, &msaa_fbo);
                samples = 1;
                ss = 2;
            }
        }
        const int W = w * ss, H = h * ss;
        if (!ms_color_tex) {
            glCreateRenderbuffers(1, &msaa_color);
            glCreateRenderbuffers(1, &msaa_depth);
            glNamedRenderbufferStorage(msaa_color, GL_RGBA8, W, H);
            glNamedRenderbufferStorage(msaa_depth, GL_DEPTH_COMPONENT32F, W, H);
            glNamedFramebufferRenderbuffer(msaa_fbo, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, msaa_color);
            glNamedFramebufferRenderbuffer(msaa_fbo, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, msaa_depth);
        }
        glCreateFramebuffers(1, &fbo);
        glCreateRenderbuffers(1, &color);
        glNamedRenderbufferStorage(color, GL_RGBA8, W, H);
        glNamedFramebufferRenderbuffer(fbo, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color);
        for (GLuint f : {msaa_fbo, fbo}) {
            const GLenum st = glCheckNamedFramebufferStatus(f, GL_FRAMEBUFFER);
            if (st != GL_FRAMEBUFFER_COMPLETE)
                throw RenderError(fmt::format("picture framebuffer {}x{} ({} samples) incomplete "
                                              "(status 0x{:x})", W, H, samples, st));
        }
    }

    const Material& material_of(uint32_t node, const Primitive& p) const {
        const int32_t m = scene.material_override[node] >= 0 ? scene.material_override[node] : p.material;
        if (m >= 0 && size_t(m) < scene.materials.size()) return scene.materials[size_t(m)];
        return default_material;
    }

    /// Camera-relative model-view in double (as renderer.cpp does): parts far from the
    /// origin do not jitter.
    glm::dmat4 model_view(uint32_t node, const glm::dmat4& rot, const glm::dvec3& eye) const {
        glm::dmat4 w = scene.world[node];
        w[3] = glm::dvec4(glm::dvec3(w[3]) - eye, 1.0);
        return rot * w;
    }

    void set_matrices(uint32_t node, const glm::dmat4& rot, const glm::dvec3& eye) const {
        const glm::dmat4 mv = model_view(node, rot, eye);
        const glm::mat3 nm = glm::mat3(glm::transpose(glm::inverse(glm::dmat3(mv))));
        glUniformMatrix4fv(0, 1, GL_FALSE, glm::value_ptr(glm::mat4(mv)));
        glUniformMatrix3fv(2, 1, GL_FALSE, glm::value_ptr(nm));
    }

    Image render(const Camera& cam) {
        const int w = opt.width * ss, h = opt.height * ss;  // the drawn size
        glBindFramebuffer(GL_FRAMEBUFFER, msaa_fbo);
        glViewport(0, 0, w, h);
        glDisable(GL_BLEND);
        glDisable(GL_CULL_FACE);
        glDepthMask(GL_TRUE);
        // Reverse-Z into a float depth buffer, as SceneRenderer (camera.h): 1 = near plane,
        // cleared to 0 (far), "nearer" = GREATER.
        glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
        glClearDepth(0.0);
        glClear(GL_DEPTH_BUFFER_BIT);
        if (samples > 1) glEnable(GL_MULTISAMPLE);

        glDisable(GL_DEPTH_TEST);
        glUseProgram(background);
        glUniform3fv(0, 1, glm::value_ptr(opt.background_top));
        glUniform3fv(1, 1, glm::value_ptr(opt.background_bottom));
        glBindVertexArray(empty_vao);
        glDrawArrays(GL_TRIANGLES, 0, 3);

        glEnable(GL_DEPTH_TEST);
        glDepthFunc(GL_GEQUAL);
        const glm::dmat4 rot = view_rotation(cam);
        const glm::mat4 proj(reversed_z_projection(cam, double(w) / double(h)));
        const glm::vec3 up_eye = glm::vec3(glm::normalize(glm::dmat3(rot) * scene_up(scene)));
        if (opt.edges) {  // surfaces behind the lines drawn on them (reverse-Z: behind = smaller)
            glEnable(GL_POLYGON_OFFSET_FILL);
            glPolygonOffset(-1.0f, -1.0f);
        }
        glUseProgram(surface);
        glBindVertexArray(mesh.vao);
        glUniformMatrix4fv(1, 1, GL_FALSE, glm::value_ptr(proj));
        glUniform3fv(4, 1, glm::value_ptr(up_eye));
        // Opaque primitives first, then transparent ones back to front (by box centre).
        std::vector<std::pair<double, uint32_t>> transparent;
        auto draw_part = [&](uint32_t node, bool want_transparent) {
            const Mesh& m = scene.meshes[size_t(scene.mesh[node])];
            const Range& r = ranges[size_t(scene.mesh[node])];
            bool set = false;
            for (const Primitive& pr : m.primitives) {
                if (pr.index_count == 0) continue;
                const Material& mat = material_of(node, pr);
                if ((mat.opacity < 0.999f) != want_transparent) continue;
                if (!set) {
                    set_matrices(node, rot, cam.eye);
                    set = true;
                }
                glUniform4f(3, mat.base_color.r, mat.base_color.g, mat.base_color.b, mat.opacity);
                glDrawElementsBaseVertex(
                    GL_TRIANGLES, GLsizei(pr.index_count), GL_UNSIGNED_INT,
                    reinterpret_cast<const void*>((r.first_index + pr.first_index) * sizeof(uint32_t)),
                    r.base_vertex);
            }
        };
        for (uint32_t i = 0; i < scene.node_count(); ++i) {
            if (scene.kind[i] != NodeKind::Geometry || scene.mesh[i] < 0) continue;
            draw_part(i, false);
            const Mesh& m = scene.meshes[size_t(scene.mesh[i])];
            for (const Primitive& pr : m.primitives)
                if (material_of(i, pr).opacity < 0.999f) {
                    transparent.push_back({glm::length(scene.world_bounds[i].center() - cam.eye), i});
                    break;
                }
        }
        glDisable(GL_POLYGON_OFFSET_FILL);
        if (opt.edges) {
            glUseProgram(edge);
            glBindVertexArray(edge_vao);
            glEnable(GL_CLIP_DISTANCE0);
            glUniformMatrix4fv(1, 1, GL_FALSE, glm::value_ptr(proj));
            glUniform4f(3, opt.edge_color.r, opt.edge_color.g, opt.edge_color.b, 1.0f);  // sRGB
            for (uint32_t i = 0; i < scene.node_count(); ++i) {
                if (scene.kind[i] != NodeKind::Geometry || scene.mesh[i] < 0) continue;
                const Range& r = ranges[size_t(scene.mesh[i])];
                if (r.edge_vertices == 0) continue;
                set_matrices(i, rot, cam.eye);
                glDrawArrays(GL_LINES, r.first_edge_vertex, r.edge_vertices);
            }
            glDisable(GL_CLIP_DISTANCE0);
        }
        if (!transparent.empty()) {
            std::sort(transparent.begin(), transparent.end(),
                      [](const auto& a, const auto& b) { return a.first > b.first; });
            glUseProgram(surface);
            glBindVertexArray(mesh.vao);
            glEnable(GL_BLEND);
            glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
            glDepthMask(GL_FALSE);
            for (const auto& [d, node] : transparent) draw_part(node, true);
            glDepthMask(GL_TRUE);
            glDisable(GL_BLEND);
        }
        glClipControl(GL_LOWER_LEFT, GL_NEGATIVE_ONE_TO_ONE);  // the GL default again
        glBlitNamedFramebuffer(msaa_fbo, fbo, 0, 0, w, h, 0, 0, w, h, GL_COLOR_BUFFER_BIT, GL_NEAREST);
        Image img{w, h, std::vector<uint8_t>(size_t(w) * size_t(h) * 4)};
        std::vector<uint8_t> tmp(img.rgba.size());
        glBindFramebuffer(GL_READ_FRAMEBUFFER, fbo);
        glPixelStorei(GL_PACK_ALIGNMENT, 1);
        glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, tmp.data());
        if (glGetError() != GL_NO_ERROR) throw RenderError("rendering the picture failed");
        const size_t row = size_t(w) * 4;
        for (int y = 0; y < h; ++y)  // GL rows are bottom-up, image rows top-down
            std::copy_n(&tmp[size_t(h - 1 - y) * row], row, &img.rgba[size_t(y) * row]);
        for (size_t p = 3; p < img.rgba.size(); p += 4) img.rgba[p] = 255;  // opaque picture
        if (ss == 1) return img;
        // Box filter ss x ss blocks down to the picture size.
        Image out{opt.width, opt.height, std::vector<uint8_t>(size_t(opt.width) * opt.height * 4)};
        for (int y = 0; y < opt.height; ++y)
            for (int x = 0; x < opt.width; ++x)
                for (int c = 0; c < 4; ++c) {
                    int sum = 0;
                    for (int j = 0; j < ss; ++j)
                        for (int i = 0; i < ss; ++i)
                            sum += img.rgba[((size_t(y) * ss + j) * size_t(w) + size_t(x) * ss + i) * 4 + c];
                    out.rgba[(size_t(y) * opt.width + x) * 4 + c] = uint8_t((sum + ss * ss / 2) / (ss * ss));
                }
        return out;
    }
};

PictureRenderer::PictureRenderer(const Scene& scene, PictureOptions opt)
    : impl_(std::make_unique<Impl>(scene, opt)) {
    impl_->surface = link_program(detail::kMeshVertexShader, kSurfaceFS);
    impl_->background = link_program(kBackgroundVS, kBackgroundFS);
    if (opt.edges) impl_->edge = link_program(kEdgeVS, kEdgeFS);
    impl_->upload();
    impl_->make_targets();
}

PictureRenderer::~PictureRenderer() = default;

Image PictureRenderer::render(const Camera& camera) { return impl_->render(camera); }

Image PictureRenderer::render(ViewPreset view) {
    const PictureOptions& o = impl_->opt;
    return impl_->render(
        fit_to_view(impl_->scene, view, o.fov_y_deg, double(o.width) / double(o.height), o.margin));
}

size_t PictureRenderer::edge_count() const { return impl_->edges; }
int PictureRenderer::samples() const { return impl_->samples * impl_->ss * impl_->ss; }
bool PictureRenderer::supersampled() const { return impl_->ss > 1; }

namespace {
std::string lower_extension(const std::filesystem::path& file) {
    std::string e = file.extension().string();
    for (char& c : e) c = char(std::tolower(static_cast<unsigned char>(c)));
    return e;
}
}  // namespace

bool is_picture_extension(const std::filesystem::path& file) {
    const std::string e = lower_extension(file);
    return e == ".png" || e == ".jpg" || e == ".jpeg";
}

void write_picture(const Image& img, const std::filesystem::path& file) {
    const std::string e = lower_extension(file);
    if (e == ".png") return write_png(img, file);
    if (e != ".jpg" && e != ".jpeg")
        throw UsageError(file.string() + ": unsupported picture type '" + e + "' (.png, .jpg, .jpeg)");
    if (img.width <= 0 || img.height <= 0 || img.rgba.size() != size_t(img.width) * img.height * 4)
        throw OutputError(file.string() + ": empty or inconsistent image");
    AtomicFile f(file);
    if (!stbi_write_jpg(f.temp_path().c_str(), img.width, img.height, 4, img.rgba.data(), 92))
        throw OutputError(file.string() + ": cannot write JPEG");
    f.commit();
}

glm::vec3 parse_color(std::string_view s) {
    static const std::pair<const char*, glm::vec3> kNames[] = {
        {"white", {1, 1, 1}},       {"black", {0, 0, 0}},          {"grey", {0.5f, 0.5f, 0.5f}},
        {"gray", {0.5f, 0.5f, 0.5f}}, {"lightgrey", {0.85f, 0.85f, 0.85f}},
        {"darkgrey", {0.2f, 0.2f, 0.2f}}, {"red", {1, 0, 0}},    {"green", {0, 0.5f, 0}},
        {"blue", {0, 0, 1}}};
    for (const auto& [n, c] : kNames)
        if (s == n) return c;
    auto bad = [&] {
        return UsageError(fmt::format("colour '{}': expected #rrggbb, a name (white, black, grey, "
                                      "lightgrey, darkgrey, red, green, blue) or r,g,b", s));
    };
    std::string_view h = s.starts_with('#') ? s.substr(1) : s;
    if (h.size() == 6 && h.find(',') == std::string_view::npos) {
        glm::vec3 c;
        for (int k = 0; k < 3; ++k) {
            unsigned v = 0;
            auto [p, ec] = std::from_chars(h.data() + 2 * k, h.data() + 2 * k + 2, v, 16);
            if (ec != std::errc() || p != h.data() + 2 * k + 2) throw bad();
            c[k] = float(v) / 255.0f;
        }
        return c;
    }
    glm::vec3 c;
    size_t start = 0;
    bool over_one = false;
    for (int k = 0; k < 3; ++k) {
        const size_t comma = k < 2 ? s.find(',', start) : s.size();
        if (comma == std::string_view::npos) throw bad();
        const std::string item(s.substr(start, comma - start));
        char* end = nullptr;
        const double v = std::strtod(item.c_str(), &end);
        if (item.empty() || end != item.c_str() + item.size() || !(v >= 0.0) || v > 255.0) throw bad();
        c[k] = float(v);
        over_one |= v > 1.0;
        start = comma + 1;
    }
    return over_one ? c / 255.0f : c;
}

}  // namespace cad2sg::render
