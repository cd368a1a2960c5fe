#include "occlusion_techniques.h"

namespace cad2sg::render {

void add_occlusion_techniques(std::vector<Technique>& t) {
    add_oracle_technique(t);
}

}  // namespace cad2sg::render
