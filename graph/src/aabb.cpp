#include "cad2sg/graph/aabb.h"

#include <cmath>

namespace cad2sg {

bool Aabb::contains(const Aabb& b, double rel) const {
    if (b.empty()) return true;
    if (empty()) return false;
    const double tol = rel * std::max(diagonal(), b.diagonal()) + 1e-300;
    for (int a = 0; a < 3; ++a) {
        if (b.min[a] < min[a] - tol || b.max[a] > max[a] + tol) return false;
    }
    return true;
}

Aabb Aabb::transformed(const glm::dmat4& m) const {
    if (empty()) return {};
    // Arvo's method: the transformed box of an AABB from the matrix's absolute entries;
    // exact for affine m and cheaper than transforming 8 corners.
    const glm::dvec3 c = center();
    const glm::dvec3 e = 0.5 * (max - min);
    const glm::dvec3 tc = glm::dvec3(m * glm::dvec4(c, 1.0));
    glm::dvec3 te;
    for (int r = 0; r < 3; ++r) {
        te[r] = std::abs(m[0][r]) * e.x + std::abs(m[1][r]) * e.y + std::abs(m[2][r]) * e.z;
    }
    Aabb out;
    out.min = tc - te;
    out.max = tc + te;
    return out;
}

}  // namespace cad2sg
