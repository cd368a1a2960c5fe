// glTF buffer plumbing (see gltf_buffers.h).
#include "gltf_buffers.h"

#include <cmath>
#include <cstring>
#include <limits>

#include "cad2sg/graph/errors.h"

namespace cad2sg::detail {

BufferWriter::BufferWriter(tinygltf::Model& m) : model_(m) {
    if (model_.buffers.empty()) model_.buffers.emplace_back();
}

int BufferWriter::add_view(const void* data, size_t bytes, int target, int stride) {
    auto& buf = model_.buffers[0].data;
    const size_t offset = buf.size();
    if (offset + bytes + 4 > kMaxBufferBytes)
        throw OutputError("glTF buffer would exceed 4 GiB (glb limit)");
    buf.resize(offset + bytes);
    if (bytes) std::memcpy(buf.data() + offset, data, bytes);
    buf.resize((buf.size() + 3) & ~size_t(3), 0);
    tinygltf::BufferView v;
    v.buffer = 0;
    v.byteOffset = offset;
    v.byteLength = bytes;
    v.target = target;
    v.byteStride = stride;  // 0 = not written (tightly packed)
    model_.bufferViews.push_back(std::move(v));
    return static_cast<int>(model_.bufferViews.size() - 1);
}

int add_accessor(tinygltf::Model& m, int view, size_t byte_offset, int component, int type,
                 size_t count, std::vector<double> mn, std::vector<double> mx) {
    tinygltf::Accessor a;
    a.bufferView = view;
    a.byteOffset = byte_offset;
    a.componentType = component;
    a.type = type;
    a.count = count;
    a.minValues = std::move(mn);
    a.maxValues = std::move(mx);
    m.accessors.push_back(std::move(a));
    return static_cast<int>(m.accessors.size() - 1);
}

std::pair<std::vector<double>, std::vector<double>> position_min_max(std::span<const glm::vec3> p) {
    glm::vec3 mn(std::numeric_limits<float>::max()), mx(-std::numeric_limits<float>::max());
    for (const glm::vec3& v : p) {
        mn = glm::min(mn, v);
        mx = glm::max(mx, v);
    }
    return {{mn.x, mn.y, mn.z}, {mx.x, mx.y, mx.z}};
}

std::vector<glm::vec3> unit_normals(std::span<const glm::vec3> n, size_t& repaired) {
    std::vector<glm::vec3> out(n.begin(), n.end());
    for (glm::vec3& v : out) {
        const float len = glm::length(v);
        if (!(len > 1e-20f) || !std::isfinite(len)) {
            v = glm::vec3(0, 0, 1);
            ++repaired;
        } else {
            v /= len;
        }
    }
    return out;
}

std::vector<glm::vec4> clamped_colors(std::span<const glm::vec4> c) {
    std::vector<glm::vec4> out(c.begin(), c.end());
    for (glm::vec4& v : out) v = glm::clamp(v, glm::vec4(0.0f), glm::vec4(1.0f));
    return out;
}

}  // namespace cad2sg::detail
