// f1: a Formula One car in the manner of the thesis's Formula One model (~306 parts): body
// and chassis around a V10 engine, gearbox, suspension and the driver; f1anim: three of them
// driving a figure eight around two obstacles, with per-frame transforms of the cars.
// Counts at scale 1: 199 structural parts + 107 fasteners = 306 per car. Scale multiplies the
// fasteners (round(107 s), at least 4); the structure is the car's character.
// Car frame (mm): nose at x = 0, rear wing at x ~ 5,000, y = 0 the centre line, z = 0 the ground.
#include <cmath>

#include "design.h"

namespace cad2sg::samples::detail {

uint32_t add_f1_car(Design& d, double scale, Rng& rng, const std::string& prefix) {
    const Rgb livery{0.85, 0.05, 0.05}, carbon{0.10, 0.10, 0.11}, steel{0.70, 0.71, 0.73}, rubber{0.06, 0.06, 0.06},
        alu{0.80, 0.80, 0.82}, suit{0.95, 0.85, 0.10}, gold{0.85, 0.70, 0.25};
    const glm::dmat4 along_x = rotate_y(M_PI / 2), along_y = rotate_x(-M_PI / 2);
    auto P = [&](const std::string& n, Rgb c, std::vector<Prim> p) { return d.add_part(part(prefix + n, c, std::move(p))); };
    auto comp = [](Assembly& a, uint32_t p, const glm::dmat4& at, std::string n) {
        a.comps.push_back({true, p, at, std::move(n), {}});
    };

    // Body (20).
    Assembly body{prefix + "body", {}};
    comp(body, P("monocoque", livery, {box(2200, 700, 450, translate(900, -350, 100))}), glm::dmat4(1.0), "monocoque");
    comp(body, P("nose_cone", livery, {cone(220, 60, 900, translate(900, 0, 300) * rotate_y(-M_PI / 2))}), glm::dmat4(1.0), "nose");
    comp(body, P("engine_cover", livery, {box(1500, 500, 350, translate(3100, -250, 450)), cone(250, 80, 600, translate(4600, 0, 620) * along_x)}),
         glm::dmat4(1.0), "engine_cover");
    const uint32_t p_pod = P("sidepod", livery, {box(1400, 350, 400)});
    comp(body, p_pod, translate(2300, 350, 120), "sidepod_left");
    comp(body, p_pod, translate(2300, -700, 120), "sidepod_right");
    comp(body, P("floor", carbon, {box(3300, 1400, 20)}), translate(1200, -700, 60), "floor");
    comp(body, P("diffuser", carbon, {box(600, 1000, 200)}), translate(4500, -500, 60), "diffuser");
    comp(body, P("front_wing_main", carbon, {box(400, 1800, 20)}), translate(-150, -900, 80), "front_wing_main");
    const uint32_t p_flap = P("front_wing_flap", livery, {box(250, 1700, 15)});
    comp(body, p_flap, translate(-50, -850, 120) * rotate_y(-0.25), "front_flap_1");
    comp(body, p_flap, translate(50, -850, 170) * rotate_y(-0.45), "front_flap_2");
    const uint32_t p_fep = P("front_endplate", carbon, {box(450, 15, 250)});
    comp(body, p_fep, translate(-170, -915, 60), "front_endplate_right");
    comp(body, p_fep, translate(-170, 900, 60), "front_endplate_left");
    const uint32_t p_rw = P("rear_wing_plane", livery, {box(350, 1000, 20)});
    comp(body, p_rw, translate(4650, -500, 850), "rear_wing_lower");
    comp(body, p_rw, translate(4700, -500, 920) * rotate_y(-0.3), "rear_wing_upper");
    const uint32_t p_rep = P("rear_endplate", carbon, {box(500, 15, 450)});
    comp(body, p_rep, translate(4600, -515, 550), "rear_endplate_right");
    comp(body, p_rep, translate(4600, 500, 550), "rear_endplate_left");
    const uint32_t p_mirror = P("mirror", carbon, {box(80, 120, 50)});
    comp(body, p_mirror, translate(2000, 420, 560), "mirror_left");
    comp(body, p_mirror, translate(2000, -540, 560), "mirror_right");
    comp(body, P("halo", carbon, {torus(300, 25, translate(0, 0, 0)), cylinder(25, 250, translate(-300, 0, -250))}),
         translate(2300, 0, 820), "halo");
    comp(body, P("airbox", carbon, {cylinder(140, 200, along_x)}), translate(2800, 0, 800), "airbox");
    const uint32_t a_body = d.add_assembly(body);

    // Wheel corners (6 parts), front and rear products, axis along y.
    auto corner = [&](const char* n, double width, double radius) {
        Assembly a{prefix + n, {}};
        comp(a, P(std::string(n) + "_tire", rubber, {ring(radius - 120, radius, width, translate(0, -width / 2, 0) * along_y)}), glm::dmat4(1.0), "tire");
        comp(a, P(std::string(n) + "_rim", alu, {cylinder(radius - 120, width - 20, translate(0, -width / 2 + 10, 0) * along_y)}), glm::dmat4(1.0), "rim");
        comp(a, P("hub_nut", gold, {ngon_prism(6, 45, 40)}), translate(0, width / 2, 0) * along_y, "hub_nut");
        comp(a, P("brake_disc", carbon, {ring(80, 160, 30)}), translate(0, -width / 2 - 40, 0) * along_y, "brake_disc");
        comp(a, P("caliper", gold, {box(80, 60, 120)}), translate(120, -width / 2 - 70, -60), "caliper");
        comp(a, P(std::string(n) + "_upright", alu, {box(100, 60, 300)}), translate(-50, -width / 2 - 110, -150), "upright");
        return d.add_assembly(a);
    };
    const uint32_t a_front = corner("front_corner", 300, 330), a_rear = corner("rear_corner", 380, 330);

    // Suspension (24): wishbone arms, pushrods, track rods from the chassis to each upright.
    Assembly susp{prefix + "suspension", {}};
    const uint32_t p_arm = P("wishbone_arm", steel, {cylinder(14, 600)});
    const uint32_t p_push = P("pushrod", steel, {cylinder(12, 650)});
    const uint32_t p_track = P("track_rod", steel, {cylinder(10, 560)});
    const double axles[2] = {1000, 4200};
    int sn = 0;
    for (double ax : axles)
        for (double side : {1.0, -1.0}) {
            const glm::dvec3 hub(ax, side * 640, 330);
            const std::string c = fmt_name("corner", ++sn);
            comp(susp, p_arm, along(glm::dvec3(ax - 250, side * 250, 420), hub + glm::dvec3(0, 0, 120)), c + "_upper_front");
            comp(susp, p_arm, along(glm::dvec3(ax + 250, side * 250, 420), hub + glm::dvec3(0, 0, 120)), c + "_upper_rear");
            comp(susp, p_arm, along(glm::dvec3(ax - 250, side * 250, 200), hub - glm::dvec3(0, 0, 120)), c + "_lower_front");
            comp(susp, p_arm, along(glm::dvec3(ax + 250, side * 250, 200), hub - glm::dvec3(0, 0, 120)), c + "_lower_rear");
            comp(susp, p_push, along(glm::dvec3(ax, side * 200, 550), hub - glm::dvec3(0, 0, 100)), c + "_pushrod");
            comp(susp, p_track, along(glm::dvec3(ax + 100, side * 250, 300), hub + glm::dvec3(100, 0, 0)), c + "_track_rod");
        }
    const uint32_t a_susp = d.add_assembly(susp);

    // Engine (88): block, heads, sump, crank; 10 cylinder units of 6; plenum, 10 trumpets,
    // 10 exhaust primaries, 2 collectors.
    Assembly cyl{prefix + "cylinder_unit", {}};
    comp(cyl, P("liner", steel, {ring(45, 50, 120)}), glm::dmat4(1.0), "liner");
    comp(cyl, P("piston", alu, {cylinder(44, 50)}), translate(0, 0, 40), "piston");
    comp(cyl, P("con_rod", steel, {box(20, 12, 140, translate(-10, -6, -100))}), glm::dmat4(1.0), "con_rod");
    const uint32_t p_valve = P("valve", steel, {cone(16, 3, 6), cylinder(3, 90, translate(0, 0, 6))});
    comp(cyl, p_valve, translate(-15, 0, 125), "valve_intake");
    comp(cyl, p_valve, translate(15, 0, 125), "valve_exhaust");
    comp(cyl, P("spark_plug", alu, {cylinder(7, 60), ngon_prism(6, 11, 12, translate(0, 0, 60))}), translate(0, 0, 135), "spark_plug");
    const uint32_t a_cyl = d.add_assembly(cyl);
    Assembly eng{prefix + "engine", {}};
    comp(eng, P("engine_block", alu, {box(700, 500, 300)}), translate(0, -250, 0), "block");
    const uint32_t p_head = P("cylinder_head", alu, {box(700, 160, 120)});
    comp(eng, p_head, translate(0, 90, 300) * rotate_x(-0.4), "head_left");
    comp(eng, p_head, translate(0, -250, 240) * rotate_x(0.4), "head_right");
    comp(eng, P("sump", carbon, {box(650, 400, 80)}), translate(25, -200, -80), "sump");
    comp(eng, P("crankshaft", steel, {cylinder(30, 720, along_x)}), translate(-10, 0, 40), "crankshaft");
    for (int k = 0; k < 10; ++k) {
        const double side = k < 5 ? 1.0 : -1.0;
        const double x = 70 + 130.0 * (k % 5);
        eng.comps.push_back({false, a_cyl, translate(x, side * 60, 150) * rotate_x(-side * 0.5), fmt_name("cylinder", k + 1), {}});
    }
    comp(eng, P("intake_plenum", carbon, {box(650, 200, 120)}), translate(25, -100, 420), "plenum");
    const uint32_t p_trumpet = P("intake_trumpet", alu, {cone(30, 20, 90)});
    for (int k = 0; k < 10; ++k)
        comp(eng, p_trumpet, translate(70 + 130.0 * (k % 5), k < 5 ? 50 : -50, 540), fmt_name("trumpet", k + 1));
    const uint32_t p_primary = P("exhaust_primary", steel, {cylinder(22, 450)});
    for (int k = 0; k < 10; ++k) {
        const double side = k < 5 ? 1.0 : -1.0;
        comp(eng, p_primary, along(glm::dvec3(70 + 130.0 * (k % 5), side * 260, 300), glm::dvec3(760, side * 200, 180)), fmt_name("exhaust_primary", k + 1));
    }
    const uint32_t p_coll = P("exhaust_collector", steel, {cone(60, 35, 250, along_x)});
    comp(eng, p_coll, translate(760, 200, 180), "collector_left");
    comp(eng, p_coll, translate(760, -200, 180), "collector_right");
    const uint32_t a_eng = d.add_assembly(eng);

    // Gearbox (18): case, 7 gear pairs, 2 shafts, differential.
    Assembly gb{prefix + "gearbox", {}};
    comp(gb, P("gearbox_case", carbon, {box(600, 300, 260)}), translate(0, -150, 0), "case");
    for (int g = 0; g < 7; ++g) {
        const double r1 = 30 + 6 * g, r2 = 90 - 6 * g;
        comp(gb, P(fmt_name("gear_drive", g + 1), steel, {gear_prism(12 + g, r1 - 5, r1, 20, along_x)}), translate(40 + 70 * g, 0, 180), fmt_name("drive_gear", g + 1));
        comp(gb, P(fmt_name("gear_driven", g + 1), steel, {gear_prism(30 - g, r2 - 5, r2, 20, along_x)}), translate(40 + 70 * g, 0, 180 - r1 - r2 + 5), fmt_name("driven_gear", g + 1));
    }
    const uint32_t p_shaft = P("gearbox_shaft", steel, {cylinder(15, 560, along_x)});
    comp(gb, p_shaft, translate(20, 0, 180), "input_shaft");
    comp(gb, p_shaft, translate(20, 0, 70), "output_shaft");
    comp(gb, P("differential", steel, {cylinder(70, 120, along_y)}), translate(520, -60, 90), "differential");
    const uint32_t a_gb = d.add_assembly(gb);

    // Driver (18).
    Assembly drv{prefix + "driver", {}};
    comp(drv, P("helmet", livery, {sphere(140)}), translate(0, 0, 560), "helmet");
    comp(drv, P("visor", carbon, {box(20, 200, 60)}), translate(130, -100, 540), "visor");
    comp(drv, P("torso", suit, {box(250, 380, 420)}), translate(-125, -190, 100), "torso");
    const uint32_t p_uarm = P("upper_arm", suit, {cylinder(45, 280)});
    const uint32_t p_farm = P("forearm", suit, {cylinder(40, 260)});
    const uint32_t p_hand = P("glove", carbon, {sphere(45)});
    const uint32_t p_thigh = P("thigh", suit, {cylinder(65, 450)});
    const uint32_t p_shin = P("shin", suit, {cylinder(55, 420)});
    for (double side : {1.0, -1.0}) {
        const std::string s = side > 0 ? "_left" : "_right";
        comp(drv, p_uarm, along(glm::dvec3(0, side * 210, 460), glm::dvec3(200, side * 230, 330)), "upper_arm" + s);
        comp(drv, p_farm, along(glm::dvec3(200, side * 230, 330), glm::dvec3(420, side * 150, 380)), "forearm" + s);
        comp(drv, p_hand, translate(440, side * 140, 390), "glove" + s);
        comp(drv, p_thigh, along(glm::dvec3(100, side * 100, 120), glm::dvec3(540, side * 100, 220)), "thigh" + s);
        comp(drv, p_shin, along(glm::dvec3(540, side * 100, 220), glm::dvec3(950, side * 90, 150)), "shin" + s);
    }
    comp(drv, P("seat", carbon, {box(500, 450, 40), box(40, 450, 500, translate(-40, 0, 0))}), translate(-160, -225, 60), "seat");
    comp(drv, P("steering_wheel", carbon, {box(40, 280, 160, translate(-20, -140, -80))}), translate(480, 0, 400), "steering_wheel");
    const uint32_t p_pedal = P("pedal", alu, {box(20, 60, 120)});
    for (int k = 0; k < 3; ++k) comp(drv, p_pedal, translate(1000, -90 + 80.0 * k, 120), fmt_name("pedal", k + 1));
    const uint32_t a_drv = d.add_assembly(drv);

    Assembly car{prefix + "car", {}};
    car.comps.push_back({false, a_body, glm::dmat4(1.0), "body", {}});
    car.comps.push_back({false, a_susp, glm::dmat4(1.0), "suspension", {}});
    int cn = 0;
    for (double ax : axles)
        for (double side : {1.0, -1.0})
            car.comps.push_back({false, ax < 2000 ? a_front : a_rear,
                                 translate(ax, side * 640, 330) * (side > 0 ? glm::dmat4(1.0) : rotate_z(M_PI)),
                                 fmt_name("wheel", ++cn), {}});
    car.comps.push_back({false, a_eng, translate(3050, 0, 120), "engine", {}});
    car.comps.push_back({false, a_gb, translate(3850, 0, 110), "gearbox", {}});
    car.comps.push_back({false, a_drv, translate(1750, 0, 100), "driver", {}});
    // Cooling and electronics (7).
    const uint32_t p_rad = P("radiator", alu, {box(500, 60, 350)});
    comp(car, p_rad, translate(2400, 420, 150), "radiator_left");
    comp(car, p_rad, translate(2400, -480, 150), "radiator_right");
    comp(car, P("fuel_cell", carbon, {box(600, 650, 400)}), translate(2350, -325, 110), "fuel_cell");
    const uint32_t p_ecu = P("ecu", carbon, {box(200, 150, 60)});
    comp(car, p_ecu, translate(2500, 400, 540), "ecu_1");
    comp(car, p_ecu, translate(2500, -550, 540), "ecu_2");
    comp(car, P("battery", carbon, {box(250, 200, 150)}), translate(1300, -100, 120), "battery");
    comp(car, P("oil_tank", alu, {cylinder(90, 300)}), translate(2980, 0, 150), "oil_tank");

    // Fasteners fill the car to 306 parts at scale 1.
    const uint32_t a_car_tmp = d.add_assembly(car);
    const int structural = static_cast<int>(expanded_parts(d, a_car_tmp));
    Assembly& carr = d.assemblies[a_car_tmp];
    const int n_fast = scaled(306 - structural, scale, 4);
    const uint32_t p_bolt = P("fastener_M6", steel, {ngon_prism(6, 6, 4), cylinder(3, 12, translate(0, 0, -12))});
    for (int k = 0; k < n_fast; ++k) {
        // On the upper body surfaces (monocoque, engine cover, sidepods), pointing up.
        const double x = rng.uniform(950, 4500), y = rng.uniform(-320, 320);
        const double z = x < 3100 ? 550 : 800;
        carr.comps.push_back({true, p_bolt, translate(x, y, z), fmt_name("fastener", k + 1), {}});
    }
    return a_car_tmp;
}

Design make_f1(double scale, uint64_t seed) {
    Design d;
    Rng rng(seed);
    const uint32_t car = add_f1_car(d, scale, rng, "");
    Assembly top{"f1", {}};
    top.comps.push_back({false, car, glm::dmat4(1.0), "car", {}});
    d.add_assembly(top);
    return d;
}

Design make_f1anim(double scale, uint64_t seed) {
    Design d;
    Rng rng(seed);
    const uint32_t car = add_f1_car(d, scale, rng, "");
    const double A = 60000;  // lemniscate half-width (mm)
    const int frames = 240;
    d.fps = 30.0;
    auto pose = [&](double t) {
        // Lemniscate of Bernoulli around two obstacles at (+-0.6 A, 0); heading along the tangent.
        auto pt = [&](double u) {
            const double s = std::sin(u), c = std::cos(u), den = 1.0 + s * s;
            return glm::dvec2(A * c / den, A * s * c / den);
        };
        const glm::dvec2 p = pt(t), q = pt(t + 1e-4);
        const double heading = std::atan2(q.y - p.y, q.x - p.x);
        // Car centre (x ~ 2,500 mm) on the path, nose first: the nose is at the car's x = 0
        // and its rear at x ~ 5,000, so the car's -x axis turns onto the heading.
        return translate(p.x, p.y, 0) * rotate_z(heading + M_PI) * translate(-2500, 0, 0);
    };
    const uint32_t p_ground = d.add_part(part("ground", Rgb{0.30, 0.32, 0.30}, {box(2.6 * A, 1.2 * A, 100, translate(-1.3 * A, -0.6 * A, -100))}));
    const uint32_t p_obst = d.add_part(part("obstacle", Rgb{0.9, 0.5, 0.1}, {cylinder(6000, 3000)}));
    Assembly top{"f1anim", {}};
    top.comps.push_back({true, p_ground, glm::dmat4(1.0), "ground", {}});
    top.comps.push_back({true, p_obst, translate(0.6 * A, 0, 0), "obstacle_1", {}});
    top.comps.push_back({true, p_obst, translate(-0.6 * A, 0, 0), "obstacle_2", {}});
    const Rgb team[3] = {{0.85, 0.05, 0.05}, {0.05, 0.25, 0.80}, {0.95, 0.55, 0.05}};
    const double phase0 = rng.uniform(0, 2 * M_PI);
    for (int c = 0; c < 3; ++c) {
        AnimTrack tr;
        tr.name = fmt_name("car", c + 1);
        for (int f = 0; f < frames; ++f)
            tr.frames.push_back(pose(phase0 + 2 * M_PI * c / 3 + 2 * M_PI * f / frames));
        // The STEP placement is frame 0; each car's instance color is its team color.
        top.comps.push_back({false, car, tr.frames[0], tr.name, team[c]});
        d.tracks.push_back(std::move(tr));
    }
    d.add_assembly(top);
    return d;
}

}  // namespace cad2sg::samples::detail
