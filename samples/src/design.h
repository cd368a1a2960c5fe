#pragma once
// The generator's own model of a sample: parts (lists of parametric primitives) and
// assemblies (lists of placed components) forming a DAG, built bottom-up so that an assembly
// only refers to parts and to assemblies with a smaller index. Everything downstream (counts,
// bounds, XCAF document, STEP file) is a pure function of a Design, so determinism reduces to
// building the Design deterministically. Units: millimetres.
#include <glm/glm.hpp>

#include <cstdint>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "cad2sg/graph/aabb.h"
#include "cad2sg/samples/samples.h"

namespace cad2sg::samples::detail {

/// Portable random numbers: std::mt19937_64's sequence is fixed by the standard, but the
/// std::uniform_*_distribution algorithms are not (they differ across standard libraries),
/// so the distributions are implemented here.
class Rng {
public:
    explicit Rng(uint64_t seed) : engine_(seed) {}
    /// Uniform in [0, 1) with 53 random bits.
    double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    /// Uniform integer in [0, n), n > 0, by rejection (no modulo bias).
    uint64_t below(uint64_t n) {
        const uint64_t limit = UINT64_MAX - UINT64_MAX % n;
        uint64_t x = engine_();
        while (x >= limit) x = engine_();
        return x % n;
    }
    /// Uniform integer in [lo, hi].
    int range(int lo, int hi) { return lo + static_cast<int>(below(static_cast<uint64_t>(hi - lo) + 1)); }
    bool chance(double p) { return uniform() < p; }

private:
    std::mt19937_64 engine_;
};

struct Rgb {
    double r = 0.8, g = 0.8, b = 0.8;
};

enum class PrimKind : uint8_t {
    Box,       // a=dx b=dy c=dz, corner at the origin
    Cylinder,  // a=radius b=height, base on z=0 along +z
    Cone,      // a=base radius b=top radius c=height
    Sphere,    // a=radius, centred
    Torus,     // a=major b=minor radius, in the XY plane
    Ring,      // a=inner b=outer radius c=height: a tube, revolved (no boolean)
    Prism,     // `poly` (XY polygon, counter-clockwise) extruded by a along +z
    Face,      // a=dx b=dy: one planar face (zero thickness) in z=0, corner at the origin
};

/// A primitive placed in its part's frame by `at` (rigid).
struct Prim {
    PrimKind kind = PrimKind::Box;
    double a = 0, b = 0, c = 0;
    std::vector<glm::dvec2> poly;
    glm::dmat4 at{1.0};  ///< rigid or mirrored: baked into the B-rep
};

/// A part product: one shape (a compound when it has several primitives), one color.
struct Part {
    std::string name;
    std::vector<Prim> prims;
    Rgb color;
};

/// A placed component of an assembly: a part (`is_part`) or an earlier assembly.
struct Component {
    bool is_part = true;
    uint32_t ref = 0;
    glm::dmat4 place{1.0};  ///< rigid (det +1): STEP placements cannot mirror
    std::string name;       ///< instance name (empty: none written)
    std::optional<Rgb> color;  ///< instance color overriding the product's
};

struct Assembly {
    std::string name;
    std::vector<Component> comps;
};

/// One animated top node (f1anim): its world matrix (mm, column-major) per frame.
struct AnimTrack {
    std::string name;  ///< the instance name of the component under the top assembly
    std::vector<glm::dmat4> frames;
};

struct Design {
    std::vector<Part> parts;
    std::vector<Assembly> assemblies;  ///< the last one is the top assembly
    double fps = 30.0;
    std::vector<AnimTrack> tracks;

