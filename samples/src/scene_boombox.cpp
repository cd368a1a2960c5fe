// boombox: a boom box in the manner of the thesis's Boom Box (~530 parts): a closed case with
// two speakers, two tweeters, a cassette deck, knobs and buttons, and three circuit boards
// densely populated with shared component products (resistors, capacitors, ICs, transistors).
// Counts at scale 1: 88 fixed parts + 3 boards + 439 components = 530. Scale multiplies the
// components (round(439 s), at least 3).
#include <cmath>

#include "design.h"

namespace cad2sg::samples::detail {

Design make_boombox(double scale, uint64_t seed) {
    Design d;
    Rng rng(seed);
    const Rgb black{0.08, 0.08, 0.09}, silver{0.75, 0.76, 0.78}, pcb{0.10, 0.45, 0.18}, tan{0.82, 0.70, 0.50},
        blue{0.15, 0.25, 0.70}, grey{0.35, 0.35, 0.37}, copper{0.72, 0.45, 0.20}, red{0.8, 0.1, 0.1};
    const double X = 520, Y = 170, Z = 300, t = 4;  // case, y = depth (front at y = 0)
    const glm::dmat4 facing = rotate_x(M_PI / 2);     // +z -> -y: out of the front
    Assembly top{"boombox", {}};
    auto add = [&](uint32_t p, const glm::dmat4& at, std::string n, std::optional<Rgb> c = {}) {
        top.comps.push_back({true, p, at, std::move(n), c});
    };
    auto one = [&](const char* n, Rgb c, std::vector<Prim> p, const glm::dmat4& at) {
        add(d.add_part(part(n, c, std::move(p))), at, n);
    };
    // Case (6) + handle (3) = 9.
    one("front_panel", silver, {box(X, t, Z)}, glm::dmat4(1.0));
    one("back_panel", black, {box(X, t, Z)}, translate(0, Y - t, 0));
    const uint32_t p_end = d.add_part(part("end_panel", black, {box(t, Y - 2 * t, Z)}));
    add(p_end, translate(0, t, 0), "end_left");
    add(p_end, translate(X - t, t, 0), "end_right");
    one("top_panel", black, {box(X - 2 * t, Y - 2 * t, t)}, translate(t, t, Z - t));
    one("bottom_panel", black, {box(X - 2 * t, Y - 2 * t, t)}, translate(t, t, 0));
    const uint32_t p_post = d.add_part(part("handle_post", silver, {cylinder(8, 60)}));
    add(p_post, translate(60, Y / 2, Z), "handle_post_left");
    add(p_post, translate(X - 60, Y / 2, Z), "handle_post_right");
    one("handle_bar", silver, {cylinder(10, X - 100, rotate_y(M_PI / 2))}, translate(50, Y / 2, Z + 60));
    // Speakers: 2 x (cone, surround, magnet, basket, dust cap + 8 screws) = 26.
    const uint32_t p_cone = d.add_part(part("woofer_cone", black, {cone(60, 20, 40)}));
    const uint32_t p_surround = d.add_part(part("woofer_surround", grey, {ring(60, 70, 6)}));
    const uint32_t p_magnet = d.add_part(part("woofer_magnet", grey, {cylinder(35, 30)}));
    const uint32_t p_basket = d.add_part(part("woofer_basket", silver, {ring(70, 78, 45)}));
    const uint32_t p_cap = d.add_part(part("dust_cap", black, {sphere(18)}));
    const uint32_t p_screw = d.add_part(part("screw_M3", silver, {cylinder(3, 10), cylinder(5, 2, translate(0, 0, 10))}));
    for (int s = 0; s < 2; ++s) {
        const double cx = s == 0 ? 110 : X - 110, cz = 120;
        const glm::dmat4 at = translate(cx, t + 50, cz) * facing;  // cone opens to the front
        const std::string n = s == 0 ? "woofer_left" : "woofer_right";
        add(p_cone, at * translate(0, 0, 40) * rotate_x(M_PI), n + "_cone");  // wide end to the front
        add(p_surround, at * translate(0, 0, 40), n + "_surround");
        add(p_magnet, at * translate(0, 0, -75), n + "_magnet");
        add(p_basket, at * translate(0, 0, -5), n + "_basket");
        add(p_cap, at * translate(0, 0, 2), n + "_dust_cap");
        for (int k = 0; k < 8; ++k) {
            const double a = 2 * M_PI * k / 8;
            add(p_screw, translate(cx + 85 * std::cos(a), 0, cz + 85 * std::sin(a)) * rotate_x(-M_PI / 2) * translate(0, 0, -2),
                n + "_screw_" + std::to_string(k + 1));
        }
    }
    // Tweeters 2 x 3 = 6.
    const uint32_t p_tw_dome = d.add_part(part("tweeter_dome", silver, {sphere(12)}));
    const uint32_t p_tw_ring = d.add_part(part("tweeter_ring", black, {ring(12, 22, 5)}));
    const uint32_t p_tw_body = d.add_part(part("tweeter_body", grey, {cylinder(20, 25)}));
    for (int s = 0; s < 2; ++s) {
        const glm::dmat4 at = translate(s == 0 ? 110 : X - 110, t, 255) * facing;
        const std::string n = s == 0 ? "tweeter_left" : "tweeter_right";
        add(p_tw_dome, at * translate(0, 0, -8), n + "_dome");
        add(p_tw_ring, at * translate(0, 0, -5), n + "_ring");
        add(p_tw_body, at * translate(0, 0, -30), n + "_body");
    }
    // Cassette deck (15): door, window, 2 reels, 6 heads/rollers, mechanism plate, 4 buttons.
    const double dx = X / 2 - 80;
    one("deck_door", black, {box(160, 6, 100)}, translate(dx, -2, 140));
    one("deck_window", blue, {box(120, 2, 50)}, translate(dx + 20, -3, 165));
    const uint32_t p_reel = d.add_part(part("reel_hub", silver, {gear_prism(6, 6, 9, 12)}));
    add(p_reel, translate(dx + 45, 30, 190) * facing, "reel_left");
    add(p_reel, translate(dx + 115, 30, 190) * facing, "reel_right");
    const uint32_t p_roller = d.add_part(part("pinch_roller", black, {cylinder(6, 14)}));
    for (int k = 0; k < 6; ++k) add(p_roller, translate(dx + 30 + 20 * k, 60, 150), fmt_name("deck_roller", k + 1));
    one("deck_mechanism", silver, {box(170, 4, 110)}, translate(dx - 5, 80, 135));
    const uint32_t p_key = d.add_part(part("deck_key", silver, {box(30, 15, 10)}));
    for (int k = 0; k < 4; ++k) add(p_key, translate(dx + 5 + 40 * k, 40, Z - 4), fmt_name("deck_key", k + 1));
    // Knobs 8, buttons 12, antenna 4 = 24.
    const uint32_t p_knob = d.add_part(part("knob", silver, {cylinder(12, 15), cylinder(3, 8, translate(0, 0, 15))}));
    for (int k = 0; k < 8; ++k)
        add(p_knob, translate(dx - 20 + 28 * k, 0, 60) * rotate_x(-M_PI / 2) * translate(0, 0, -15), fmt_name("knob", k + 1),
            k == 0 ? std::optional<Rgb>(red) : std::nullopt);  // instance color on the volume knob
    const uint32_t p_button = d.add_part(part("button", grey, {box(14, 8, 8)}));
    for (int k = 0; k < 12; ++k) add(p_button, translate(dx - 30 + 20 * k, -6, 30), fmt_name("button", k + 1));
    const uint32_t p_ant = d.add_part(part("antenna_segment", silver, {cylinder(4 - 0.6, 110)}));
    for (int k = 0; k < 4; ++k) add(p_ant, translate(X - 40, Y - 20, Z + 100.0 * k), fmt_name("antenna", k + 1));
    // Battery compartment: 6 cells + holder + lid = 8.
    const uint32_t p_cell = d.add_part(part("battery_D", copper, {cylinder(16, 58, rotate_y(M_PI / 2))}));
    for (int k = 0; k < 6; ++k) add(p_cell, translate(X / 2 - 180 + 60 * (k % 6), Y - 40, 25), fmt_name("battery", k + 1));
    one("battery_holder", black, {box(380, 40, 40)}, translate(X / 2 - 190, Y - 60, 5));
    one("battery_lid", black, {box(390, 2, 50)}, translate(X / 2 - 195, Y - t - 2, 4));

    // Boards: main (behind the deck), amplifier, power; components on their top faces.
    struct Board {
        const char* name;
        double x, y, z, w, h;
        double share;
    };
    const Board boards[3] = {{"main_board", 60, 100, 215, 400, 50, 0.5},
                             {"amp_board", 200, 90, 10, 300, 60, 0.3},
                             {"power_board", 40, 100, 60, 120, 55, 0.2}};
    const uint32_t p_res = d.add_part(part("resistor", tan, {cylinder(1.2, 6, translate(-3, 0, 1.5) * rotate_y(M_PI / 2)),
                                                        cylinder(0.3, 12, translate(-6, 0, 1.5) * rotate_y(M_PI / 2))}));
    const uint32_t p_cer = d.add_part(part("capacitor_ceramic", tan, {cylinder(2.5, 1.5, translate(0, 0, 3) * rotate_x(M_PI / 2))}));
    const uint32_t p_el_s = d.add_part(part("capacitor_electrolytic_small", blue, {cylinder(3, 11)}));
    const uint32_t p_el_l = d.add_part(part("capacitor_electrolytic_large", blue, {cylinder(8, 25)}));
    const uint32_t p_ic8 = d.add_part(part("ic_dip8", black, {box(10, 6.5, 3.5, translate(-5, -3.25, 0.5))}));
    const uint32_t p_ic16 = d.add_part(part("ic_dip16", black, {box(20, 6.5, 3.5, translate(-10, -3.25, 0.5))}));
    const uint32_t p_to92 = d.add_part(part("transistor_to92", black, {cylinder(2.4, 5)}));
    const int n_comp = scaled(439, scale, 3);
    int placed = 0;
    for (int b = 0; b < 3; ++b) {
        const Board& B = boards[b];
        // Each board is its own product (different size): an assembly of the pcb and components.
        const uint32_t p_board = d.add_part(part(std::string(B.name) + "_pcb", pcb, {box(B.w, 1.6, B.h)}));
        Assembly ba{B.name, {}};
        ba.comps.push_back({true, p_board, glm::dmat4(1.0), "pcb", {}});
        const int n = b < 2 ? static_cast<int>(std::lround(n_comp * B.share)) : n_comp - placed;
        const int cols = std::max(1, static_cast<int>(std::ceil(std::sqrt(n * B.w / B.h))));
        const int rows = std::max(1, (n + cols - 1) / cols);
        for (int k = 0; k < n; ++k) {
            const double u = (k % cols + 0.5) / cols, v = (k / cols + 0.5) / rows;
            const double pick = rng.uniform();
            uint32_t p = p_res;
            const char* kind = "R";
            if (pick > 0.45) { p = p_cer; kind = "C"; }
            if (pick > 0.65) { p = p_el_s; kind = "C"; }
            if (pick > 0.75) { p = p_el_l; kind = "C"; }
            if (pick > 0.80) { p = p_ic8; kind = "U"; }
            if (pick > 0.87) { p = p_ic16; kind = "U"; }
            if (pick > 0.92) { p = p_to92; kind = "Q"; }
            // Components stand on the board's face towards the front (-y): local +z -> -y.
            const glm::dmat4 at = translate(u * B.w, 0, v * B.h) * rotate_x(M_PI / 2) * rotate_z(rng.chance(0.5) ? 0 : M_PI / 2);
            ba.comps.push_back({true, p, at, std::string(kind) + std::to_string(placed + k + 1), {}});
        }
        placed += n;
        top.comps.push_back({false, d.add_assembly(ba), translate(B.x, B.y, B.z), B.name, {}});
    }
    d.add_assembly(top);
    return d;
}

}  // namespace cad2sg::samples::detail
