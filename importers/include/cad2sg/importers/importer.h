#pragma once
/// Importers read a file into a Scene (in metres). One interface; the registry picks the
/// importer by content first, then by extension.
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "cad2sg/graph/animation.h"
#include "cad2sg/graph/progress.h"
#include "cad2sg/graph/scene.h"

namespace cad2sg {

/// Linear deflection of the B-rep tessellation: an explicit value and what it is relative to.
struct Deflection {
    enum class Mode {
        Relative,  ///< a fraction of each part's bounding-box diagonal (0 < value < 1)
        Absolute,  ///< a distance in the file's model units (value > 0)
    };
    Mode mode = Mode::Relative;
    double value = 0.001;

    [[nodiscard]] static Deflection relative(double fraction) { return {Mode::Relative, fraction}; }
    [[nodiscard]] static Deflection absolute(double distance) { return {Mode::Absolute, distance}; }
    [[nodiscard]] bool is_relative() const { return mode == Mode::Relative; }
};

/// Shape healing (ShapeFix) of the STEP and IGES transfers.
enum class ShapeHealing {
    /// STEP: Light, read again with Full only if that gives no geometry; IGES: Full.
    Auto,
    Off,
    /// OpenCASCADE's own, inside the transfer.
    Full,
    /// Without the costly self-intersection and small-geometry repairs, run after the
    /// transfer on all cores.
    Light,
};

/// Options shared by all importers, resolved once by the caller (cli/import_options.cpp
/// for the command line); each importer uses what applies to it and derives no default of
/// its own: the defaults are the member initialisers here.
struct ImportOptions {
    /// Linear deflection of the B-rep tessellation (default: relative 0.001).
    Deflection linear_deflection;
    /// Angular deflection in degrees.
    double angular_deflection_deg = 20.0;
    /// Tessellate unique shapes in parallel.
    bool parallel = true;
    /// Turn recoverable problems (warnings) into an InputError.
    bool strict = false;
    /// OBJ: one part per `g` group instead of per `o` object.
    bool obj_groups = false;
    /// Worker threads for parallel work (0 = hardware concurrency).
    unsigned threads = 0;
    /// STEP: code page of 8-bit string bytes (names): "" or "auto" = detect (valid UTF-8
    /// stays UTF-8; otherwise a guess between CP1251 and CP1252), or an OpenCASCADE
    /// read.step.codepage name ("UTF8", "CP1251", "CP1252", "iso8859-5", ...).
    std::string step_codepage;
    /// STEP: the Part 21 text parser. "cad2sg" (default): cad2sg's own, several times faster
    /// than OpenCASCADE's flex/bison one and building the same model; files it does not
    /// take (syntax errors, scopes, ...) go to OpenCASCADE's. "occt": OpenCASCADE's always.
    std::string step_parser = "cad2sg";
    /// Shape healing of the STEP and IGES transfers.
    ShapeHealing shape_healing = ShapeHealing::Auto;
    /// STEP/IGES: the 2D Delaunay algorithm of BRepMesh. "delabella" (default) is
    /// OpenCASCADE 7.6's faster one (half the meshing time on as1_motor.step); the faces it
    /// leaves untriangulated or whose triangles stray more than 1.5x the deflection from the
    /// surface are meshed again with "watson", the stock default.
    std::string mesh_algo = "delabella";
    /// STEP/IGES: compute the exact B-rep bounds (ImportReport::brep_bounds); costs time.
    bool compute_brep_bounds = false;
    /// STEP/IGES: measure how far the triangles lie from the B-rep surfaces
    /// (ImportReport::deviation_max / deviation_rms); costs a few surface evaluations per
    /// triangle.
    bool measure_deviation = false;
    /// glTF buffer uris, OBJ mtllib: also read files outside the folder of the file that
    /// names them (absolute paths, "..", symlinks leading out). Off by default: an input
    /// from elsewhere must not read the machine's files (importers/src/referenced_file.h).
    /// Special files (devices, pipes, folders) are refused either way.
    bool allow_external_files = false;
    ProgressFn progress;
};

/// What an import did: warnings (one line each, counted by kind), timings and counters.
struct ImportReport {
    std::vector<std::string> warnings;
    std::map<std::string, int64_t> counts;  ///< e.g. "syntax_errors", "unresolved_references"
    double read_seconds = 0.0;
    double tessellate_seconds = 0.0;
    double build_seconds = 0.0;
    std::string format;  ///< "STEP", "IGES", "OBJ", "glTF", ...
    std::string unit;    ///< the file's declared length unit, if known
    double unit_to_metre = 1.0;
    /// Finer timings by stage ("parse", "transfer", "xcaf", "mesh", "scene", ...), seconds.
    std::map<std::string, double> stage_seconds;
    /// STEP/IGES with ImportOptions::compute_brep_bounds: the exact B-rep bounds of the visible
    /// parts' faces in metres, world frame; empty otherwise.
    Aabb brep_bounds;
    /// STEP/IGES with ImportOptions::measure_deviation: distance of the tessellation from the
    /// B-rep, in metres, over the centroid and the edge midpoints of every triangle: the
    /// maximum of the distances to the nearest surface points, and an upper bound of their
    /// RMS (most points are measured at the surface point of the same UV parameters, as
    /// BRepMesh's deflection control does). `deviation_samples` points; 0 if not measured.
    double deviation_max = 0.0;
    double deviation_rms = 0.0;
    int64_t deviation_samples = 0;

    /// The node animation the file carries (glTF: the node TRS channels of its first
    /// animation), node ids of the returned Scene; empty if none.
    Animation animation;
    void warn(std::string line) { warnings.push_back(std::move(line)); }
};

class Importer {
  public:
    virtual ~Importer() = default;
    /// A short format name: "STEP", "IGES", "OBJ", "glTF".
    [[nodiscard]] virtual std::string_view format() const = 0;
    /// Lower-case file extensions with the dot: ".step", ".stp".
    [[nodiscard]] virtual std::vector<std::string> extensions() const = 0;
    /// True if the first bytes of a file (up to 4 KiB) look like this format.
    [[nodiscard]] virtual bool sniff(std::string_view head) const = 0;
    /// Reads `path`. Throws InputError if the file is this format but unusable, with a
    /// message naming the file and what is wrong.
    [[nodiscard]] virtual Scene read(const std::filesystem::path& path, const ImportOptions& opt,
                                     ImportReport& report) const = 0;
};

/// All built-in importers.
const std::vector<std::unique_ptr<Importer>>& importers();

/// Reads `path` with the importer whose `sniff` accepts the file's head, or else the one
/// claiming its extension. Checks first that the file exists, is a regular file and is not
/// empty. Throws UnsupportedFormatError if no importer claims it, InputError if unusable.
/// With `opt.strict`, warnings become an InputError. A scene with a NaN or infinite vertex,
/// transform (local, or world after composing) or box is refused (reject_non_finite).
[[nodiscard]] Scene import_file(const std::filesystem::path& path, const ImportOptions& opt,
                                ImportReport& report);

/// Throws InputError naming `file` and the node when a vertex, a local or world transform or
/// a box of `s` is NaN or infinite (issue 15: non-finite numbers never reach the renderer).
void reject_non_finite(const Scene& s, const std::string& file);

}  // namespace cad2sg
