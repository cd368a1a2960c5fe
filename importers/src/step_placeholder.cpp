// TEMPORARY placeholder until the step importer lands; delete this file with it.
#include "registry.h"
namespace cad2sg::detail {
std::unique_ptr<Importer> make_step_importer() { return nullptr; }
}  // namespace cad2sg::detail
