#pragma once
/// Sample scenes: generated CAD assemblies with the character of the thesis's test models
/// (Appendix 8.2: Cotton Picker, Formula One, F1 animation, City, Big City, Boom Box), built
/// from parametric OpenCASCADE solids and written as real STEP AP214 through XDE: assembly
/// structure, product and instance names, part and instance colors, and shared parts as real
/// STEP instances (one product, many placements).
///
/// Deterministic: the same (name, scale, seed) gives a byte-identical file on the same build
/// (the STEP header's time stamp is fixed). No OpenCASCADE type appears in this header.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "cad2sg/graph/aabb.h"
#include "cad2sg/graph/progress.h"

namespace cad2sg::samples {

/// Counts of a sample as designed (from the generator's own model, before any STEP is written).
struct DesignedCounts {
    /// Part instances: the geometry nodes an importer that keeps one node per part instance
    /// produces (every leaf placement in the fully expanded assembly tree).
    uint64_t parts = 0;
    /// Distinct part products (unique meshes when the importer shares one mesh per product).
    uint64_t unique_parts = 0;
    /// Distinct assembly products (including the top assembly).
    uint64_t assemblies = 0;
    /// Assembly components written (NEXT_ASSEMBLY_USAGE_OCCURRENCEs), i.e. before expansion.
    uint64_t components = 0;
    /// Assembly levels from the top assembly (level 1) down to the deepest part.
    uint32_t depth = 0;
    /// Conservative bounds in metres: each primitive's box transformed through its placements.
    /// The tessellated scene lies inside; the top-level enclosures (chassis, case, ground) make
    /// it tight on most axes.
    Aabb bounds;
};

/// One sample in the catalogue.
struct SampleInfo {
    std::string name;
    std::string description;
    /// The largest scale that still renders at interactive rates on the reference machine
    /// (2 cores, llvmpipe ~15 M indexed triangles/s): the rule is "at most ~1 M triangles drawn
    /// at the default deflection", rounded down to a step of 0.05 and capped at 1; measured,
    /// see docs/samples.md.
    double default_scale = 1.0;
    /// Triangles drawn at scale 1 at the importer's default deflection (measured by
    /// bench/samples_generate.sh; the basis of `default_scale`). 0 = not measured yet.
    uint64_t triangles_at_scale_1 = 0;
    /// Average depth complexity from a set of views, measured by the renderer. Empty until the
    /// renderer exists and has measured it: never a made-up number.
    std::optional<double> depth_complexity;
};

/// All samples, in a fixed order.
[[nodiscard]] const std::vector<SampleInfo>& catalogue();

/// The sample called `name`. Throws UsageError("unknown sample 'x' (known: ...)").
[[nodiscard]] const SampleInfo& find_sample(std::string_view name);

/// The designed counts of `name` at `scale` and `seed`, without building geometry (fast).
/// Throws UsageError for an unknown name or a scale that is not finite and > 0.
[[nodiscard]] DesignedCounts designed_counts(std::string_view name, double scale, uint64_t seed = 1);

/// The largest `detail` level accepted by generate() / estimate_triangles().
inline constexpr int kMaxDetail = 64;
/// `detail` (>= 1) in generate() / estimate_triangles(): 1 is the sample as designed (the
/// default files, byte for byte); N > 1 gives every part about N times its triangles through
/// small real features on its own primitives (rivet and bolt heads on box, prism and cap faces,
/// beads around cylinders and tubes), same structure, names, colors and part counts (designed_counts() has no
/// detail; generate()'s counts do, their bounds grown by the heads that stand out of a
/// face, at most 2 % of a part's diagonal). Each part is meshed twice more to size its
/// features: seconds, not minutes.
/// Throws UsageError outside [1, kMaxDetail].
void check_detail(int detail);

/// What `generate` did.
struct GenerateResult {
    DesignedCounts counts;
    std::vector<std::filesystem::path> files;  ///< the STEP file first, then side files
    uint64_t step_bytes = 0;
    double seconds = 0.0;
};

/// Generates sample `name` at `scale` (multiplies part counts, keeping the character) and
/// writes it to `out` as STEP AP214 (millimetres), atomically: on failure nothing is left at
/// `out`. `f1anim` also writes `<out without extension>.anim.json` (per-frame transforms of
/// the cars' top nodes; see docs/samples.md). Reports stages "samples: build" and
/// "samples: write" through `progress` (may be empty).
/// Throws UsageError (unknown name, bad scale), OutputError (cannot write `out`).
GenerateResult generate(std::string_view name, double scale, uint64_t seed,
                        const std::filesystem::path& out, const ProgressFn& progress = {},
                        int detail = 1);

/// Triangles drawn at `scale` when every unique part is tessellated the way the importer does by
/// default (linear deflection 0.001 of the part's box diagonal, angular 20 degrees) and counted
/// once per instance. Builds the unique parts' shapes (no STEP writing). A cross-check of the
/// importer's figure and the basis of `SampleInfo::default_scale`.
[[nodiscard]] uint64_t estimate_triangles(std::string_view name, double scale, uint64_t seed = 1,
                                          int detail = 1);

/// What a STEP file holds, read back with OpenCASCADE's own XDE reader (independent of
/// cad2sg's importer): used by the tests to check that the file says what was designed.
struct StepSummary {
    uint64_t parts = 0;         ///< leaf part instances in the expanded tree
    uint64_t unique_parts = 0;  ///< distinct part labels referenced
    uint32_t depth = 0;         ///< as DesignedCounts::depth
    uint64_t named = 0;         ///< part and assembly labels with a non-empty name
    uint64_t colored_parts = 0; ///< part labels with a surface/generic color
    uint64_t colored_instances = 0;  ///< component labels with an instance color
    Aabb bounds;                ///< metres; the same conservative rule as DesignedCounts::bounds
};
/// Reads `path` with STEPCAFControl_Reader. Throws InputError if it cannot be read.
[[nodiscard]] StepSummary inspect_step(const std::filesystem::path& path);

}  // namespace cad2sg::samples
