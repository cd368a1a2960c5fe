#pragma once
/// Finiteness tests of the graph's numbers (NaN and infinity never reach the renderer:
/// Scene::validate, cad2sg::reject_non_finite at import).
#include <glm/glm.hpp>

#include <cmath>

#include "cad2sg/graph/aabb.h"

namespace cad2sg {

[[nodiscard]] inline bool all_finite(const glm::dmat4& m) {
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            if (!std::isfinite(m[c][r])) return false;
    return true;
}

/// An empty box (min > max by convention) counts as finite.
[[nodiscard]] inline bool all_finite(const Aabb& b) {
    if (b.empty()) return true;
    for (int a = 0; a < 3; ++a)
        if (!std::isfinite(b.min[a]) || !std::isfinite(b.max[a])) return false;
    return true;
}

[[nodiscard]] inline bool all_finite(const glm::vec3& p) {
    return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

}  // namespace cad2sg
