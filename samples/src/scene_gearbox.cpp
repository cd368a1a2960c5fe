// gearbox: a small two-stage (input -> counter shaft -> output) gearbox, coaxial input and
// output as in a real manual gearbox. Housing and cover, three shafts, four gears, six
// bearings (one product), bolt+washer sub-assemblies shared many times. The bundled
// samples/data/gearbox.step is this sample at scale 1, seed 1.
#include <cmath>

#include "design.h"

namespace cad2sg::samples::detail {

Design make_gearbox(double scale, uint64_t seed) {
    Design d;
    Rng rng(seed);
    const Rgb cast{0.38, 0.45, 0.52}, steel{0.72, 0.73, 0.75}, dark{0.15, 0.15, 0.17},
        zinc{0.85, 0.78, 0.45}, bronze{0.70, 0.48, 0.22}, green{0.20, 0.55, 0.30}, red{0.80, 0.12, 0.10};
    const double X = 320, Y0 = -40, Y1 = 240, Z = 180, wall = 12, zc = 80;
    const double y_in = 55, y_ct = 145;  // shaft axes; centre distance 90 = 33+57 = 28+62

    // Housing: base, four walls and bearing bosses, one part (open at the top).
    Part housing = part("housing", cast, {});
    housing.prims.push_back(box(X, Y1 - Y0, 15, translate(0, Y0, 0)));
    housing.prims.push_back(box(X, wall, Z - 15, translate(0, Y0, 15)));
    housing.prims.push_back(box(X, wall, Z - 15, translate(0, Y1 - wall, 15)));
    housing.prims.push_back(box(wall, Y1 - Y0 - 2 * wall, Z - 15, translate(0, Y0 + wall, 15)));
    housing.prims.push_back(box(wall, Y1 - Y0 - 2 * wall, Z - 15, translate(X - wall, Y0 + wall, 15)));
    for (double y : {y_in, y_ct})
        for (double x : {-10.0, X})
            housing.prims.push_back(ring(26, 42, 10, translate(x, y, zc) * rotate_y(M_PI / 2)));
    const uint32_t p_housing = d.add_part(housing);
    const uint32_t p_cover = d.add_part(part("cover", cast, {box(X + 20, Y1 - Y0 + 20, 10)}));
    const uint32_t p_plug = d.add_part(part("oil_plug", dark, {ngon_prism(6, 12, 8), cylinder(7, 20, translate(0, 0, -20))}));
    const uint32_t p_breather = d.add_part(part("breather", dark, {cylinder(6, 25), cone(12, 4, 10, translate(0, 0, 25))}));
    const uint32_t p_plate = d.add_part(part("name_plate", steel, {box(80, 1, 40)}));

    // Bolt + washer: a shared sub-assembly (one product, many placements).
    const uint32_t p_bolt = d.add_part(part("bolt_M8", dark, {ngon_prism(6, 7.5, 5.5), cylinder(4, 30, translate(0, 0, -30))}));
    const uint32_t p_washer = d.add_part(part("washer_M8", zinc, {ring(4.3, 8.5, 1.6)}));
    Assembly bolt_asm{"bolt_set_M8", {}};
    bolt_asm.comps.push_back({true, p_bolt, translate(0, 0, 1.6), "bolt", {}});
    bolt_asm.comps.push_back({true, p_washer, glm::dmat4(1.0), "washer", {}});
    const uint32_t a_bolt = d.add_assembly(bolt_asm);

    // Bearings: outer and inner races with the ball set as a torus, one product for all six.
    Part bearing = part("bearing_6204", steel, {ring(20, 26, 14), ring(10, 15, 14), torus(17.5, 4.2, translate(0, 0, 7))});
    const uint32_t p_bearing = d.add_part(bearing);
    const uint32_t p_cap = d.add_part(part("bearing_cap", cast, {ring(16, 45, 8)}));

    // Gears (axis along x after rotate_y): small 12 teeth, large 24 teeth.
    const glm::dmat4 along_x = rotate_y(M_PI / 2);
    const uint32_t p_gear_s = d.add_part(part("gear_z10", bronze, {gear_prism(10, 28, 33, 30), ring(10, 20, 40, translate(0, 0, -5))}));
    const uint32_t p_gear_l = d.add_part(part("gear_z20", green, {gear_prism(20, 57, 62, 30), ring(12, 24, 40, translate(0, 0, -5))}));
    const uint32_t p_in = d.add_part(part("input_shaft", steel, {cylinder(10, 210, translate(-60, 0, 0) * along_x), cylinder(14, 30, translate(-60, 0, 0) * along_x)}));
    const uint32_t p_out = d.add_part(part("output_shaft", steel, {cylinder(10, 210, translate(170, 0, 0) * along_x), cylinder(14, 30, translate(350, 0, 0) * along_x)}));
    const uint32_t p_ct = d.add_part(part("counter_shaft", steel, {cylinder(10, 320, translate(0, 0, 0) * along_x)}));

    auto on_axis = [&](double x, double y) { return translate(x, y, zc) * along_x; };
    // Random phase of the teeth: the only seed-dependent placements.
    const double ph_s = rng.uniform(0, 2 * M_PI / 10), ph_l = rng.uniform(0, 2 * M_PI / 20);
    auto shaft_asm = [&](const char* name, uint32_t shaft, double y, std::vector<std::pair<uint32_t, double>> gears,
                         std::vector<double> bearings) {
        Assembly a{name, {}};
        a.comps.push_back({true, shaft, translate(0, y, zc), "shaft", {}});
        int k = 0;
        for (auto [g, x] : gears)
            a.comps.push_back({true, g, on_axis(x - 15, y) * rotate_z(g == p_gear_s ? ph_s : ph_l),
                               "gear_" + std::to_string(++k), {}});
        k = 0;
        for (double x : bearings)
            a.comps.push_back({true, p_bearing, on_axis(x - 7, y), "bearing_" + std::to_string(++k), {}});
        return d.add_assembly(a);
    };
    const uint32_t a_in = shaft_asm("input_shaft_assembly", p_in, y_in, {{p_gear_s, 60}}, {6, 150});
    const uint32_t a_out = shaft_asm("output_shaft_assembly", p_out, y_in, {{p_gear_l, 230}}, {170, X - 6});
    const uint32_t a_ct = shaft_asm("counter_shaft_assembly", p_ct, y_ct, {{p_gear_l, 60}, {p_gear_s, 230}}, {6, X - 6});

    Assembly top{"gearbox", {}};
    top.comps.push_back({true, p_housing, glm::dmat4(1.0), "housing", {}});
    top.comps.push_back({true, p_cover, translate(-10, Y0 - 10, Z), "cover", {}});
    top.comps.push_back({true, p_plug, translate(X / 2, Y0, 30) * rotate_x(M_PI / 2), "oil_plug", {}});
    top.comps.push_back({true, p_breather, translate(X / 2, Y1 / 2, Z + 10), "breather", {}});
    top.comps.push_back({true, p_plate, translate(120, Y0 - 1, 60), "name_plate", {}});
    top.comps.push_back({false, a_in, glm::dmat4(1.0), "input_shaft", {}});
    top.comps.push_back({false, a_ct, glm::dmat4(1.0), "counter_shaft", {}});
    // The output shaft carries an instance color (red) overriding its parts' colors.
    top.comps.push_back({false, a_out, glm::dmat4(1.0), "output_shaft", red});
    int caps = 0;
    for (double y : {y_in, y_ct})
        for (double x : {-18.0, X + 10.0}) {
            top.comps.push_back({true, p_cap, translate(x, y, zc) * along_x, "bearing_cap_" + std::to_string(++caps), {}});
            for (int b = 0; b < 4; ++b) {
                const double a = M_PI / 4 + b * M_PI / 2;
                const glm::dmat4 out_dir = x < 0 ? rotate_y(-M_PI / 2) : rotate_y(M_PI / 2);
                const double xf = x < 0 ? x : x + 8;
                top.comps.push_back({false, a_bolt, translate(xf, y + 32 * std::cos(a), zc + 32 * std::sin(a)) * out_dir,
                                     fmt_name("cap_bolt", caps * 10 + b), {}});
            }
        }
    // Cover bolts around the flange: 30 at scale 1.
    const int n_bolts = scaled(30, scale, 4);
    const int per_long = std::max(1, n_bolts * 10 / 30), per_short = std::max(1, (n_bolts - 2 * per_long) / 2);
    int nb = 0;
    auto cover_bolt = [&](double x, double y) {
        top.comps.push_back({false, a_bolt, translate(x, y, Z + 10), fmt_name("cover_bolt", ++nb), {}});
    };
    for (int i = 0; i < per_long; ++i) {
        const double x = 10 + (X - 20) * (i + 0.5) / per_long;
        cover_bolt(x, Y0 + 6);
        cover_bolt(x, Y1 - 6);
    }
    for (int i = 0; i < per_short; ++i) {
        const double y = Y0 + 20 + (Y1 - Y0 - 40) * (i + 0.5) / per_short;
        cover_bolt(6, y);
        cover_bolt(X - 6, y);
    }
    d.add_assembly(top);
    return d;
}

}  // namespace cad2sg::samples::detail
