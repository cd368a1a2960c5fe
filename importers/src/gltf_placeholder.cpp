// TEMPORARY placeholder until the gltf importer lands; delete this file with it.
#include "registry.h"
namespace cad2sg::detail {
std::unique_ptr<Importer> make_gltf_importer() { return nullptr; }
}  // namespace cad2sg::detail
