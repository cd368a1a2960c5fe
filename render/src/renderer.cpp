#include <epoxy/gl.h>
// (epoxy first: it must precede any other GL header)
#include "cad2sg/render/renderer.h"

#include <fmt/format.h>
#include <glm/gtc/type_ptr.hpp>

#include <algorithm>
#include <cmath>

#include "cad2sg/graph/vertex_normals.h"
#include "cad2sg/render/errors.h"

namespace cad2sg::render {
namespace {

constexpr const char* kVertexShader = R"(#version 450 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 0) uniform mat4 u_model_view;
layout(location = 1) uniform mat4 u_projection;
layout(location = 2) uniform mat3 u_normal_matrix;
out vec3 v_position;
out vec3 v_normal;
void main() {
    vec4 p = u_model_view * vec4(a_position, 1.0);
    v_position = p.xyz;
    v_normal = u_normal_matrix * a_normal;
    gl_Position = u_projection * p;
}
)";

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

GLuint compile(GLenum type, const char* src) {
    GLuint s = glCreateShader(type);
    glShaderSource(s, 1, &src, nullptr);
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[2048];
        glGetShaderInfoLog(s, sizeof log, nullptr, log);
        glDeleteShader(s);
        throw RenderError(fmt::format("shader compilation failed: {}", log));
    }
    return s;
}

struct MeshRange {
    GLint base_vertex = 0;
    size_t first_index = 0;  // in the shared index buffer
};

struct Draw {
    uint64_t key;
    uint32_t node;
    uint32_t prim;
};

}  // namespace

struct SceneRenderer::Impl {
    const Scene& scene;
    GLuint program = 0, count_program = 0, vao = 0, vbo = 0, ibo = 0;
    std::vector<MeshRange> ranges;
    std::vector<uint8_t> mirrored;  // per node: negative determinant
    std::vector<Draw> draws;
    Material default_material;

    explicit Impl(const Scene& s) : scene(s) {}
    ~Impl() {
        if (program) glDeleteProgram(program);
        if (count_program) glDeleteProgram(count_program);
        if (vao) glDeleteVertexArrays(1, &vao);
        if (vbo) glDeleteBuffers(1, &vbo);
        if (ibo) glDeleteBuffers(1, &ibo);
    }

    static GLuint link(const char* vsrc, const char* fsrc) {
        const GLuint vs = compile(GL_VERTEX_SHADER, vsrc);
        const GLuint fs = compile(GL_FRAGMENT_SHADER, fsrc);
        const GLuint prog = glCreateProgram();
        glAttachShader(prog, vs);
        glAttachShader(prog, fs);
        glLinkProgram(prog);
        glDeleteShader(vs);
        glDeleteShader(fs);
        GLint ok = 0;
        glGetProgramiv(prog, GL_LINK_STATUS, &ok);
        if (!ok) {
            char log[2048];
            glGetProgramInfoLog(prog, sizeof log, nullptr, log);
            glDeleteProgram(prog);
            throw RenderError(fmt::format("shader link failed: {}", log));
        }
        return prog;
    }
    void build_program() { program = link(kVertexShader, kFragmentShader); }

    /// Camera-relative model-view of `node`: translate by (world - eye) in double, then rotate.
    glm::dmat4 model_view(uint32_t node, const glm::dmat4& rot, const glm::dvec3& eye) const {
        glm::dmat4 w = scene.world[node];
        w[3] = glm::dvec4(glm::dvec3(w[3]) - eye, 1.0);
        return rot * w;
    }

