#include "registry.h"

namespace cad2sg::detail {

// Factories, one per importer source file.
std::unique_ptr<Importer> make_step_importer();
std::unique_ptr<Importer> make_iges_importer();
std::unique_ptr<Importer> make_obj_importer();
std::unique_ptr<Importer> make_gltf_importer();

std::vector<std::unique_ptr<Importer>> make_importers() {
    std::vector<std::unique_ptr<Importer>> v;
    // Order matters for sniffing only where two formats could claim the same head.
    for (auto f : {make_step_importer, make_iges_importer, make_gltf_importer, make_obj_importer}) {
        if (auto imp = f()) v.push_back(std::move(imp));
    }
    return v;
}

}  // namespace cad2sg::detail
