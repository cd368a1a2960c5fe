// TEMPORARY placeholder until the glTF writer lands; delete this file with it.
#include "cad2sg/converters/gltf_writer.h"
#include "cad2sg/graph/errors.h"
namespace cad2sg {
GltfWriteReport write_gltf(const Scene&, const std::filesystem::path& out, const GltfWriteOptions&) {
    throw OutputError(out.string() + ": glTF writer not built yet");
}
}  // namespace cad2sg
