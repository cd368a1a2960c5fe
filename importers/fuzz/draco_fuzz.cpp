// libFuzzer entry point for Draco payloads (KHR_draco_mesh_compression) through the glTF
// reader: the input is the bufferView of a fixed glb whose one primitive is Draco
// compressed (POSITION attribute 0, NORMAL 1; 24 vertices, 36 indices as the seed, a
// cad2sg-written box), so every mutation reaches draco::Decoder and
// the checks on what it returns. InputError or a valid Scene; anything else is a bug.
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>

#include "cad2sg/graph/errors.h"
#include "cad2sg/importers/importer.h"
#include "fuzz_file.h"

namespace cad2sg::detail {
std::unique_ptr<Importer> make_gltf_importer();  // gltf_importer.cpp
}

namespace {

void put_u32(std::string& s, uint32_t v) {
    for (int i = 0; i < 4; ++i) s += static_cast<char>((v >> (8 * i)) & 0xFF);
}

std::string glb_around(const uint8_t* data, size_t size) {
    const std::string n = std::to_string(size);
    std::string json =
        R"({"asset":{"version":"2.0"},"extensionsUsed":["KHR_draco_mesh_compression"],)"
        R"("extensionsRequired":["KHR_draco_mesh_compression"],"scene":0,"scenes":[{"nodes":[0]}],)"
        R"("nodes":[{"mesh":0}],"meshes":[{"primitives":[{"attributes":{"POSITION":0,"NORMAL":1},)"
        R"("indices":2,"extensions":{"KHR_draco_mesh_compression":{"bufferView":0,)"
        R"("attributes":{"POSITION":0,"NORMAL":1}}}}]}],"accessors":[)"
        R"({"componentType":5126,"count":24,"type":"VEC3","min":[0,0,0],"max":[1,1,1]},)"
        R"({"componentType":5126,"count":24,"type":"VEC3"},)"
        R"({"componentType":5123,"count":36,"type":"SCALAR"}],)"
        R"("bufferViews":[{"buffer":0,"byteLength":)" +
        n + R"(}],"buffers":[{"byteLength":)" + n + "}]}";
    while (json.size() % 4) json += ' ';
    std::string bin(reinterpret_cast<const char*>(data), size);
    while (bin.size() % 4) bin += '\0';
    std::string out = "glTF";
    put_u32(out, 2);
    put_u32(out, static_cast<uint32_t>(12 + 8 + json.size() + 8 + bin.size()));
    put_u32(out, static_cast<uint32_t>(json.size()));
    put_u32(out, 0x4E4F534A);
    out += json;
    put_u32(out, static_cast<uint32_t>(bin.size()));
    put_u32(out, 0x004E4942);
    out += bin;
    return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string file = glb_around(data, size);
    const auto& path = cad2sg::fuzz::write_input(reinterpret_cast<const uint8_t*>(file.data()),
                                                 file.size(), ".glb");
    static const auto importer = cad2sg::detail::make_gltf_importer();
    cad2sg::ImportOptions opt;
    cad2sg::ImportReport report;
    try {
        const cad2sg::Scene s = importer->read(path, opt, report);
        if (!s.validate(1).empty()) std::abort();
    } catch (const cad2sg::InputError&) {
    }
    return 0;
}
