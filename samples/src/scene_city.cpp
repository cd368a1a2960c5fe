// city: streets of buildings in the manner of the thesis's City (~1,900 geometry nodes): a
// grid of blocks whose perimeter buildings form continuous facades that occlude the inner
// streets, cars in the streets, street lamps. bigcity replicates the tile 4 x 4 (one
// product, 16 placements) on one ground: 16 x 1,899 + 1 = 30,385 geometry nodes.
// Counts at scale 1 (tile): 6 x 6 blocks x 12 buildings x 2 parts = 864, 36 sidewalks,
// 14 road strips, 160 cars x 6 parts = 960, lamps filling to 1,899. Scale: blocks per side
// round(6 sqrt s), cars round(160 s), lamps fill to round(1,899 s).
#include <algorithm>
#include <cmath>

#include "design.h"

namespace cad2sg::samples::detail {

uint32_t add_city_tile(Design& d, double scale, Rng& rng, double& extent_x, double& extent_y) {
    const Rgb asphalt{0.20, 0.20, 0.22}, concrete{0.65, 0.64, 0.60}, roof{0.35, 0.30, 0.28}, lamp{0.4, 0.4, 0.42};
    const double B = 80000, S = 20000;  // block and street width (mm)
    const int g = std::max(1, static_cast<int>(std::lround(6.0 * std::sqrt(scale))));
    const int cars = scaled(160, scale, 1);
    const int target = scaled(1899, scale, 1);
    const double L = g * B + (g + 1) * S;  // tile extent, streets on all sides
    extent_x = extent_y = L;

    // Building variants: 40 products of (body, roof item), random footprint and height.
    std::vector<uint32_t> variants;
    const double fw = B / 3;  // 3 buildings per block side
    for (int v = 0; v < 40; ++v) {
        const double h = rng.uniform(15000, 70000), depth = rng.uniform(14000, 24000);
        const Rgb facade{rng.uniform(0.45, 0.85), rng.uniform(0.40, 0.80), rng.uniform(0.35, 0.75)};
        Assembly a{fmt_name("building", v + 1), {}};
        a.comps.push_back({true, d.add_part(part(fmt_name("building_body", v + 1), facade, {box(fw - 400, depth, h, translate(200, 0, 0))})),
                           glm::dmat4(1.0), "body", {}});
        const bool tank = rng.chance(0.5);
        const uint32_t item = d.add_part(part(fmt_name(tank ? "water_tank" : "roof_hut", v + 1), roof,
            {tank ? cylinder(2500, 4000) : box(6000, 5000, 3500)}));
        a.comps.push_back({true, item, translate(fw / 2, depth / 2, h), tank ? "water_tank" : "roof_hut", {}});
        variants.push_back(d.add_assembly(a));
    }
    const uint32_t p_walk = d.add_part(part("sidewalk_block", concrete, {box(B, B, 200)}));
    const uint32_t p_road_x = d.add_part(part("road_x", asphalt, {box(L, S, 50)}));
    const uint32_t p_road_y = d.add_part(part("road_y", asphalt, {box(S, L, 50, translate(0, 0, 10))}));
    // Car: body, cabin, 4 wheels (one product) = 6 parts; 5 models by size.
    const uint32_t p_wheel = d.add_part(part("car_wheel", Rgb{0.05, 0.05, 0.05}, {cylinder(330, 200, rotate_x(-M_PI / 2))}));
    std::vector<uint32_t> models;
    for (int m = 0; m < 5; ++m) {
        const double len = 3800 + 300 * m, wid = 1750, hb = 700 + 40 * m;
        Assembly a{fmt_name("car_model", m + 1), {}};
        a.comps.push_back({true, d.add_part(part(fmt_name("car_body", m + 1), Rgb{0.6, 0.6, 0.6}, {box(len, wid, hb, translate(-len / 2, -wid / 2, 250))})),
                           glm::dmat4(1.0), "body", {}});
        a.comps.push_back({true, d.add_part(part(fmt_name("car_cabin", m + 1), Rgb{0.2, 0.25, 0.3}, {box(len * 0.5, wid - 150, 600, translate(-len * 0.3, -(wid - 150) / 2, 250 + hb))})),
                           glm::dmat4(1.0), "cabin", {}});
        int w = 0;
        for (double sx : {-1.0, 1.0})
            for (double sy : {-1.0, 1.0})
                a.comps.push_back({true, p_wheel, translate(sx * len * 0.32, sy * wid / 2 + (sy > 0 ? 0 : -200) + 100 * (sy > 0 ? -1 : 1), 330),
                                   fmt_name("wheel", ++w), {}});
        models.push_back(d.add_assembly(a));
    }
    const uint32_t p_lamp = d.add_part(part("street_lamp", lamp, {cylinder(120, 7000), box(1500, 200, 200, translate(0, -100, 6800))}));

    Assembly tile{"city_tile", {}};
    int n = 0;
    auto place = [&](bool is_part, uint32_t ref, const glm::dmat4& at, std::string name, std::optional<Rgb> c = {}) {
        tile.comps.push_back({is_part, ref, at, std::move(name), c});
    };
    for (int k = 0; k <= g; ++k) {
        place(true, p_road_x, translate(0, k * (B + S), 0), fmt_name("street_x", k + 1));
        place(true, p_road_y, translate(k * (B + S), 0, 0), fmt_name("street_y", k + 1));
    }
    for (int by = 0; by < g; ++by)
        for (int bx = 0; bx < g; ++bx) {
            const double x0 = S + bx * (B + S), y0 = S + by * (B + S);
            place(true, p_walk, translate(x0, y0, 0), fmt_name("block", by * g + bx + 1));
            // 3 buildings per side, facades flush with the street; rotations keep them inside.
            for (int side = 0; side < 4; ++side)
                for (int k = 0; k < 3; ++k) {
                    glm::dmat4 at;
                    const double o = k * fw;
                    switch (side) {
                    case 0: at = translate(x0 + o, y0, 200); break;                                   // facing -y
                    case 1: at = translate(x0 + B, y0 + o, 200) * rotate_z(M_PI / 2); break;          // facing +x
                    case 2: at = translate(x0 + B - o, y0 + B, 200) * rotate_z(M_PI); break;          // facing +y
                    default: at = translate(x0, y0 + B - o, 200) * rotate_z(-M_PI / 2); break;        // facing -x
                    }
                    place(false, variants[rng.below(variants.size())], at, fmt_name("building", ++n));
                }
        }
    for (int c = 0; c < cars; ++c) {
        const bool along_x = rng.chance(0.5);
        const int street = static_cast<int>(rng.below(g + 1));
        const double pos = rng.uniform(5000, L - 5000);
        const bool dir = rng.chance(0.5);
        const double lane = (dir ? 1 : -1) * 4000 + S / 2;
        const double s0 = street * (B + S);
        const glm::dmat4 at = along_x ? translate(pos, s0 + lane, 60) * rotate_z(dir ? 0 : M_PI)
                                      : translate(s0 + lane, pos, 60) * rotate_z(dir ? M_PI / 2 : -M_PI / 2);
        const Rgb paint{rng.uniform(0.05, 0.95), rng.uniform(0.05, 0.95), rng.uniform(0.05, 0.95)};
        place(false, models[rng.below(models.size())], at, fmt_name("car", c + 1), paint);  // instance color
    }
    const int lamps = std::max(0, target - static_cast<int>(2 * (g + 1) + g * g * 25 + cars * 6));
    for (int k = 0; k < lamps; ++k) {
        const bool along_x = k % 2 == 0;
        const int street = static_cast<int>(rng.below(g + 1));
        const double pos = rng.uniform(2000, L - 2000), s0 = street * (B + S);
        place(true, p_lamp, along_x ? translate(pos, s0 + 500, 50) * rotate_z(M_PI / 2) : translate(s0 + 500, pos, 50),
              fmt_name("lamp", k + 1));
    }
    return d.add_assembly(tile);
}

Design make_city(double scale, uint64_t seed) {
    Design d;
    Rng rng(seed);
    double ex = 0, ey = 0;
    const uint32_t tile = add_city_tile(d, scale, rng, ex, ey);
    const uint32_t p_ground = d.add_part(part("ground", Rgb{0.25, 0.40, 0.22}, {box(ex + 40000, ey + 40000, 100, translate(-20000, -20000, -100))}));
    Assembly top{"city", {}};
    top.comps.push_back({true, p_ground, glm::dmat4(1.0), "ground", {}});
    top.comps.push_back({false, tile, glm::dmat4(1.0), "tile", {}});
    d.add_assembly(top);
    return d;
}

Design make_bigcity(double scale, uint64_t seed) {
    Design d;
    Rng rng(seed);
    double ex = 0, ey = 0;
    const uint32_t tile = add_city_tile(d, scale, rng, ex, ey);
    const uint32_t p_ground = d.add_part(part("ground", Rgb{0.25, 0.40, 0.22}, {box(4 * ex + 40000, 4 * ey + 40000, 100, translate(-20000, -20000, -100))}));
    Assembly top{"bigcity", {}};
    top.comps.push_back({true, p_ground, glm::dmat4(1.0), "ground", {}});
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i)
            top.comps.push_back({false, tile, translate(i * ex, j * ey, 0) * rotate_z(0.0), fmt_name("tile", j * 4 + i + 1), {}});
    d.add_assembly(top);
    return d;
}

}  // namespace cad2sg::samples::detail
