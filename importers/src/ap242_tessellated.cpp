// AP242 tessellated geometry. OpenCASCADE 7.6's STEP reader transfers no shape from
// TRIANGULATED_FACE / COMPLEX_TRIANGULATED_FACE / TRIANGULATED_SURFACE_SET; until a reader of
// these entities lands here, such a file fails with a message saying so (never an empty
// success).
#include "ap242_tessellated.h"

#include <fstream>
#include <string>

#include "cad2sg/graph/errors.h"

namespace cad2sg::detail {

bool Ap242Tessellated::contains_tessellation(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::string chunk(1 << 20, '\0');
    std::string carry;
    while (in) {
        in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
        const std::string text = carry + chunk.substr(0, static_cast<size_t>(in.gcount()));
        if (text.find("TRIANGULATED_FACE") != std::string::npos ||
            text.find("TRIANGULATED_SURFACE_SET") != std::string::npos)
            return true;
        carry = text.size() > 32 ? text.substr(text.size() - 32) : text;
    }
    return false;
}

Scene Ap242Tessellated::read(const std::filesystem::path& path, double, ImportReport&) {
    throw InputError(path.string(),
                     "tessellated AP242 geometry is not supported (the file holds "
                     "TRIANGULATED_FACE/COMPLEX_TRIANGULATED_FACE entities and no B-rep)");
}

}  // namespace cad2sg::detail
