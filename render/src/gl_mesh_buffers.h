#pragma once
// The meshes of a scene in GL buffers, as SceneRenderer and PictureRenderer draw them: one
// interleaved vertex buffer (float position, float normal) and one uint32 index buffer, each
// mesh a range drawn with glDrawElementsBaseVertex. Requires a current OpenGL 4.5 context;
// epoxy must be included before this.
#include <epoxy/gl.h>

#include <glm/glm.hpp>

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "cad2sg/graph/mesh.h"

namespace cad2sg::render::detail {

struct MeshRange {
    GLint base_vertex = 0;
    size_t first_index = 0;  ///< in the shared index buffer
};

/// Vertex normals of `m`: its own, or area-weighted from the winding (graph/vertex_normals.h)
/// when it has none; directionless ones become +Z.
[[nodiscard]] std::vector<glm::vec3> vertex_normals(const Mesh& m);

/// Owns the buffers; glDelete* on destruction (the context must still be current).
struct MeshBuffers {
    GLuint vao = 0, vbo = 0, ibo = 0;
    std::vector<MeshRange> ranges;  ///< per mesh of the scene (zero for meshes left out)
    MeshBuffers() = default;
    MeshBuffers(const MeshBuffers&) = delete;
    MeshBuffers& operator=(const MeshBuffers&) = delete;
    ~MeshBuffers();
};

/// Uploads `meshes[k]` for every k with `include[k] != 0` (every mesh when `include` is empty)
/// into `out` (empty before): VAO attribute 0 = position, 1 = normal. `per_mesh(k, normals)`,
/// if set, sees each uploaded mesh's vertex normals (the picture's edge lines use them).
/// Throws RenderError when the GL reports an error (out of memory).
void upload_meshes(std::span<const Mesh> meshes, std::span<const uint8_t> include, MeshBuffers& out,
                   const std::function<void(size_t, const std::vector<glm::vec3>&)>& per_mesh = {});

}  // namespace cad2sg::render::detail
