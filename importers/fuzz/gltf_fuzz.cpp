// libFuzzer entry point for the glTF/glb reader (gltf_importer.cpp): the JSON, the glb
// chunks, accessors, buffer views and the Draco payloads of KHR_draco_mesh_compression (the
// seeds hold plain, quantized and Draco files). Any input must import into a Scene that
// validates or throw InputError; anything else is a bug.
#include <cstdint>
#include <cstdlib>
#include <memory>

#include "cad2sg/graph/errors.h"
#include "cad2sg/importers/importer.h"
#include "fuzz_file.h"

namespace cad2sg::detail {
std::unique_ptr<Importer> make_gltf_importer();  // gltf_importer.cpp
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    // The first byte picks the container, so that both parsers see every input.
    const bool glb = size > 0 && (data[0] & 1);
    const auto& path = cad2sg::fuzz::write_input(data, size, glb ? ".glb" : ".gltf");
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
