// glTF buffer plumbing shared by the writer's parts (private to converters): buffer views in
// buffer 0, accessors, and the attribute clean-ups the Khronos validator insists on.
#pragma once

#include <tiny_gltf.h>

#include <cstddef>
#include <glm/glm.hpp>
#include <span>
#include <utility>
#include <vector>

namespace cad2sg::detail {

constexpr int kArrayBuffer = TINYGLTF_TARGET_ARRAY_BUFFER;                 // 34962
constexpr int kElementArrayBuffer = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;  // 34963
/// glb chunk lengths are uint32; keep a margin for the JSON chunk and headers.
constexpr size_t kMaxBufferBytes = 0xFFFFFFFFull - (64u << 20);

/// Appends byte ranges to buffer 0 as buffer views, each starting 4-byte aligned.
class BufferWriter {
  public:
    explicit BufferWriter(tinygltf::Model& m);
    /// Returns the new buffer view's index. `target` 0 = none (Draco payloads). `stride`
    /// must be given for vertex data that several accessors share. Throws OutputError past
    /// the glb limit.
    int add_view(const void* data, size_t bytes, int target, int stride = 0);

  private:
    tinygltf::Model& model_;
};

/// Appends an accessor to `m`; returns its index.
int add_accessor(tinygltf::Model& m, int view, size_t byte_offset, int component, int type,
                 size_t count, std::vector<double> mn = {}, std::vector<double> mx = {});

/// Float min/max of positions, as the validator compares them with the float data exactly.
std::pair<std::vector<double>, std::vector<double>> position_min_max(std::span<const glm::vec3> p);

/// Unit normals (the validator checks unit length); degenerate ones become +Z, counted in
/// `repaired`.
std::vector<glm::vec3> unit_normals(std::span<const glm::vec3> n, size_t& repaired);

/// Colours clamped to [0, 1].
std::vector<glm::vec4> clamped_colors(std::span<const glm::vec4> c);

}  // namespace cad2sg::detail
