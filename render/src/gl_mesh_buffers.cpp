#include "gl_mesh_buffers.h"

#include <algorithm>

#include "cad2sg/graph/vertex_normals.h"
#include "cad2sg/render/errors.h"

namespace cad2sg::render::detail {

std::vector<glm::vec3> vertex_normals(const Mesh& m) {
    if (m.normals.size() == m.positions.size()) return m.normals;
    std::vector<glm::vec3> normals(m.positions.size(), glm::vec3(0.0f));
    add_area_weighted_normals<glm::vec3>(m.positions, m.indices, normals);
    for (auto& n : normals) n = unit_normal_or_up(n);
    return normals;
}

MeshBuffers::~MeshBuffers() {
    if (vao) glDeleteVertexArrays(1, &vao);
    if (vbo) glDeleteBuffers(1, &vbo);
    if (ibo) glDeleteBuffers(1, &ibo);
}

void upload_meshes(std::span<const Mesh> meshes, std::span<const uint8_t> include, MeshBuffers& out,
                   const std::function<void(size_t, const std::vector<glm::vec3>&)>& per_mesh) {
    const auto wanted = [&](size_t k) { return include.empty() || include[k] != 0; };
    size_t nv = 0, ni = 0;
    for (size_t k = 0; k < meshes.size(); ++k)
        if (wanted(k)) {
            nv += meshes[k].positions.size();
            ni += meshes[k].indices.size();
        }
    std::vector<float> verts;
    verts.reserve(nv * 6);
    std::vector<uint32_t> idx;
    idx.reserve(ni);
    out.ranges.assign(meshes.size(), MeshRange{});
    for (size_t k = 0; k < meshes.size(); ++k) {
        if (!wanted(k)) continue;
        const Mesh& m = meshes[k];
        out.ranges[k].base_vertex = static_cast<GLint>(verts.size() / 6);
        out.ranges[k].first_index = idx.size();
        const std::vector<glm::vec3> normals = vertex_normals(m);
        for (size_t v = 0; v < m.positions.size(); ++v) {
            const glm::vec3& p = m.positions[v];
            const glm::vec3& n = normals[v];
            verts.insert(verts.end(), {p.x, p.y, p.z, n.x, n.y, n.z});
        }
        idx.insert(idx.end(), m.indices.begin(), m.indices.end());
        if (per_mesh) per_mesh(k, normals);
    }
    glCreateVertexArrays(1, &out.vao);
    glCreateBuffers(1, &out.vbo);
    glCreateBuffers(1, &out.ibo);
    glNamedBufferStorage(out.vbo, std::max<GLsizeiptr>(4, GLsizeiptr(verts.size() * sizeof(float))),
                         verts.empty() ? nullptr : verts.data(), 0);
    glNamedBufferStorage(out.ibo, std::max<GLsizeiptr>(4, GLsizeiptr(idx.size() * sizeof(uint32_t))),
                         idx.empty() ? nullptr : idx.data(), 0);
    glVertexArrayVertexBuffer(out.vao, 0, out.vbo, 0, 6 * sizeof(float));
    glVertexArrayElementBuffer(out.vao, out.ibo);
    for (GLuint a = 0; a < 2; ++a) {
        glEnableVertexArrayAttrib(out.vao, a);
        glVertexArrayAttribFormat(out.vao, a, 3, GL_FLOAT, GL_FALSE, a * 3 * sizeof(float));
        glVertexArrayAttribBinding(out.vao, a, 0);
    }
    if (glGetError() != GL_NO_ERROR) throw RenderError("uploading meshes failed (out of GPU memory?)");
}

}  // namespace cad2sg::render::detail
