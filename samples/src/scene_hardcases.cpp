// hardcases: a small assembly built to break naive code. Each case is one sub-assembly with a
// name saying what it tests:
//  * far_offset: a 1 m box and a 1e-5 m cube 1 mm apart, placed 1e6 m from the origin
//    (float positions in world space lose the small cube entirely);
//  * tiny_near_origin: the same pair at the origin (scene spans 12 orders of magnitude);
//  * mirrored: an asymmetric bracket and its mirror image (det -1 baked into the B-rep; see
//    below why STEP cannot carry it in a placement);
//  * zero_thickness: single planar faces (no volume; back faces visible);
//  * shared_1000: one bolt product placed 1,000 times (scale 1);
//  * deep_chain: sub-assemblies nested 200 deep (scale 1), each with one marker part;
//  * coincident: two instances of one product at the same placement, and two products with
//    identical geometry at the same placement (z-fighting, duplicate detection).
#include <cmath>

#include "design.h"

namespace cad2sg::samples::detail {

Design make_hardcases(double scale, uint64_t seed) {
    Design d;
    Rng rng(seed);
    const Rgb grey{0.6, 0.6, 0.6}, red{0.85, 0.1, 0.1}, blue{0.15, 0.3, 0.85}, yellow{0.9, 0.8, 0.1},
        green{0.2, 0.7, 0.3};

    const uint32_t p_big = d.add_part(part("box_1m", grey, {box(1000, 1000, 1000)}));
    const uint32_t p_tiny = d.add_part(part("cube_10um", red, {box(0.01, 0.01, 0.01)}));
    Assembly pair{"big_and_tiny", {}};
    pair.comps.push_back({true, p_big, glm::dmat4(1.0), "box_1m", {}});
    pair.comps.push_back({true, p_tiny, translate(1001, 500, 500), "cube_10um", {}});
    const uint32_t a_pair = d.add_assembly(pair);

    // An L-shaped bracket with a hole boss on one side only: its mirror image is distinct.
    const uint32_t p_bracket = d.add_part(part("bracket_L", blue,
        {box(200, 40, 10), box(10, 40, 120), cylinder(12, 30, translate(160, 20, 10))}));
    // STEP AP214 places components with AXIS2_PLACEMENT_3D, which is right-handed by
    // construction, and OCCT refuses a located shape with a negative scale: a mirrored
    // instance is therefore written the way CAD systems export one, as a product whose
    // geometry is the mirror image (det -1 baked into the B-rep, faces re-oriented).
    Part mirrored_bracket = d.parts[p_bracket];
    mirrored_bracket.name = "bracket_L_mirrored";
    for (auto& q : mirrored_bracket.prims) q.at = mirror_x() * q.at;
    const uint32_t p_bracket_m = d.add_part(mirrored_bracket);
    Assembly mirrored{"mirrored", {}};
    mirrored.comps.push_back({true, p_bracket, translate(250, 0, 0), "bracket", {}});
    mirrored.comps.push_back({true, p_bracket_m, translate(-250, 0, 0), "bracket_mirrored", {}});
    mirrored.comps.push_back({true, p_bracket_m, translate(-250, 300, 0) * rotate_z(M_PI), "bracket_mirrored_turned", {}});
    const uint32_t a_mirrored = d.add_assembly(mirrored);

    const uint32_t p_sheet = d.add_part(part("sheet_zero_thickness", yellow, {face(1000, 500)}));
    const uint32_t p_fins = d.add_part(part("fins_zero_thickness", yellow,
        {face(300, 200, rotate_x(M_PI / 2)), face(300, 200, translate(0, 50, 0) * rotate_x(M_PI / 2)),
         face(300, 200, translate(0, 100, 0) * rotate_x(M_PI / 2))}));
    Assembly zero{"zero_thickness", {}};
    zero.comps.push_back({true, p_sheet, glm::dmat4(1.0), "sheet", {}});
    zero.comps.push_back({true, p_fins, translate(0, 600, 0), "fins", {}});
    const uint32_t a_zero = d.add_assembly(zero);

    const int n_shared = scaled(1000, scale, 2);
    const uint32_t p_bolt = d.add_part(part("bolt_shared", grey, {ngon_prism(6, 6, 4), cylinder(3, 16, translate(0, 0, -16))}));
    Assembly shared{"shared_" + std::to_string(n_shared), {}};
    const int cols = std::max(1, static_cast<int>(std::ceil(std::sqrt(n_shared * 1.6))));
    for (int i = 0; i < n_shared; ++i)
        shared.comps.push_back({true, p_bolt, translate(20.0 * (i % cols), 20.0 * (i / cols), 0) * rotate_z(rng.uniform(0, M_PI / 3)),
                                fmt_name("bolt", i), {}});
    const uint32_t a_shared = d.add_assembly(shared);

    // Built from the deepest level up (an assembly refers only to earlier ones).
    const int depth = scaled(200, scale, 2);
    const uint32_t p_marker = d.add_part(part("chain_marker", green, {box(8, 8, 8)}));
    uint32_t a_chain = 0;
    for (int level = depth; level >= 1; --level) {
        Assembly a{fmt_name("chain_level", level), {}};
        a.comps.push_back({true, p_marker, glm::dmat4(1.0), "marker", {}});
        if (level < depth) a.comps.push_back({false, a_chain, translate(10, 0, 2) * rotate_z(0.05), fmt_name("level", level + 1), {}});
        a_chain = d.add_assembly(a);
    }

    const uint32_t p_twin_a = d.add_part(part("twin_a", red, {box(100, 100, 100)}));
    const uint32_t p_twin_b = d.add_part(part("twin_b", blue, {box(100, 100, 100)}));
    Assembly coincident{"coincident", {}};
    coincident.comps.push_back({true, p_twin_a, glm::dmat4(1.0), "same_product_1", {}});
    coincident.comps.push_back({true, p_twin_a, glm::dmat4(1.0), "same_product_2", {}});
    coincident.comps.push_back({true, p_twin_a, translate(200, 0, 0), "equal_geometry_1", {}});
    coincident.comps.push_back({true, p_twin_b, translate(200, 0, 0), "equal_geometry_2", {}});
    const uint32_t a_coincident = d.add_assembly(coincident);

    Assembly top{"hardcases", {}};
    top.comps.push_back({false, a_pair, translate(1e9, 0, 0), "far_offset", {}});
    top.comps.push_back({false, a_pair, translate(-3000, 0, 0), "tiny_near_origin", {}});
    top.comps.push_back({false, a_mirrored, translate(0, -2000, 0), "mirrored", {}});
    top.comps.push_back({false, a_zero, translate(0, 2000, 0), "zero_thickness", {}});
    top.comps.push_back({false, a_shared, translate(2000, 0, 0), "shared", {}});
    top.comps.push_back({false, a_chain, translate(0, 0, 2000), "deep_chain", {}});
    top.comps.push_back({false, a_coincident, translate(-2000, -2000, 0), "coincident", {}});
    d.add_assembly(top);
    return d;
}

}  // namespace cad2sg::samples::detail
