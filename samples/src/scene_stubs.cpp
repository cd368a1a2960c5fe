#include "design.h"
namespace cad2sg::samples::detail {
Design make_boombox(double s, uint64_t seed) { return make_gearbox(s, seed); }
Design make_f1(double s, uint64_t seed) { return make_gearbox(s, seed); }
Design make_f1anim(double s, uint64_t seed) { return make_gearbox(s, seed); }
Design make_city(double s, uint64_t seed) { return make_gearbox(s, seed); }
Design make_bigcity(double s, uint64_t seed) { return make_gearbox(s, seed); }
}
