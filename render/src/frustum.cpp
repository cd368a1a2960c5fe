#include "cad2sg/render/frustum.h"

#include <cmath>

namespace cad2sg::render {

Frustum::Frustum(const glm::dmat4& m) {
    // Rows of the matrix (glm is column-major: m[col][row]).
    auto row = [&](int r) { return glm::dvec4(m[0][r], m[1][r], m[2][r], m[3][r]); };
    const glm::dvec4 r0 = row(0), r1 = row(1), r2 = row(2), r3 = row(3);
    const glm::dvec4 p[6] = {r3 + r0, r3 - r0, r3 + r1, r3 - r1, r3 + r2, r3 - r2};
    for (int i = 0; i < 6; ++i) {
        const glm::dvec3 n(p[i]);
        const double len = glm::length(n);
        planes_[i].n = len > 0.0 ? n / len : n;
        planes_[i].d = len > 0.0 ? p[i].w / len : p[i].w;
    }
}

bool Frustum::test(const Aabb& box, uint32_t& mask) const {
    const glm::dvec3 c = 0.5 * (box.min + box.max);
    const glm::dvec3 e = 0.5 * (box.max - box.min);
    // Outside only beyond a margin relative to the box's size and position, so rounding in
    // the float pipeline can never make a culled box draw a pixel.
    const double margin = 1e-9 * (std::abs(c.x) + std::abs(c.y) + std::abs(c.z) + e.x + e.y + e.z);
    uint32_t m = mask;
    while (m) {
        const int i = __builtin_ctz(m);
        m &= m - 1;
        const Plane& pl = planes_[i];
        const double dist = glm::dot(pl.n, c) + pl.d;
        const double r = std::abs(pl.n.x) * e.x + std::abs(pl.n.y) * e.y + std::abs(pl.n.z) * e.z;
        if (dist + r < -margin) return false;
        if (dist - r >= margin) mask &= ~(1u << i);
    }
    return true;
}

}  // namespace cad2sg::render
