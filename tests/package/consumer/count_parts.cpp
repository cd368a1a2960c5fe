// Reads a CAD file with an installed cad2sg and prints what it holds, one "key value" per line:
//   count_parts FILE [OUT.glb]
// parts (part instances), nodes, flat_parts (the same scene restructured flat), samples (the
// catalogue's size), orbit_keyframes (a camera path), and with OUT.glb written_triangles.
// Exit 2 with the library's message on bad input.
#include <cstdio>
#include <exception>

#include "cad2sg/converters/gltf_writer.h"
#include "cad2sg/converters/restructure.h"
#include "cad2sg/graph/errors.h"
#include "cad2sg/importers/importer.h"
#include "cad2sg/render/camera_path.h"
#include "cad2sg/samples/samples.h"

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: count_parts FILE [OUT.glb]\n");
        return 64;
    }
    try {
        cad2sg::ImportOptions opt;
        cad2sg::ImportReport report;
        const cad2sg::Scene scene = cad2sg::import_file(argv[1], opt, report);
        const cad2sg::SceneStats st = cad2sg::compute_stats(scene);
        std::printf("parts %zu\nnodes %zu\n", st.parts, st.nodes);
        cad2sg::RestructureReport flat;
        (void)cad2sg::restructure(scene, cad2sg::parse_structure("flat"), &flat);
        std::printf("flat_parts %zu\n", flat.parts);
        std::printf("samples %zu\n", cad2sg::samples::catalogue().size());
        const auto path = cad2sg::render::CameraPath::orbit(scene.world_bounds[0], {0, 0, 1});
        std::printf("orbit_keyframes %zu\n", path.keyframes().size());
        if (argc > 2) {
            const auto w = cad2sg::write_gltf(scene, argv[2]);
            std::printf("written_triangles %zu\n", w.triangles);
        }
    } catch (const cad2sg::InputError& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 1;
    }
    return 0;
}