    void upload() {
        size_t nv = 0, ni = 0;
        for (const auto& m : scene.meshes) {
            nv += m.positions.size();
            ni += m.indices.size();
        }
        std::vector<float> verts;
        verts.reserve(nv * 6);
        std::vector<uint32_t> idx;
        idx.reserve(ni);
        ranges.resize(scene.meshes.size());
        for (size_t k = 0; k < scene.meshes.size(); ++k) {
            const Mesh& m = scene.meshes[k];
            ranges[k].base_vertex = static_cast<GLint>(verts.size() / 6);
            ranges[k].first_index = idx.size();
            std::vector<glm::vec3> normals = m.normals;
            if (normals.size() != m.positions.size()) {
                // Area-weighted vertex normals from the winding (graph/vertex_normals.h).
                normals.assign(m.positions.size(), glm::vec3(0.0f));
                add_area_weighted_normals<glm::vec3>(m.positions, m.indices, normals);
                for (auto& n : normals) n = unit_normal_or_up(n);
            }
            for (size_t v = 0; v < m.positions.size(); ++v) {
                const glm::vec3& p = m.positions[v];
                const glm::vec3& n = normals[v];
                verts.insert(verts.end(), {p.x, p.y, p.z, n.x, n.y, n.z});
            }
            idx.insert(idx.end(), m.indices.begin(), m.indices.end());
        }
        glCreateVertexArrays(1, &vao);
        glCreateBuffers(1, &vbo);
        glCreateBuffers(1, &ibo);
        glNamedBufferStorage(vbo, std::max<GLsizeiptr>(4, verts.size() * sizeof(float)),
                             verts.empty() ? nullptr : verts.data(), 0);
        glNamedBufferStorage(ibo, std::max<GLsizeiptr>(4, idx.size() * sizeof(uint32_t)),
                             idx.empty() ? nullptr : idx.data(), 0);
        glVertexArrayVertexBuffer(vao, 0, vbo, 0, 6 * sizeof(float));
        glVertexArrayElementBuffer(vao, ibo);
        glEnableVertexArrayAttrib(vao, 0);
        glEnableVertexArrayAttrib(vao, 1);
        glVertexArrayAttribFormat(vao, 0, 3, GL_FLOAT, GL_FALSE, 0);
        glVertexArrayAttribFormat(vao, 1, 3, GL_FLOAT, GL_FALSE, 3 * sizeof(float));
        glVertexArrayAttribBinding(vao, 0, 0);
        glVertexArrayAttribBinding(vao, 1, 0);
        if (glGetError() != GL_NO_ERROR) throw RenderError("uploading meshes failed (out of GPU memory?)");

        mirrored.assign(scene.node_count(), 0);
        for (size_t i = 0; i < scene.node_count(); ++i)
            mirrored[i] = glm::determinant(glm::dmat3(scene.world[i])) < 0.0;
    }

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
    : impl_(std::make_unique<Impl>(s)), settings_(settings) {
    impl_->build_program();
    impl_->upload();
}

SceneRenderer::~SceneRenderer() = default;

DrawCounts SceneRenderer::draw_frame(const FrameContext& f, std::span<const uint32_t> parts) {
    Impl& im = *impl_;
    const Scene& s = im.scene;
    DrawCounts counts;
    glViewport(0, 0, f.width, f.height);
    glClearColor(settings_.background.r, settings_.background.g, settings_.background.b, 1.0f);
    glClearDepth(1.0);
    glDepthMask(GL_TRUE);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDisable(GL_BLEND);
    glCullFace(GL_BACK);
    glUseProgram(im.program);
    glBindVertexArray(im.vao);

    // Sort keys: [transparent:1][distance bucket:7][material:20][node:32 in the draw]; the key
    // depends only on the node and the camera, so culling never reorders the other draws.
    im.draws.clear();
    const glm::dvec3 eye = f.camera.eye;
    const double scale = std::max(f.camera.near_clip, 1e-9);
    for (uint32_t node : parts) {
        const int32_t mi = s.mesh[node];
        if (mi < 0) continue;
        const Mesh& m = s.meshes[mi];
        const Aabb& b = s.world_bounds[node];
        const double dist = glm::length(glm::clamp(eye, b.min, b.max) - eye);
        const int bucket = std::clamp(int(std::log2(std::max(dist / scale, 1.0))), 0, 126);
        ++counts.parts;
        for (uint32_t p = 0; p < m.primitives.size(); ++p) {
            const Primitive& pr = m.primitives[p];
            if (pr.index_count == 0) continue;
            const Material& mat = im.material_of(node, pr);
            const bool transparent = mat.opacity < 0.999f;
            // Transparent draws go back to front: invert the bucket.
            const uint64_t bk = transparent ? uint64_t(126 - bucket) : uint64_t(bucket);
            const uint64_t mat_key = uint64_t(im.material_id(node, pr) + 1) & 0xfffff;
            const uint64_t key = (uint64_t(transparent) << 63) | (bk << 56) | (mat_key << 36) |
                                 (uint64_t(mi) & 0xfffffffffull);
            im.draws.push_back({key, node, p});
        }
    }
    std::sort(im.draws.begin(), im.draws.end(), [](const Draw& a, const Draw& b) {
        return a.key != b.key ? a.key < b.key : (a.node != b.node ? a.node < b.node : a.prim < b.prim);
    });

    glUniformMatrix4fv(1, 1, GL_FALSE, glm::value_ptr(glm::mat4(f.projection)));
    const glm::dmat4 rot = view_rotation(f.camera);
    uint32_t last_node = UINT32_MAX;
    int cull_state = -1, front_state = -1, blend_state = 0;
    const Material* last_mat = nullptr;
    for (const Draw& d : im.draws) {
        const Mesh& m = s.meshes[s.mesh[d.node]];
        const Primitive& pr = m.primitives[d.prim];
        if (d.node != last_node) {
            last_node = d.node;
            // Camera-relative: translate by (world - eye) in double, then convert.
            const glm::dmat4 mv = im.model_view(d.node, rot, eye);
            const glm::mat3 nm = glm::mat3(glm::transpose(glm::inverse(glm::dmat3(mv))));
            glUniformMatrix4fv(0, 1, GL_FALSE, glm::value_ptr(glm::mat4(mv)));
            glUniformMatrix3fv(2, 1, GL_FALSE, glm::value_ptr(nm));
            const int front = im.mirrored[d.node] ? 1 : 0;
            if (front != front_state) {
                glFrontFace(front ? GL_CW : GL_CCW);
                front_state = front;
            }
        }
        const Material& mat = im.material_of(d.node, pr);
        if (&mat != last_mat) {
            last_mat = &mat;
            glUniform4f(3, mat.base_color.r, mat.base_color.g, mat.base_color.b, mat.opacity);
            const int cull = settings_.gl_face_culling && !mat.double_sided ? 1 : 0;
            if (cull != cull_state) {
                cull ? glEnable(GL_CULL_FACE) : glDisable(GL_CULL_FACE);
                cull_state = cull;
            }
            const int blend = mat.opacity < 0.999f ? 1 : 0;
            if (blend != blend_state) {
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
        const MeshRange& r = im.ranges[s.mesh[d.node]];
        glDrawElementsBaseVertex(GL_TRIANGLES, GLsizei(pr.index_count), GL_UNSIGNED_INT,
                                 reinterpret_cast<const void*>((r.first_index + pr.first_index) * sizeof(uint32_t)),
                                 r.base_vertex);
        ++counts.draw_calls;
        counts.triangles += pr.index_count / 3;
    }
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
    glFrontFace(GL_CCW);
    return counts;
}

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
    glUseProgram(im.count_program);
    glBindVertexArray(im.vao);
    glUniformMatrix4fv(1, 1, GL_FALSE, glm::value_ptr(glm::mat4(f.projection)));
    const glm::dmat4 rot = view_rotation(f.camera);
    for (uint32_t node : parts) {
        const int32_t mi = s.mesh[node];
        if (mi < 0) continue;
        const Mesh& m = s.meshes[mi];
        ++counts.parts;
        glUniformMatrix4fv(0, 1, GL_FALSE, glm::value_ptr(glm::mat4(im.model_view(node, rot, f.camera.eye))));
        const MeshRange& r = im.ranges[mi];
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

Framebuffer::Framebuffer(int width, int height) : width_(width), height_(height) {
    if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
        throw RenderError(fmt::format("framebuffer size {}x{} is out of range", width, height));
    glCreateFramebuffers(1, &fbo_);
    glCreateRenderbuffers(1, &color_);
    glCreateRenderbuffers(1, &depth_);
    glNamedRenderbufferStorage(color_, GL_RGBA8, width, height);
    glNamedRenderbufferStorage(depth_, GL_DEPTH_COMPONENT24, width, height);
    glNamedFramebufferRenderbuffer(fbo_, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_);
    glNamedFramebufferRenderbuffer(fbo_, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_);
    const GLenum st = glCheckNamedFramebufferStatus(fbo_, GL_FRAMEBUFFER);
    if (st != GL_FRAMEBUFFER_COMPLETE)
        throw RenderError(fmt::format("framebuffer {}x{} incomplete (status 0x{:x})", width, height, st));
}

Framebuffer::~Framebuffer() {
    glDeleteFramebuffers(1, &fbo_);
    glDeleteRenderbuffers(1, &color_);
    glDeleteRenderbuffers(1, &depth_);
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

void gl_finish() { glFinish(); }

}  // namespace cad2sg::render
