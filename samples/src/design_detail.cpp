// add_detail (design.h): heavier samples with the same structure, for the occlusion benchmarks
// of issue 12 (the thesis's models carry 4-20x our default triangles).
//
// Each part with base triangle count T (importer default deflection) receives features worth
// about (level - 1) * T triangles, rounded to whole features. A feature is a small real shape on
// one of the part's own primitives, large ones (curved, a few hundred triangles at the
// importer's 20-degree angular deflection) for the bulk and small ones (flat hexagonal bolt
// heads, ~20 triangles) for the remainder, so that cheap parts get detail too:
//  * box and prism primitives: rivet heads (spheres, centre on the top face, half sunk), then
//    bolt heads, in a regular grid over the top face (prisms: at the polygon's vertices pulled
//    10-80 % towards its centroid, inside convex and gear-like outlines alike);
//  * cylinders, tubes and cones: beads (tori) around the mantle at regular heights; bolt heads
//    on a circle on the top cap;
//  * spheres and tori: rivet and bolt heads along a spiral over the surface (tread on a tire),
//    the bolt heads standing along the surface normal.
// Zero-thickness faces get none.
// The features are shared with the part
// (one product, many placements), so the STEP file grows with the unique parts only. The cost
// of one feature is measured by meshing it once per part at the part's deflection, then the
// count is corrected once from the detailed part's real mesh, so the achieved factor follows
// the mesher, not a guess; docs/samples.md has the measured figures.
#include <algorithm>
#include <cmath>
#include <numeric>

#include "design.h"

