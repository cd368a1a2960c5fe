// picker: a cotton picker in the manner of the thesis's Cotton Picker (13,270 parts): a closed
// chassis around row units; each unit holds a spindle drum of bars, each bar a column of
// spindles, each spindle six small parts. Shared sub-assemblies all the way down (spindle,
// bar, drum, unit are one product each), so the STEP file stays small while the expanded
// scene has thousands of small detailed parts behind many layers (high depth complexity).
//
// Counts at scale 1: 12 units x (drum: 14 bars x (3 + 12 spindles x 6) + 10, doffer column
// 21, housing 19) = 12 x 1,100 = 13,200, plus 70 chassis parts = 13,270.
// Scale: units = round(12 s) (6 across, then more rows behind); below one unit the bars per
// drum shrink instead (round(168 s), at least 1).
#include <algorithm>
#include <cmath>

#include "design.h"

namespace cad2sg::samples::detail {

Design make_picker(double scale, uint64_t seed) {
    Design d;
    Rng rng(seed);
    const Rgb steel{0.70, 0.71, 0.73}, dark{0.12, 0.12, 0.13}, green{0.21, 0.48, 0.16},
        yellow{0.95, 0.78, 0.10}, rubber{0.08, 0.08, 0.08}, glass{0.55, 0.70, 0.80}, brass{0.70, 0.55, 0.25};
    const glm::dmat4 along_x = rotate_y(M_PI / 2);

    // Spindle (axis +x): shaft, tip, bushing, gear, washer, nut.
    Assembly spindle{"spindle", {}};
    auto sp = [&](const char* n, Rgb c, Prim p) {
        spindle.comps.push_back({true, d.add_part(part(n, c, {std::move(p)})), glm::dmat4(1.0), n, {}});
    };
    sp("spindle_shaft", steel, cylinder(6, 100, translate(30, 0, 0) * along_x));
    sp("spindle_tip", steel, cone(6, 1.5, 25, translate(130, 0, 0) * along_x));
    sp("spindle_bushing", brass, ring(6, 10, 14, translate(14, 0, 0) * along_x));
    sp("spindle_gear", steel, gear_prism(8, 9, 12, 8, translate(4, 0, 0) * along_x));
    sp("spindle_washer", steel, ring(6.5, 11, 2, translate(28, 0, 0) * along_x));
    sp("spindle_nut", dark, ngon_prism(6, 9, 6, translate(-3, 0, 0) * along_x));
    const uint32_t a_spindle = d.add_assembly(spindle);

    // Bar (vertical): tube, two caps, 12 spindles.
    const int spindles_per_bar = 12;
    Assembly bar{"spindle_bar", {}};
    bar.comps.push_back({true, d.add_part(part("bar_tube", steel, {cylinder(20, 1400)})), glm::dmat4(1.0), "tube", {}});
    const uint32_t p_cap = d.add_part(part("bar_cap", dark, {cylinder(24, 20)}));
    bar.comps.push_back({true, p_cap, translate(0, 0, -20), "cap_bottom", {}});
    bar.comps.push_back({true, p_cap, translate(0, 0, 1400), "cap_top", {}});
    for (int k = 0; k < spindles_per_bar; ++k)
        bar.comps.push_back({false, a_spindle, translate(15, 0, 90 + 110.0 * k), fmt_name("spindle", k + 1), {}});
    const uint32_t a_bar = d.add_assembly(bar);

    const int units = scaled(12, scale);
    const int bars = units > 1 ? 14 : std::clamp(scaled(168, scale), 1, 14);

    // Drum (vertical axis): 10 parts and the bars on a 150 mm circle.
    Assembly drum{"spindle_drum", {}};
    auto dp = [&](const char* n, Rgb c, std::vector<Prim> p, const glm::dmat4& at) {
        drum.comps.push_back({true, d.add_part(part(n, c, std::move(p))), at, n, {}});
    };
    dp("drum_column", steel, {cylinder(60, 1500)}, translate(0, 0, -50));
    const uint32_t p_plate = d.add_part(part("drum_plate", yellow, {cylinder(200, 20)}));
    drum.comps.push_back({true, p_plate, translate(0, 0, -40), "plate_bottom", {}});
    drum.comps.push_back({true, p_plate, translate(0, 0, 1420), "plate_top", {}});
    dp("cam_track", dark, {ring(150, 175, 30)}, translate(0, 0, 1450));
    const uint32_t p_bearing = d.add_part(part("drum_bearing", steel, {ring(60, 80, 25)}));
    drum.comps.push_back({true, p_bearing, translate(0, 0, -75), "bearing_bottom", {}});
    drum.comps.push_back({true, p_bearing, translate(0, 0, 1450), "bearing_top", {}});
    dp("drum_gear", steel, {gear_prism(24, 90, 100, 25)}, translate(0, 0, 1480));
    const uint32_t p_pad = d.add_part(part("moistener_pad", green, {box(30, 120, 1200)}));
    for (int k = 0; k < 3; ++k)
        drum.comps.push_back({true, p_pad, rotate_z(2.0 + 0.35 * k) * translate(290, -60, 100), fmt_name("moistener_pad", k + 1), {}});
    for (int b = 0; b < bars; ++b) {
        const double a = 2.0 * M_PI * b / 14;
        drum.comps.push_back({false, a_bar, rotate_z(a) * translate(150, 0, 0), fmt_name("bar", b + 1), {}});
    }
    const uint32_t a_drum = d.add_assembly(drum);

    // Doffer column: shaft and 20 discs.
    Assembly doffer{"doffer_column", {}};
    doffer.comps.push_back({true, d.add_part(part("doffer_shaft", steel, {cylinder(25, 1450)})), glm::dmat4(1.0), "shaft", {}});
    const uint32_t p_disc = d.add_part(part("doffer_disc", dark, {cylinder(130, 8), cylinder(40, 20)}));
    for (int k = 0; k < 20; ++k)
        doffer.comps.push_back({true, p_disc, translate(0, 0, 100 + 62.0 * k), fmt_name("disc", k + 1), {}});
    const uint32_t a_doffer = d.add_assembly(doffer);

    // Row unit: housing (19 parts) around the drum and doffer. Unit frame: x 0..700, y 0..900, z 0..1800.
    const double UX = 700, UY = 900, UZ = 1800;
    Assembly unit_tmpl{"row_unit", {}};
    auto up = [&](const char* n, Rgb c, std::vector<Prim> p, const glm::dmat4& at = glm::dmat4(1.0)) {
        unit_tmpl.comps.push_back({true, d.add_part(part(n, c, std::move(p))), at, n, {}});
    };
    const uint32_t p_side = d.add_part(part("unit_side_wall", yellow, {box(8, UY, UZ)}));
    unit_tmpl.comps.push_back({true, p_side, glm::dmat4(1.0), "side_wall_left", {}});
    unit_tmpl.comps.push_back({true, p_side, translate(UX - 8, 0, 0), "side_wall_right", {}});
    up("unit_back_wall", yellow, {box(UX - 16, 8, UZ)}, translate(8, UY - 8, 0));
    up("unit_front_door", yellow, {box(UX - 16, 8, UZ - 200), cylinder(15, 150, translate(UX / 2, -15, UZ / 2))}, translate(8, 0, 100));
    up("unit_top_cover", yellow, {box(UX, UY, 10)}, translate(0, 0, UZ));
    up("unit_bottom_pan", dark, {box(UX, UY, 10)}, translate(0, 0, -10));
    const uint32_t p_lifter = d.add_part(part("stalk_lifter", yellow, {cone(60, 10, 500, rotate_x(-M_PI / 2))}));
    for (int k = 0; k < 4; ++k)
        unit_tmpl.comps.push_back({true, p_lifter, translate(90 + 170.0 * k, 0, 60), fmt_name("stalk_lifter", k + 1), {}});
    const uint32_t p_rail = d.add_part(part("guide_rail", steel, {box(20, UY - 40, 40)}));
    unit_tmpl.comps.push_back({true, p_rail, translate(60, 20, 300), "guide_rail_left", {}});
    unit_tmpl.comps.push_back({true, p_rail, translate(UX - 80, 20, 300), "guide_rail_right", {}});
    const uint32_t p_brace = d.add_part(part("brace", dark, {box(UX - 16, 40, 40)}));
    for (int k = 0; k < 3; ++k)
        unit_tmpl.comps.push_back({true, p_brace, translate(8, UY - 60, 400 + 450.0 * k), fmt_name("brace", k + 1), {}});
    const uint32_t p_hinge = d.add_part(part("hinge", steel, {cylinder(12, 120)}));
    unit_tmpl.comps.push_back({true, p_hinge, translate(20, -12, 300), "hinge_low", {}});
    unit_tmpl.comps.push_back({true, p_hinge, translate(20, -12, 1300), "hinge_high", {}});
    up("unit_drive_shaft", steel, {cylinder(20, UX, along_x)}, translate(0, UY - 120, UZ - 80));
    up("unit_gearbox", dark, {box(160, 140, 120)}, translate(UX / 2 - 80, UY - 200, UZ - 150));
    const glm::dmat4 drum_at = translate(UX * 0.5, UY * 0.42, 180);
    const glm::dmat4 doffer_at = translate(UX * 0.80, UY * 0.78, 200);

    // Each unit is its own assembly product only in the drum phase (a seed-dependent rotation);
    // the housing parts and sub-assemblies are shared.
    std::vector<uint32_t> unit_asm;
    for (int u = 0; u < units; ++u) {
        Assembly a = unit_tmpl;
        a.name = fmt_name("row_unit", u + 1);
        a.comps.push_back({false, a_drum, drum_at * rotate_z(rng.uniform(0, 2 * M_PI / 14)), "drum", {}});
        a.comps.push_back({false, a_doffer, doffer_at, "doffer", {}});
        unit_asm.push_back(d.add_assembly(std::move(a)));
    }

    // Chassis: a closed body around the units (6 panels), wheels, cab, beams, basket, engine.
    const int cols = std::min(units, 6), rows = (units + cols - 1) / cols;
    const double gap = 60, margin = 150;
    const double BX = cols * UX + (cols - 1) * gap + 2 * margin, BY = rows * UY + (rows - 1) * gap + 2 * margin,
                 BZ = UZ + 2 * margin, z0 = 600;
    Assembly top{"cotton_picker", {}};
    auto cp = [&](const char* n, Rgb c, std::vector<Prim> p, const glm::dmat4& at) {
        top.comps.push_back({true, d.add_part(part(n, c, std::move(p))), at, n, {}});
    };
    cp("floor_panel", green, {box(BX, BY, 12)}, translate(0, 0, z0 - 12));
    cp("roof_panel", green, {box(BX, BY, 12)}, translate(0, 0, z0 + BZ));
    const uint32_t p_fb = d.add_part(part("front_back_panel", green, {box(BX, 12, BZ)}));
    top.comps.push_back({true, p_fb, translate(0, -12, z0), "front_panel", {}});
    top.comps.push_back({true, p_fb, translate(0, BY, z0), "back_panel", {}});
    const uint32_t p_lr = d.add_part(part("side_panel", green, {box(12, BY, BZ)}));
    top.comps.push_back({true, p_lr, translate(-12, 0, z0), "left_panel", {}});
    top.comps.push_back({true, p_lr, translate(BX, 0, z0), "right_panel", {}});
    // Wheels: tire, rim, hub, axis along x.
    const uint32_t p_tire = d.add_part(part("tire", rubber, {torus(450, 150)}));
    const uint32_t p_rim = d.add_part(part("rim", yellow, {cylinder(330, 260, translate(0, 0, -130))}));
    const uint32_t p_hub = d.add_part(part("hub", dark, {cylinder(90, 320, translate(0, 0, -160)), ngon_prism(6, 110, 30, translate(0, 0, 160))}));
    int wn = 0;
    for (double wy : {BY * 0.2, BY * 0.8})
        for (double wx : {-250.0, BX + 250.0}) {
            const glm::dmat4 at = translate(wx, wy, 600) * along_x;
            ++wn;
            top.comps.push_back({true, p_tire, at, fmt_name("tire", wn), {}});
            top.comps.push_back({true, p_rim, at, fmt_name("rim", wn), {}});
            top.comps.push_back({true, p_hub, at, fmt_name("hub", wn), {}});
        }
    // Cab on the roof at the front (10 parts).
    const double cx = BX / 2 - 800, cz = z0 + BZ + 12;
    cp("cab_frame", green, {box(1600, 1400, 60), box(60, 60, 1500, translate(0, 0, 60)), box(60, 60, 1500, translate(1540, 0, 60)),
                            box(60, 60, 1500, translate(0, 1340, 60)), box(60, 60, 1500, translate(1540, 1340, 60))}, translate(cx, 0, cz));
    const uint32_t p_glass = d.add_part(part("cab_window", glass, {box(1480, 10, 1400)}));
    top.comps.push_back({true, p_glass, translate(cx + 60, 20, cz + 80), "window_front", {}});
    top.comps.push_back({true, p_glass, translate(cx + 60, 1370, cz + 80), "window_back", {}});
    const uint32_t p_glass_side = d.add_part(part("cab_side_window", glass, {box(10, 1280, 1400)}));
    top.comps.push_back({true, p_glass_side, translate(cx + 20, 60, cz + 80), "window_left", {}});
    top.comps.push_back({true, p_glass_side, translate(cx + 1570, 60, cz + 80), "window_right", {}});
    cp("cab_roof", yellow, {box(1700, 1500, 80)}, translate(cx - 50, -50, cz + 1560));
    cp("seat", dark, {box(500, 500, 120), box(500, 100, 600, translate(0, 400, 120))}, translate(cx + 550, 700, cz + 60));
    cp("steering_wheel", dark, {torus(180, 15)}, translate(cx + 800, 450, cz + 800) * rotate_x(-0.5));
    cp("steering_column", steel, {cylinder(25, 700)}, translate(cx + 800, 400, cz + 60));
    cp("pedals", dark, {box(80, 30, 200), box(80, 30, 200, translate(150, 0, 0))}, translate(cx + 700, 200, cz + 60));
    // Beams under the body (20).
    const uint32_t p_beam_x = d.add_part(part("beam_long", dark, {box(BX, 120, 160)}));
    const uint32_t p_beam_y = d.add_part(part("beam_cross", dark, {box(120, BY, 160)}));
    for (int k = 0; k < 10; ++k)
        top.comps.push_back({true, p_beam_x, translate(0, BY * k / 10.0, z0 - 172), fmt_name("beam_long", k + 1), {}});
    for (int k = 0; k < 10; ++k)
        top.comps.push_back({true, p_beam_y, translate(BX * k / 9.0 - (k == 9 ? 120 : 0), 0, z0 - 332), fmt_name("beam_cross", k + 1), {}});
    // Basket on the roof behind the cab: 4 posts, 8 mesh panels.
    const double bx0 = 200, by0 = 1600, bz0 = z0 + BZ + 12, bw = BX - 400, bd = std::max(BY - 1800, 600.0), bh = 1800;
    const uint32_t p_post = d.add_part(part("basket_post", yellow, {box(80, 80, bh)}));
    int pn = 0;
    for (double px : {bx0, bx0 + bw - 80})
        for (double py : {by0, by0 + bd - 80}) top.comps.push_back({true, p_post, translate(px, py, bz0), fmt_name("basket_post", ++pn), {}});
    const uint32_t p_mesh_x = d.add_part(part("basket_panel_long", steel, {box(bw, 6, bh / 2)}));
    const uint32_t p_mesh_y = d.add_part(part("basket_panel_short", steel, {box(6, bd, bh / 2)}));
    for (int lv = 0; lv < 2; ++lv) {
        top.comps.push_back({true, p_mesh_x, translate(bx0, by0, bz0 + lv * bh / 2), fmt_name("basket_front", lv + 1), {}});
        top.comps.push_back({true, p_mesh_x, translate(bx0, by0 + bd - 6, bz0 + lv * bh / 2), fmt_name("basket_back", lv + 1), {}});
        top.comps.push_back({true, p_mesh_y, translate(bx0, by0, bz0 + lv * bh / 2), fmt_name("basket_left", lv + 1), {}});
        top.comps.push_back({true, p_mesh_y, translate(bx0 + bw - 6, by0, bz0 + lv * bh / 2), fmt_name("basket_right", lv + 1), {}});
    }
    // Engine bay behind the body (10).
    const double ey = BY + 12;
    cp("engine_block", dark, {box(1200, 900, 800)}, translate(BX / 2 - 600, ey, z0));
    cp("radiator", steel, {box(1400, 80, 900)}, translate(BX / 2 - 700, ey + 950, z0));
    cp("exhaust_pipe", dark, {cylinder(60, 1800)}, translate(BX / 2 + 400, ey + 400, z0 + 800));
    cp("fuel_tank", green, {box(700, 600, 600)}, translate(BX / 2 - 1400, ey, z0));
    cp("air_filter", dark, {cylinder(150, 500)}, translate(BX / 2 - 300, ey + 300, z0 + 800));
    cp("hydraulic_tank", yellow, {cylinder(200, 700, along_x)}, translate(BX / 2 + 650, ey + 300, z0 + 250));
    const uint32_t p_hcyl = d.add_part(part("hydraulic_cylinder", steel, {cylinder(50, 900), cylinder(25, 600, translate(0, 0, 900))}));
    for (int k = 0; k < 4; ++k)
        top.comps.push_back({true, p_hcyl, translate(300 + (BX - 600) * k / 3.0, -200, 200) * rotate_x(-0.6), fmt_name("hydraulic_cylinder", k + 1), {}});

    for (int u = 0; u < units; ++u) {
        const int c = u % cols, r = u / cols;
        top.comps.push_back({false, unit_asm[u], translate(margin + c * (UX + gap), margin + r * (UY + gap), z0 + margin),
                             fmt_name("row_unit", u + 1), {}});
    }
    d.add_assembly(top);
    return d;
}

}  // namespace cad2sg::samples::detail
