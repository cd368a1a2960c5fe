// KHR_mesh_quantization of one mesh (see gltf_quantize.h).
#include "gltf_quantize.h"

#include <algorithm>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>

#include "gltf_buffers.h"

namespace cad2sg::detail {

QuantizedVertices quantize_vertices(const Mesh& mesh, const std::vector<glm::vec3>& normals) {
    QuantizedVertices out;
    std::vector<int16_t>& qpos = out.positions;
    std::vector<int8_t>& qnrm = out.normals;
    const auto [lo, hi] = position_min_max(mesh.positions);
    const glm::dvec3 mn(lo[0], lo[1], lo[2]), mx(hi[0], hi[1], hi[2]);
    const glm::dvec3 centre = 0.5 * (mn + mx);
    double half = 0.5 * std::max({mx.x - mn.x, mx.y - mn.y, mx.z - mn.z});
    if (!(half > 0.0) || !std::isfinite(half)) half = 1.0;
    out.dequant = glm::scale(glm::translate(glm::dmat4(1.0), centre), glm::dvec3(half));
    qpos.assign(mesh.positions.size() * 4, 0);
    for (size_t v = 0; v < mesh.positions.size(); ++v) {
        const glm::dvec3 u = (glm::dvec3(mesh.positions[v]) - centre) / half;
        for (int c = 0; c < 3; ++c) {
            const auto q =
                static_cast<int16_t>(std::clamp(std::lround(u[c] * 32767.0), -32767L, 32767L));
            qpos[4 * v + size_t(c)] = q;
            const double back = centre[c] + half * (q / 32767.0);
            out.max_error = std::max(out.max_error, std::abs(back - double(mesh.positions[v][c])));
        }
    }
    qnrm.assign(normals.size() * 4, 0);
    for (size_t v = 0; v < normals.size(); ++v) {
        glm::dvec3 back(0.0);
        for (int c = 0; c < 3; ++c) {
            const auto q =
                static_cast<int8_t>(std::clamp(std::lround(normals[v][c] * 127.0), -127L, 127L));
            qnrm[4 * v + size_t(c)] = q;
            back[c] = q / 127.0;
        }
        const double len = glm::length(back);
        if (len > 0.0) {
            const double cosang =
                std::clamp(glm::dot(back / len, glm::dvec3(normals[v])), -1.0, 1.0);
            out.max_normal_deg = std::max(out.max_normal_deg, std::acos(cosang) * 180.0 / M_PI);
        }
    }
    return out;
}

}  // namespace cad2sg::detail
