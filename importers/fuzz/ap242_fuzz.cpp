// libFuzzer entry point for the AP242 tessellated reader (ap242_tessellated.cpp): any text
// either reads into a Scene that validates or throws InputError (NoGeometryError included).
#include <cstdint>
#include <cstdlib>
#include <string>

#include "ap242_tessellated.h"
#include "cad2sg/graph/errors.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string text(reinterpret_cast<const char*>(data), size);
    cad2sg::ImportReport report;
    try {
        (void)cad2sg::detail::Ap242Tessellated::count_items("fuzz.step", text);
        const cad2sg::Scene s =
            cad2sg::detail::Ap242Tessellated::read("fuzz.step", text, 0.001, report);
        if (!s.validate(1).empty()) std::abort();
    } catch (const cad2sg::InputError&) {
    }
    return 0;
}