    uint32_t add_part(Part p) {
        parts.push_back(std::move(p));
        return static_cast<uint32_t>(parts.size() - 1);
    }
    uint32_t add_assembly(Assembly a) {
        assemblies.push_back(std::move(a));
        return static_cast<uint32_t>(assemblies.size() - 1);
    }
    [[nodiscard]] uint32_t top() const { return static_cast<uint32_t>(assemblies.size() - 1); }
};

// Placement helpers (mm, radians).
glm::dmat4 translate(double x, double y, double z);
glm::dmat4 rotate_x(double a);
glm::dmat4 rotate_y(double a);
glm::dmat4 rotate_z(double a);
glm::dmat4 mirror_x();  ///< x -> -x (det -1)

// Primitive helpers.
Prim box(double dx, double dy, double dz, const glm::dmat4& at = glm::dmat4(1.0));
/// A box centred on (cx, cy, cz).
Prim cbox(double cx, double cy, double cz, double dx, double dy, double dz);
Prim cylinder(double r, double h, const glm::dmat4& at = glm::dmat4(1.0));
Prim cone(double r1, double r2, double h, const glm::dmat4& at = glm::dmat4(1.0));
Prim sphere(double r, const glm::dmat4& at = glm::dmat4(1.0));
Prim torus(double major, double minor, const glm::dmat4& at = glm::dmat4(1.0));
Prim ring(double ri, double ro, double h, const glm::dmat4& at = glm::dmat4(1.0));
Prim prism(std::vector<glm::dvec2> poly, double h, const glm::dmat4& at = glm::dmat4(1.0));
/// A regular polygon prism (hexagon: n = 6), circumradius r.
Prim ngon_prism(int n, double r, double h, const glm::dmat4& at = glm::dmat4(1.0));
/// A spur-gear-like prism: `teeth` teeth between radii r_root and r_tip.
Prim gear_prism(int teeth, double r_root, double r_tip, double h, const glm::dmat4& at = glm::dmat4(1.0));
Prim face(double dx, double dy, const glm::dmat4& at = glm::dmat4(1.0));

/// A part of one primitive.
Part part(std::string name, Rgb color, std::vector<Prim> prims);

/// Counts and bounds of a design (iterative over the DAG; bounds in metres).
DesignedCounts count(const Design& d);
/// The analytic box of one part in its own frame (mm).
Aabb part_box(const Part& p);

/// Parts in the expanded subtree of assembly `a`.
uint64_t expanded_parts(const Design& d, uint32_t a);
/// A placement taking +z to the direction from `from` to `to`, origin at `from` (rods, arms).
glm::dmat4 along(const glm::dvec3& from, const glm::dvec3& to);

/// Instances of every part in the expanded tree (index = part index).
std::vector<uint64_t> part_instances(const Design& d);

/// "base_7": instance names.
std::string fmt_name(const char* base, int i);

/// Part count at scale s for a count n designed at scale 1: round(n * s), at least `min`.
int scaled(double n, double s, int min = 1);

// The samples (each in its own file).
Design make_picker(double scale, uint64_t seed);
Design make_boombox(double scale, uint64_t seed);
Design make_f1(double scale, uint64_t seed);
Design make_f1anim(double scale, uint64_t seed);
Design make_city(double scale, uint64_t seed);
Design make_bigcity(double scale, uint64_t seed);
Design make_hardcases(double scale, uint64_t seed);
Design make_gearbox(double scale, uint64_t seed);

/// The f1 car as an assembly inside `d` (for f1 and f1anim); returns its assembly index.
uint32_t add_f1_car(Design& d, double scale, Rng& rng, const std::string& prefix);
/// The city tile without its ground (for city and bigcity); returns its assembly index and
/// writes the tile's extent (mm) in x and y.
uint32_t add_city_tile(Design& d, double scale, Rng& rng, double& extent_x, double& extent_y);

/// Writes the design as STEP AP214 to `path` (not atomically: the caller owns that).
void write_step(const Design& d, const std::filesystem::path& path, const ProgressFn& progress);
/// Renumbers the DATA section of a written STEP file by content (step_canonical.cpp), so that
/// equal documents give equal bytes whatever order OCCT's hash maps visited them in.
void canonicalize_step_file(const std::filesystem::path& path);
/// Triangles drawn when each unique part is meshed at the importer's default deflection.
uint64_t estimate_design_triangles(const Design& d);
/// Triangles of one part meshed with `linear_deflection` (mm; <= 0: the importer's default,
/// 0.001 of the part's box diagonal) and an angular deflection of 20 degrees.
uint64_t part_triangles(const Part& part, double linear_deflection = 0.0);

/// Heavier samples (`cad2sg samples --detail N`, issue 12 section 3): gives every part about
/// `level` times its triangles by adding small real features to its own primitives (rivet
/// and bolt heads on box, prism and cap faces, beads around cylinders and tubes). Structure, names, colors
/// and part counts are unchanged; level <= 1 leaves the design untouched. Deterministic.
void add_detail(Design& d, int level);

}  // namespace cad2sg::samples::detail
