#include "occlusion_techniques.h"

namespace cad2sg::render {

void add_occlusion_techniques(std::vector<Technique>& t) {
    add_oracle_technique(t);
    add_odt_technique(t);
    add_zread_technique(t);
    add_chc_technique(t);
    add_hiz_technique(t);
    add_cpu_avoidance_techniques(t);
    add_auto_technique(t);
}

}  // namespace cad2sg::render
