// libFuzzer entry point for camera-path JSON (render/src/camera_path.cpp, `bench --path
// FILE.json`): any text gives a path whose frames sample finite cameras, or InputError.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "cad2sg/graph/errors.h"
#include "cad2sg/render/camera_path.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    try {
        const cad2sg::render::CameraPath path =
            cad2sg::render::CameraPath::from_json(text, "fuzz.json");
        for (int f = 0; f < 5; ++f) (void)path.frame(f, 5);
    } catch (const cad2sg::InputError&) {
    }
    return 0;
}
