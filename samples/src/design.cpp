#include "design.h"

#include <glm/gtc/matrix_transform.hpp>

#include <algorithm>
#include <cmath>

namespace cad2sg::samples::detail {

glm::dmat4 translate(double x, double y, double z) {
    return glm::translate(glm::dmat4(1.0), glm::dvec3(x, y, z));
}
glm::dmat4 rotate_x(double a) { return glm::rotate(glm::dmat4(1.0), a, glm::dvec3(1, 0, 0)); }
glm::dmat4 rotate_y(double a) { return glm::rotate(glm::dmat4(1.0), a, glm::dvec3(0, 1, 0)); }
glm::dmat4 rotate_z(double a) { return glm::rotate(glm::dmat4(1.0), a, glm::dvec3(0, 0, 1)); }
glm::dmat4 mirror_x() {
    glm::dmat4 m(1.0);
    m[0][0] = -1.0;
    return m;
}

Prim box(double dx, double dy, double dz, const glm::dmat4& at) {
    return Prim{PrimKind::Box, dx, dy, dz, {}, at};
}
Prim cbox(double cx, double cy, double cz, double dx, double dy, double dz) {
    return box(dx, dy, dz, translate(cx - dx / 2, cy - dy / 2, cz - dz / 2));
}
Prim cylinder(double r, double h, const glm::dmat4& at) {
    return Prim{PrimKind::Cylinder, r, h, 0, {}, at};
}
Prim cone(double r1, double r2, double h, const glm::dmat4& at) {
    return Prim{PrimKind::Cone, r1, r2, h, {}, at};
}
Prim sphere(double r, const glm::dmat4& at) { return Prim{PrimKind::Sphere, r, 0, 0, {}, at}; }
Prim torus(double major, double minor, const glm::dmat4& at) {
    return Prim{PrimKind::Torus, major, minor, 0, {}, at};
}
Prim ring(double ri, double ro, double h, const glm::dmat4& at) {
    return Prim{PrimKind::Ring, ri, ro, h, {}, at};
}
Prim prism(std::vector<glm::dvec2> poly, double h, const glm::dmat4& at) {
    return Prim{PrimKind::Prism, h, 0, 0, std::move(poly), at};
}
Prim ngon_prism(int n, double r, double h, const glm::dmat4& at) {
    std::vector<glm::dvec2> p;
    for (int i = 0; i < n; ++i) {
        const double a = 2.0 * M_PI * i / n;
        p.emplace_back(r * std::cos(a), r * std::sin(a));
    }
    return prism(std::move(p), h, at);
}
Prim gear_prism(int teeth, double r_root, double r_tip, double h, const glm::dmat4& at) {
    // Three corners per tooth (root, tip, tip): a trapezoidal tooth with no root land, the
    // fewest faces that still read as a gear.
    std::vector<glm::dvec2> p;
    for (int t = 0; t < teeth; ++t) {
        const double a0 = 2.0 * M_PI * t / teeth;
        const double step = 2.0 * M_PI / teeth;
        const double fr[3] = {0.0, 0.3, 0.6};
        const double rr[3] = {r_root, r_tip, r_tip};
        for (int k = 0; k < 3; ++k) {
            const double a = a0 + fr[k] * step;
            p.emplace_back(rr[k] * std::cos(a), rr[k] * std::sin(a));
        }
    }
    return prism(std::move(p), h, at);
}
Prim face(double dx, double dy, const glm::dmat4& at) {
    return Prim{PrimKind::Face, dx, dy, 0, {}, at};
}

Part part(std::string name, Rgb color, std::vector<Prim> prims) {
    return Part{std::move(name), std::move(prims), color};
}

std::string fmt_name(const char* base, int i) { return std::string(base) + "_" + std::to_string(i); }

int scaled(double n, double s, int min) {
    return std::max(min, static_cast<int>(std::lround(n * s)));
}

namespace {

Aabb prim_box(const Prim& p) {
    Aabb b;
    switch (p.kind) {
    case PrimKind::Box:
        b.extend(glm::dvec3(0));
        b.extend(glm::dvec3(p.a, p.b, p.c));
        break;
    case PrimKind::Cylinder:
        b.extend(glm::dvec3(-p.a, -p.a, 0));
        b.extend(glm::dvec3(p.a, p.a, p.b));
        break;
    case PrimKind::Cone: {
        const double r = std::max(p.a, p.b);
        b.extend(glm::dvec3(-r, -r, 0));
        b.extend(glm::dvec3(r, r, p.c));
        break;
    }
    case PrimKind::Sphere:
        b.extend(glm::dvec3(-p.a));
        b.extend(glm::dvec3(p.a));
        break;
    case PrimKind::Torus: {
        const double r = p.a + p.b;
        b.extend(glm::dvec3(-r, -r, -p.b));
        b.extend(glm::dvec3(r, r, p.b));
        break;
    }
    case PrimKind::Ring:
        b.extend(glm::dvec3(-p.b, -p.b, 0));
        b.extend(glm::dvec3(p.b, p.b, p.c));
        break;
    case PrimKind::Prism:
        for (const auto& q : p.poly) {
            b.extend(glm::dvec3(q, 0));
            b.extend(glm::dvec3(q, p.a));
        }
        break;
    case PrimKind::Face:
        b.extend(glm::dvec3(0));
        b.extend(glm::dvec3(p.a, p.b, 0));
        break;
    }
    return b.transformed(p.at);
}

}  // namespace

Aabb part_box(const Part& p) {
    Aabb b;
    for (const auto& q : p.prims) b.extend(prim_box(q));
    return b;
}

uint64_t expanded_parts(const Design& d, uint32_t a) {
    std::vector<uint64_t> n(a + 1, 0);
    for (uint32_t i = 0; i <= a; ++i)
        for (const auto& c : d.assemblies[i].comps) n[i] += c.is_part ? 1 : n[c.ref];
    return n[a];
}

glm::dmat4 along(const glm::dvec3& from, const glm::dvec3& to) {
    const glm::dvec3 z = glm::normalize(to - from);
    const glm::dvec3 helper = std::abs(z.z) < 0.9 ? glm::dvec3(0, 0, 1) : glm::dvec3(1, 0, 0);
    const glm::dvec3 x = glm::normalize(glm::cross(helper, z));
    const glm::dvec3 y = glm::cross(z, x);
    glm::dmat4 m(1.0);
    m[0] = glm::dvec4(x, 0);
    m[1] = glm::dvec4(y, 0);
    m[2] = glm::dvec4(z, 0);
    m[3] = glm::dvec4(from, 1);
    return m;
}

std::vector<uint64_t> part_instances(const Design& d) {
    std::vector<uint64_t> pinst(d.parts.size(), 0);
    std::vector<uint64_t> mult(d.assemblies.size(), 0);
    if (d.assemblies.empty()) return pinst;
    mult[d.top()] = 1;
    // Children have smaller indices than their parents: one descending pass propagates.
    for (size_t i = d.assemblies.size(); i-- > 0;) {
        if (!mult[i]) continue;
        for (const auto& c : d.assemblies[i].comps) {
            if (c.is_part) pinst[c.ref] += mult[i];
            else mult[c.ref] += mult[i];
        }
    }
    return pinst;
}

DesignedCounts count(const Design& d) {
    DesignedCounts out;
    if (d.assemblies.empty()) return out;
    const size_t na = d.assemblies.size();
    std::vector<Aabb> pbox(d.parts.size());
    for (size_t i = 0; i < d.parts.size(); ++i) pbox[i] = part_box(d.parts[i]);
    std::vector<uint64_t> nparts(na, 0);
    std::vector<uint32_t> depth(na, 0);
    std::vector<Aabb> abox(na);
    for (size_t i = 0; i < na; ++i) {  // ascending: children first
        for (const auto& c : d.assemblies[i].comps) {
            if (c.is_part) {
                nparts[i] += 1;
                depth[i] = std::max<uint32_t>(depth[i], 1);
                abox[i].extend(pbox[c.ref].transformed(c.place));
            } else {
                nparts[i] += nparts[c.ref];
                depth[i] = std::max(depth[i], depth[c.ref] + 1);
                abox[i].extend(abox[c.ref].transformed(c.place));
            }
        }
    }
    std::vector<char> reach_a(na, 0), reach_p(d.parts.size(), 0);
    reach_a[d.top()] = 1;
    for (size_t i = na; i-- > 0;) {
        if (!reach_a[i]) continue;
        ++out.assemblies;
        out.components += d.assemblies[i].comps.size();
        for (const auto& c : d.assemblies[i].comps) (c.is_part ? reach_p : reach_a)[c.ref] = 1;
    }
    out.unique_parts = static_cast<uint64_t>(std::count(reach_p.begin(), reach_p.end(), 1));
    out.parts = nparts[d.top()];
    out.depth = depth[d.top()];
    const Aabb& b = abox[d.top()];
    if (!b.empty()) {
        out.bounds.extend(b.min * 0.001);
        out.bounds.extend(b.max * 0.001);
    }
    return out;
}

}  // namespace cad2sg::samples::detail
