#include "ap242_tessellated.h"

#include "cad2sg/graph/errors.h"

namespace cad2sg::detail {

bool Ap242Tessellated::contains_tessellation(const std::filesystem::path&) { return true; }

Scene Ap242Tessellated::read(const std::filesystem::path& path, double, ImportReport&) {
    throw InputError(path.string(), "tessellated AP242 geometry is not supported");
}

}  // namespace cad2sg::detail