namespace cad2sg::samples::detail {

namespace {

constexpr int kMaxFeatures = 4000;

struct Site {
    size_t prim;
    double weight;  ///< face or mantle area (mm^2): features are shared out by it
};

double polygon_area(const std::vector<glm::dvec2>& poly) {
    double a2 = 0.0;
    for (size_t i = 0; i < poly.size(); ++i) {
        const glm::dvec2& p = poly[i];
        const glm::dvec2& q = poly[(i + 1) % poly.size()];
        a2 += p.x * q.y - p.y * q.x;
    }
    return std::abs(a2) * 0.5;
}

/// `n` feature sites on primitive `p` (its own frame): points on its surface with the outward
/// normal there, and a feature size that keeps neighbours apart. False when `p` has none.
bool face_sites(const Prim& p, int n, double diag, std::vector<glm::dvec3>& at,
                std::vector<glm::dvec3>& nrm, double& size) {
    at.clear();
    nrm.clear();
    if (n <= 0) return false;
    const glm::dvec3 up(0, 0, 1);
    switch (p.kind) {
    case PrimKind::Box: {  // a grid over the top face
        const double a = p.a, b = p.b;
        const int nx = std::max(1, int(std::ceil(std::sqrt(n * a / std::max(b, 1e-9)))));
        const int ny = (n + nx - 1) / nx;
        size = std::min({0.35 * a / nx, 0.35 * b / ny, 0.02 * diag});
        for (int i = 0; i < n; ++i) at.push_back({(i % nx + 0.5) * a / nx, (i / nx + 0.5) * b / ny, p.c});
        break;
    }
    case PrimKind::Prism: {
        if (p.poly.size() < 3) return false;
        glm::dvec2 c(0.0);
        for (const auto& v : p.poly) c += v;
        c /= double(p.poly.size());
        double edge = INFINITY;
        for (size_t i = 0; i < p.poly.size(); ++i)
            edge = std::min(edge, glm::length(p.poly[(i + 1) % p.poly.size()] - p.poly[i]));
        // Rings on the top face: vertex positions pulled 10 %, 20 %, ... 80 % towards the
        // centroid (inside star-shaped outlines such as gears and nuts).
        const int per_ring = int(p.poly.size());
        size = std::min(0.3 * edge, 0.02 * diag);
        for (int i = 0; i < n && i < 8 * per_ring; ++i) {
            const double t = 0.1 * (1 + i / per_ring);
            const glm::dvec2 v = p.poly[i % per_ring] + t * (c - p.poly[i % per_ring]);
            at.push_back({v.x, v.y, p.a});
        }
        break;
    }
    case PrimKind::Cylinder:
    case PrimKind::Ring:
    case PrimKind::Cone: {  // a circle on the top cap (a pointed cone: on its base, facing down)
        double rc = 0.6 * p.a, width = 0.4 * p.a, z = p.b, dir = 1.0;
        if (p.kind == PrimKind::Ring) rc = 0.5 * (p.a + p.b), width = 0.5 * (p.b - p.a), z = p.c;
        if (p.kind == PrimKind::Cone) {
            const bool top = p.b > 0.2 * p.a;
            rc = 0.6 * (top ? p.b : p.a), width = 0.4 * (top ? p.b : p.a), z = top ? p.c : 0.0;
            dir = top ? 1.0 : -1.0;
        }
        size = std::min({0.8 * width, 0.02 * diag, n > 1 ? 0.4 * 2 * M_PI * rc / n : INFINITY});
        for (int i = 0; i < n; ++i) {
            const double t = 2 * M_PI * (i + 0.5) / n;
            at.push_back({rc * std::cos(t), rc * std::sin(t), z});
            nrm.push_back(dir * up);
        }
        break;
    }
    case PrimKind::Sphere: {  // a Fibonacci spiral over the surface
        size = std::min(0.02 * diag, 0.3 * p.a * std::sqrt(4 * M_PI / n));
        for (int i = 0; i < n; ++i) {
            const double zc = 1.0 - 2.0 * (i + 0.5) / n, rr = std::sqrt(std::max(0.0, 1 - zc * zc));
            const double phi = i * M_PI * (3.0 - std::sqrt(5.0));
            const glm::dvec3 d(rr * std::cos(phi), rr * std::sin(phi), zc);
            at.push_back(p.a * d);
            nrm.push_back(d);
        }
        break;
    }
    case PrimKind::Torus: {  // a spiral around the tube (tread-like on a tire)
        const double R = p.a, r = p.b;
        size = std::min(0.02 * diag, 0.3 * std::sqrt(4 * M_PI * M_PI * R * r / n));
        for (int i = 0; i < n; ++i) {
            const double u = 2 * M_PI * (i + 0.5) / n;
            const double v = 2 * M_PI * std::fmod(i * 0.6180339887498949, 1.0);
            const glm::dvec3 d(std::cos(v) * std::cos(u), std::cos(v) * std::sin(u), std::sin(v));
            at.push_back({(R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u), r * std::sin(v)});
            nrm.push_back(d);
        }
        break;
    }
    default:
        return false;
    }
    if (nrm.empty()) nrm.assign(at.size(), up);
    return !at.empty();
}

/// `big` large features (rivet heads, beads: curved, a few hundred triangles each) and `small`
/// ones (hexagonal bolt heads standing on the surface: flat, ~20 triangles) on primitive `p`,
/// appended to `out`.
void add_features(const Prim& p, int big, int small, double diag, std::vector<Prim>& out) {
    std::vector<glm::dvec3> at, nrm;
    double size = 0.0;
    const bool round = p.kind == PrimKind::Cylinder || p.kind == PrimKind::Ring || p.kind == PrimKind::Cone;
    if (round && big > 0) {
        // Beads around the mantle at regular heights.
        const double h = p.kind == PrimKind::Ring ? p.c : (p.kind == PrimKind::Cone ? p.c : p.b);
        const double r_max = p.kind == PrimKind::Ring ? p.b : std::max(p.a, p.kind == PrimKind::Cone ? p.b : 0.0);
        const double minor = std::min({0.08 * r_max, 0.3 * h / big, 0.02 * diag});
        for (int i = 0; i < big; ++i) {
            const double z = (i + 0.5) * h / big;
            double radius = p.kind == PrimKind::Ring ? p.b : p.a;
            if (p.kind == PrimKind::Cone) radius = p.a + (p.b - p.a) * z / h;
            if (radius > 2 * minor) out.push_back(torus(radius, minor, p.at * translate(0, 0, z)));
        }
        big = 0;
    }
    if (!face_sites(p, big + small, diag, at, nrm, size)) return;
    for (size_t i = 0; i < at.size(); ++i) {
        if (int(i) < big) out.push_back(sphere(size, p.at * translate(at[i].x, at[i].y, at[i].z)));
        else out.push_back(ngon_prism(6, size, 0.6 * size, p.at * along(at[i], at[i] + nrm[i])));
    }
}

}  // namespace

void add_detail(Design& d, int level) {
    if (level <= 1) return;
    for (Part& part : d.parts) {
        std::vector<Site> sites;
        for (size_t i = 0; i < part.prims.size(); ++i) {
            const Prim& p = part.prims[i];
            double w = 0.0;
            if (p.kind == PrimKind::Box) w = p.a * p.b;
            if (p.kind == PrimKind::Prism && p.poly.size() >= 3) w = polygon_area(p.poly);
            if (p.kind == PrimKind::Cylinder) w = 2.0 * M_PI * p.a * p.b;
            if (p.kind == PrimKind::Ring) w = 2.0 * M_PI * p.b * p.c;
            if (p.kind == PrimKind::Cone) w = M_PI * (p.a + p.b) * std::hypot(p.c, p.a - p.b);
            if (p.kind == PrimKind::Sphere) w = 4.0 * M_PI * p.a * p.a;
            if (p.kind == PrimKind::Torus) w = 4.0 * M_PI * M_PI * p.a * p.b;
            if (w > 0.0 && std::isfinite(w)) sites.push_back({i, w});
        }
        if (sites.empty()) continue;
        const uint64_t base = part_triangles(part);
        const double diag = part_box(part).diagonal();
        const double deflection = 0.001 * diag;
        // One feature of each size on the largest site, meshed at the part's deflection.
        const Site& top = *std::max_element(sites.begin(), sites.end(),
                                            [](const Site& x, const Site& y) { return x.weight < y.weight; });
        auto cost_of = [&](int big, int small) {
            Part probe;
            add_features(part.prims[top.prim], big, small, diag, probe.prims);
            return probe.prims.empty() ? 0.0 : double(part_triangles(probe, deflection));
        };
        const double cost_big = cost_of(1, 0), cost_small = cost_of(0, 1);
        if (!(cost_big > 0.0) || !(cost_small > 0.0)) continue;
        const double want = double(level - 1) * double(base);
        const double wsum = std::accumulate(sites.begin(), sites.end(), 0.0,
                                            [](double s, const Site& x) { return s + x.weight; });
        // Large features for the bulk, small ones for the rest (so that cheap parts, a 12-triangle
        // box, get detail too), each shared out by weight (largest remainder).
        auto share = [&](int total) {
            std::vector<int> n(sites.size());
            std::vector<std::pair<double, size_t>> rest;
            int given = 0;
            for (size_t i = 0; i < sites.size(); ++i) {
                const double x = total * sites[i].weight / wsum;
                n[i] = int(std::floor(x));
                given += n[i];
                rest.push_back({x - n[i], i});
            }
            std::stable_sort(rest.begin(), rest.end(),
                             [](const auto& x, const auto& y) { return x.first > y.first; });
            for (size_t j = 0; given < total && j < rest.size(); ++j, ++given) ++n[rest[j].second];
            return n;
        };
        auto make = [&](double target) {
            int big = std::min(kMaxFeatures, int(std::floor(target / cost_big)));
            int small = std::min(kMaxFeatures, int(std::llround((target - big * cost_big) / cost_small)));
            const std::vector<int> nb = share(big), ns = share(small);
            std::vector<Prim> added;
            for (size_t i = 0; i < sites.size(); ++i)
                add_features(part.prims[sites[i].prim], nb[i], ns[i], diag, added);
            return added;
        };
        std::vector<Prim> added = make(want);
        if (added.empty()) continue;
        // One correction from the mesher's real count: features on small primitives mesh
        // otherwise than the probe, and prism sites hold at most 8 rings.
        Part trial = part;
        trial.prims.insert(trial.prims.end(), added.begin(), added.end());
        const double got = double(part_triangles(trial)) - double(base);
        if (got > 0.0 && std::abs(got - want) > 0.05 * want) added = make(want * want / got);
        part.prims.insert(part.prims.end(), added.begin(), added.end());
    }
}

}  // namespace cad2sg::samples::detail
