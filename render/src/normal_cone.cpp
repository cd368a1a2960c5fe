#include "cad2sg/render/normal_cone.h"

#include <algorithm>
#include <cmath>

namespace cad2sg::render {

NormalCone compute_normal_cone(const Mesh& m, uint32_t first, uint32_t count) {
    NormalCone c;
    const size_t end = std::min<size_t>(m.indices.size(), size_t(first) + size_t(count));
    std::vector<glm::dvec3> normals;
    Aabb box;
    glm::dvec3 sum(0.0);
    for (size_t t = first; t + 3 <= end; t += 3) {
        const glm::dvec3 a = m.positions[m.indices[t]];
        const glm::dvec3 b = m.positions[m.indices[t + 1]];
        const glm::dvec3 d = m.positions[m.indices[t + 2]];
        const glm::dvec3 n = glm::cross(b - a, d - a);
        const double len = glm::length(n);
        if (!(len > 0.0)) continue;  // degenerate: draws nothing
        normals.push_back(n / len);
        sum += n / len;
        box.extend(a);
        box.extend(b);
        box.extend(d);
    }
    if (normals.empty()) return c;
    const double slen = glm::length(sum);
    if (slen < 1e-9 * double(normals.size())) return c;
    c.axis = sum / slen;
    double min_dot = 1.0;
    for (const auto& n : normals) min_dot = std::min(min_dot, glm::dot(n, c.axis));
    // Beyond ~89 degrees the test can never succeed usefully.
    if (min_dot <= 0.02) return c;
    // Widen a little for the float rounding of the stored positions.
    const double ang = std::acos(std::clamp(min_dot, -1.0, 1.0)) + 1e-6;
    c.cos_half_angle = std::cos(ang);
    c.sin_half_angle = std::sin(ang);
    c.center = box.center();
    c.radius = 0.5 * box.diagonal() * (1.0 + 1e-6);
    c.valid = true;
    return c;
}

bool cone_backfacing(const NormalCone& c, const glm::dvec3& eye) {
    if (!c.valid) return false;
    // Every triangle point p = center + q with |q| <= radius. For a face normal n in the
    // cone, dot(n, p - eye) >= dot(n, center - eye) - radius, and the minimum of
    // dot(n, v) over the cone is |v| cos(phi + theta) (phi = angle(axis, v)). The eye is
    // behind every face plane if |v| cos(phi + theta) > radius (+ margin).
    const glm::dvec3 v = c.center - eye;
    const double d = glm::length(v);
    if (!(d > c.radius)) return false;
    const double cos_phi = glm::dot(c.axis, v) / d;
    if (cos_phi <= 0.0) return false;
    const double sin_phi = std::sqrt(std::max(0.0, 1.0 - cos_phi * cos_phi));
    const double cos_sum = cos_phi * c.cos_half_angle - sin_phi * c.sin_half_angle;
    // Margin: GL evaluates facing in float on camera-relative coordinates.
    return d * cos_sum > c.radius + 1e-5 * d;
}

}  // namespace cad2sg::render
