// XCAF document -> Scene.
//
// Mapping rules (the contract the STEP and IGES importers share):
// * Structure: the root group holds every top-level free shape. An assembly becomes a Group
//   node; each component (XCAF reference label) becomes one node: a Group if it refers to an
//   assembly, a Geometry node if it refers to a part. The tree is walked with an explicit
//   stack (no recursion: deep files cannot overflow the C++ stack).
// * Names: the instance (reference label) name, else the product (referred label) name, else
//   "<kind> <label entry>". OpenCASCADE's generated "=>[0:1:1:2]" names are never used; raw
//   CR/LF from wrapped STEP strings are cleaned. source_path = the label entries from the root
//   joined with '/'.
// * Skipped: invisible items (XCAFDoc_ColorTool::IsVisible false on the instance or its
//   definition) -> notes["invisible_items"]; assemblies without components ->
//   notes["empty_assemblies"]; parts whose shape gives no triangle -> kept as a Transform node
//   (the Scene gives Geometry nodes a mesh) and counted in notes["untriangulated_parts"]
//   (it had faces), notes["parts_without_faces"] (wires, points) or
//   notes["parts_without_shape"] (a product without a shape): only the first loses geometry.
// * Sharing: a part shape used by several instances is tessellated once (key: its TShape and
//   orientation) and its Mesh referenced by every instance.
// * Colors, most specific first: a face's own color (a sub-shape label of the part: face,
//   shell or solid) > the instance's color > the part definition's color > the colors of the
//   enclosing assembly instances/definitions (nearest first) > a neutral grey. A mesh has one
//   Primitive per material. Instances whose effective part color differs from the mesh's:
//   if the mesh is a single primitive drawn with the part color, Scene::material_override
//   carries the instance's material (the mesh stays shared); if it also has face colors, the
//   instance gets its own copy of the mesh with the part-colored primitive re-materialed.
//   Quantity_Color is linear RGB in OpenCASCADE 7.6, as glTF's baseColorFactor is: copied as is.
// * Units: the document is in `XdeUnits::doc_unit_to_metre`; meshes and translations are
//   scaled to metres.
// * Precision: each mesh is stored relative to its own box centre (float), the centre goes
//   into the geometry node's double local transform: local = instance_location *
//   part_shape_location * translate(centre).
// * Normals and winding are right in the mesh frame: reversed faces flip both the normal and
//   the triangle winding; a mirrored face location flips the winding back. A mirrored
//   instance placement is left to the world matrix (negative determinant; glTF flips the
//   front face for such nodes by specification).
#include "occt_xde_scene.h"

#include <BRepBndLib.hxx>
#include <BRepBuilderAPI_Copy.hxx>
#include <BRepMesh_IncrementalMesh.hxx>
#include <BRepTools.hxx>
#include <BRep_Builder.hxx>
#include <BRep_Tool.hxx>
#include <Bnd_Box.hxx>
#include <Geom_Surface.hxx>
#include <Interface_Check.hxx>
#include <Message.hxx>
#include <Message_Messenger.hxx>
#include <Message_ProgressIndicator.hxx>
#include <Message_ProgressScope.hxx>
#include <Poly_Triangulation.hxx>
#include <Quantity_ColorRGBA.hxx>
#include <ShapeAnalysis_Surface.hxx>
#include <Standard_Failure.hxx>
#include <StdPrs_ToolTriangulatedShape.hxx>
#include <TCollection_AsciiString.hxx>
#include <TDF_Label.hxx>
#include <TDF_LabelSequence.hxx>
#include <TDF_Tool.hxx>
#include <TDataStd_Name.hxx>
#include <TDocStd_Application.hxx>
#include <TopExp_Explorer.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Face.hxx>
#include <TopoDS_Shape.hxx>
#include <XCAFApp_Application.hxx>
#include <XCAFDoc_ColorTool.hxx>
#include <XCAFDoc_DocumentTool.hxx>
#include <XCAFDoc_ShapeTool.hxx>
#include <XCAFDoc_VisMaterial.hxx>
#include <XCAFDoc_VisMaterialTool.hxx>
#include <Standard_ErrorHandler.hxx>
#include <gp_Trsf.hxx>

#include <fmt/format.h>
#include <glm/gtc/matrix_transform.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <thread>
#include <unordered_map>

#ifdef __linux__
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#endif

#include "cad2sg/graph/errors.h"

namespace cad2sg::detail {
namespace {

using Clock = std::chrono::steady_clock;

// ---------------------------------------------------------------------------------------
// Messages

std::mutex& reader_mutex() {
    static std::mutex m;
    return m;
}

class CapturingPrinter : public Message_Printer {
public:
    mutable std::mutex mutex;
    mutable std::vector<OcctMessageCapture::Line> lines;

protected:
    void send(const TCollection_AsciiString& text, const Message_Gravity gravity) const override {
        if (gravity < Message_Warning) return;
        std::lock_guard<std::mutex> g(mutex);
        if (lines.size() < 100000) lines.push_back({gravity, clean_name(text.ToCString())});
    }
};

// ---------------------------------------------------------------------------------------
// Small conversions

std::string label_entry(const TDF_Label& l) {
    TCollection_AsciiString e;
    TDF_Tool::Entry(l, e);
    return e.ToCString();
}

std::string label_name(const TDF_Label& l) {
    Handle(TDataStd_Name) n;
    if (l.IsNull() || !l.FindAttribute(TDataStd_Name::GetID(), n)) return {};
    // A zero replacement character converts the extended string to UTF-8.
    std::string s = clean_name(TCollection_AsciiString(n->Get(), '\0').ToCString());
    // OpenCASCADE names unnamed references after their label ("=>[0:1:1:2]"): not a name.
    if (s.rfind("=>", 0) == 0) return {};
    return s;
}

glm::dmat4 to_dmat4(const gp_Trsf& t) {
    glm::dmat4 m(1.0);
    for (int r = 1; r <= 3; ++r)
        for (int c = 1; c <= 4; ++c) m[c - 1][r - 1] = t.Value(r, c);
    return m;
}

/// A document-unit transform expressed in metres: same linear part, translation scaled.
glm::dmat4 to_metres(glm::dmat4 m, double s) {
    m[3] = glm::dvec4(glm::dvec3(m[3]) * s, 1.0);
    return m;
}

std::optional<Quantity_ColorRGBA> label_color(const Handle(XCAFDoc_ColorTool)& ct,
                                              const Handle(XCAFDoc_VisMaterialTool)& vt,
                                              const TDF_Label& l) {
    if (l.IsNull()) return std::nullopt;
    if (!vt.IsNull()) {
        Handle(XCAFDoc_VisMaterial) vm = vt->GetShapeMaterial(l);
        if (!vm.IsNull() && !vm->IsEmpty()) return vm->BaseColor();
    }
    Quantity_ColorRGBA c;
    if (ct->GetColor(l, XCAFDoc_ColorSurf, c) || ct->GetColor(l, XCAFDoc_ColorGen, c)) return c;
    return std::nullopt;
}

Material to_material(const std::optional<Quantity_ColorRGBA>& c) {
    Material m;
    if (!c) {
        m.name = "default";
        return m;
    }
    const Quantity_Color& rgb = c->GetRGB();  // linear RGB in OCCT >= 7.5
    m.base_color = glm::vec3(static_cast<float>(rgb.Red()), static_cast<float>(rgb.Green()),
                             static_cast<float>(rgb.Blue()));
    m.opacity = std::clamp(c->Alpha(), 0.0f, 1.0f);
    m.name = fmt::format("color_{:02x}{:02x}{:02x}", int(std::lround(m.base_color.r * 255)),
                         int(std::lround(m.base_color.g * 255)),
                         int(std::lround(m.base_color.b * 255)));
    if (m.opacity < 1.0f) m.name += fmt::format("_a{:02x}", int(std::lround(m.opacity * 255)));
    return m;
}

// ---------------------------------------------------------------------------------------
// Tessellation of unique shapes

/// Distances of tessellation samples from the B-rep (document units).
struct DeviationStats {
    double max = 0.0;
    double sum_sq = 0.0;
    int64_t samples = 0;
};

/// One unique part shape: tessellated once, its mesh shared by all instances.
struct UniqueShape {
    TopoDS_Shape shape;            ///< located-free (identity location), orientation kept
    TDF_Label definition;          ///< the part label (for sub-shape colors)
    std::vector<int32_t> face_material;  ///< per face in TopExp order; -1 = the part color
    size_t face_count = 0;
    bool serial = false;           ///< shares faces with another unique shape: mesh alone
    std::string name;              ///< the first instance's part name (for warnings)

    // Results of tessellation (worker thread):
    std::vector<glm::dvec3> positions;  ///< document units, part frame
    std::vector<glm::vec3> normals;
    /// Indices per material slot: key = face_material value (-1 = part color).
    std::map<int32_t, std::vector<uint32_t>> slots;
    size_t untriangulated_faces = 0;
    double coarsen = 1.0;          ///< deflection factor; >1 on the retry after a timeout
    bool failed = false;
    bool timed_out = false;
    bool remeshed_watson = false;  ///< faces Delabella left bare or astray, meshed with Watson
    DeviationStats deviation;      ///< with ImportOptions::measure_deviation
    std::string failure;
};

/// Aborts BRepMesh at a deadline: some B-reps make its Delaunay loop for minutes or forever
/// (iges/bug22869_Spring.igs hangs the stock `incmesh` too). The faces meshed by then keep
/// their triangles; the rest count as untriangulated.
class DeadlineIndicator : public Message_ProgressIndicator {
public:
    explicit DeadlineIndicator(Clock::time_point deadline) : deadline_(deadline) {}
    Standard_Boolean UserBreak() override {
        if (Clock::now() < deadline_) return false;
        expired_ = true;
        return true;
    }
    void Show(const Message_ProgressScope&, const Standard_Boolean) override {}
    [[nodiscard]] bool expired() const { return expired_; }

private:
    Clock::time_point deadline_;
    std::atomic<bool> expired_{false};
};

/// Seconds one unique shape may take to mesh; CAD2SG_TESSELLATION_TIMEOUT overrides (tests).
double tessellation_timeout_seconds() {
    static const double t = [] {
        const char* e = std::getenv("CAD2SG_TESSELLATION_TIMEOUT");
        const double v = e ? std::atof(e) : 0.0;
        return v > 0.0 ? v : 60.0;
    }();
    return t;
}

/// The distance of the triangulation of `face` from its surface, sampled at the centroid and
/// the edge midpoints of every triangle. The surface is first evaluated at the mean of the
/// corners' UV parameters (what BRepMesh's deflection control checks); where that point may
/// be too far (a parametrisation that bends, a pole, a seam), the nearest surface point is
/// searched from there (ShapeAnalysis_Surface) and the smaller distance kept. Returns the
/// largest distance (document units), stopping early once it exceeds `stop_above`; adds
/// every sample to `acc` if given (whose `max` so far also guides the refinement).
double face_deviation(const TopoDS_Face& face, const Handle(Poly_Triangulation)& tri,
                      const TopLoc_Location& tri_loc, double deflection, double stop_above,
                      DeviationStats* acc = nullptr) {
    if (tri.IsNull() || !tri->HasUVNodes()) return 0.0;
    TopLoc_Location surf_loc;
    const Handle(Geom_Surface)& surf = BRep_Tool::Surface(face, surf_loc);
    if (surf.IsNull()) return 0.0;
    // Chord points go into the surface's frame (one transform per sample, not two).
    const gp_Trsf tri_to_surf = surf_loc.Transformation().Inverted() * tri_loc.Transformation();
    const bool same_frame = tri_to_surf.Form() == gp_Identity;
    Handle(ShapeAnalysis_Surface) nearest;  // built on the first sample that needs it
    // The refinement can only lower a distance. Checking against a limit, refine only what
    // would fail it; measuring, what might raise the maximum (above half of the largest
    // distance so far, from the faces before too): the maximum is then the nearest-point
    // distance, the RMS an upper bound of it.
    double worst = 0.0;
    const double known_max = acc ? acc->max : 0.0;
    auto refine_above = [&] {
        return std::isfinite(stop_above) ? stop_above : 0.5 * std::max(worst, known_max);
    };
    auto sample = [&](const gp_XYZ& chord, const gp_XY& uv) {
        gp_Pnt p(chord);
        if (!same_frame) p.Transform(tri_to_surf);
        double d = p.Distance(surf->Value(uv.X(), uv.Y()));
        if (d > refine_above()) {
            if (nearest.IsNull()) nearest = new ShapeAnalysis_Surface(surf);
            nearest->NextValueOfUV(gp_Pnt2d(uv), p, 1e-9 * (1.0 + deflection));
            d = std::min(d, nearest->Gap());
        }
        if (!std::isfinite(d)) return;
        worst = std::max(worst, d);
        if (acc) {
            acc->max = std::max(acc->max, d);
            acc->sum_sq += d * d;
            ++acc->samples;
        }
    };
    const int n = tri->NbNodes();
    for (int t = 1; t <= tri->NbTriangles() && worst <= stop_above; ++t) {
        int a, b, c;
        tri->Triangle(t).Get(a, b, c);
        if (a < 1 || b < 1 || c < 1 || a > n || b > n || c > n) continue;
        const gp_XYZ pa = tri->Node(a).XYZ(), pb = tri->Node(b).XYZ(), pc = tri->Node(c).XYZ();
        const gp_XY ua = tri->UVNode(a).XY(), ub = tri->UVNode(b).XY(), uc = tri->UVNode(c).XY();
        sample((pa + pb + pc) / 3.0, (ua + ub + uc) / 3.0);
        // An inner edge is measured from both its triangles: the maximum is the same, the
        // RMS weighs inner edges twice.
        sample((pa + pb) * 0.5, (ua + ub) * 0.5);
        sample((pb + pc) * 0.5, (ub + uc) * 0.5);
        sample((pc + pa) * 0.5, (uc + ua) * 0.5);
    }
    return worst;
}

/// How far past the requested deflection a Delabella face may stray before it is meshed
/// again with Watson (Watson itself overshoots by up to 1.12x on as1_motor's torus).
constexpr double kDelabellaDeviationLimit = 1.5;

void tessellate(UniqueShape& u, const XdeUnits& units, const ImportOptions& opt, double def_rel,
                bool in_parallel) {
    try {
        double deflection;
        if (opt.relative) {
            Bnd_Box box;
            BRepBndLib::Add(u.shape, box, false);
            if (box.IsVoid()) return;
            const double diag = std::sqrt(box.SquareExtent());
            if (!(diag > 0.0) || !std::isfinite(diag)) return;
            deflection = def_rel * diag;
        } else {
            deflection = opt.linear_deflection * units.model_unit_in_doc_units;
        }
        deflection *= u.coarsen;
        if (!(deflection > 0.0)) deflection = 1e-3;
        const double angle = opt.angular_deflection_deg * M_PI / 180.0;
        IMeshTools_Parameters params;
        params.Deflection = deflection;
        params.Angle = angle;
        params.Relative = false;
        params.InParallel = in_parallel;
        Handle(DeadlineIndicator) deadline = new DeadlineIndicator(
            Clock::now() + std::chrono::duration_cast<Clock::duration>(
                               std::chrono::duration<double>(tessellation_timeout_seconds())));
        params.MeshAlgo = opt.mesh_algo == "watson" ? IMeshTools_MeshAlgoType_Watson
                                                    : IMeshTools_MeshAlgoType_Delabella;
        {
            BRepMesh_IncrementalMesh mesher(u.shape, params, deadline->Start());
        }
        if (params.MeshAlgo == IMeshTools_MeshAlgoType_Delabella && !deadline->expired()) {
            // Delabella gives up on some faces that Watson meshes, and on some it strays from
            // the surface by several times the deflection (a long cone of as1_motor: 4.4x).
            // Such faces are meshed again with Watson (BRepMesh keeps the part's other faces,
            // meshed at this deflection, and their edge discretisation).
            bool redo = false;
            BRep_Builder builder;
            for (TopExp_Explorer ex(u.shape, TopAbs_FACE); ex.More(); ex.Next()) {
                const TopoDS_Face& face = TopoDS::Face(ex.Current());
                TopLoc_Location loc;
                const Handle(Poly_Triangulation)& tri = BRep_Tool::Triangulation(face, loc);
                if (tri.IsNull() || tri->NbTriangles() == 0) {
                    redo = true;
                    continue;
                }
                const double limit = kDelabellaDeviationLimit * deflection;
                if (face_deviation(face, tri, loc, deflection, limit) > limit) {
                    builder.UpdateFace(face, Handle(Poly_Triangulation)());  // mesh it again
                    redo = true;
                }
            }
            if (redo) {
                params.MeshAlgo = IMeshTools_MeshAlgoType_Watson;
                BRepMesh_IncrementalMesh mesher(u.shape, params, deadline->Start());
                u.remeshed_watson = true;
            }
        }
        u.timed_out = deadline->expired();

        size_t face_index = 0;
        for (TopExp_Explorer ex(u.shape, TopAbs_FACE); ex.More(); ex.Next(), ++face_index) {
            const TopoDS_Face& face = TopoDS::Face(ex.Current());
            TopLoc_Location loc;
            const Handle(Poly_Triangulation)& tri = BRep_Tool::Triangulation(face, loc);
            if (tri.IsNull() || tri->NbTriangles() == 0 || tri->NbNodes() == 0) {
                ++u.untriangulated_faces;
                continue;
            }
            if (!tri->HasNormals()) StdPrs_ToolTriangulatedShape::ComputeNormals(face, tri);
            if (opt.measure_deviation)
                face_deviation(face, tri, loc, deflection, std::numeric_limits<double>::infinity(),
                               &u.deviation);
            const gp_Trsf trsf = loc.Transformation();
            const bool identity = trsf.Form() == gp_Identity;
            const bool mirrored = trsf.VectorialPart().Determinant() < 0.0;
            const bool reversed = face.Orientation() == TopAbs_REVERSED;
            const auto base = static_cast<uint32_t>(u.positions.size());
            for (int i = 1; i <= tri->NbNodes(); ++i) {
                gp_Pnt p = tri->Node(i);
                if (!identity) p.Transform(trsf);
                u.positions.emplace_back(p.X(), p.Y(), p.Z());
                gp_Dir n(0, 0, 1);
                if (tri->HasNormals()) n = tri->Normal(i);
                if (!identity) n.Transform(trsf);
                if (reversed) n.Reverse();
                u.normals.emplace_back(static_cast<float>(n.X()), static_cast<float>(n.Y()),
                                       static_cast<float>(n.Z()));
            }
            const int32_t slot =
                face_index < u.face_material.size() ? u.face_material[face_index] : -1;
            auto& idx = u.slots[slot];
            const bool flip = reversed != mirrored;
            for (int t = 1; t <= tri->NbTriangles(); ++t) {
                int a, b, c;
                tri->Triangle(t).Get(a, b, c);
                if (flip) std::swap(b, c);
                const int n = tri->NbNodes();
                if (a < 1 || b < 1 || c < 1 || a > n || b > n || c > n) continue;
                idx.push_back(base + static_cast<uint32_t>(a - 1));
                idx.push_back(base + static_cast<uint32_t>(b - 1));
                idx.push_back(base + static_cast<uint32_t>(c - 1));
            }
        }
    } catch (const Standard_Failure& e) {
        u.failed = true;
        u.failure = e.GetMessageString() ? e.GetMessageString() : "OpenCASCADE exception";
    } catch (const std::exception& e) {
        u.failed = true;
        u.failure = e.what();
    }
}

/// The mesh of a unique shape, centred on its box centre and scaled to metres.
/// `part_material` draws the faces without a color of their own. Triangles whose corners
/// weld into one vertex (two nodes of a face at one float position: no area) are left out
/// and added to `degenerate`.
Mesh make_mesh(const UniqueShape& u, int32_t part_material, double to_m, glm::dvec3& centre,
               int64_t& degenerate) {
    Aabb box;
    for (const auto& p : u.positions) box.extend(p);
    centre = box.empty() ? glm::dvec3(0.0) : box.center();
    Mesh m;
    // Weld: faces meet at edges with the same nodes; where the surfaces join smoothly the
    // normals agree too, and one vertex serves both faces. Positions must be bit-equal (as
    // stored, float metres), normals within 1e-4 per component: what is drawn is unchanged.
    const size_t nv = u.positions.size();
    std::vector<uint32_t> remap(nv);
    {
        struct KeyHash {
            size_t operator()(const std::array<uint32_t, 3>& k) const {
                uint64_t h = 1469598103934665603ull;
                for (uint32_t v : k) h = (h ^ v) * 1099511628211ull;
                return static_cast<size_t>(h ^ (h >> 29));
            }
        };
        std::unordered_map<std::array<uint32_t, 3>, uint32_t, KeyHash> first_at;
        first_at.reserve(nv);
        std::vector<uint32_t> next_same;  // chain of kept vertices at one position
        m.positions.reserve(nv);
        m.normals.reserve(nv);
        auto bits = [](float f) {
            if (f == 0.0f) f = 0.0f;  // -0 == +0
            uint32_t b;
            std::memcpy(&b, &f, sizeof b);
            return b;
        };
        for (size_t i = 0; i < nv; ++i) {
            const glm::vec3 p((u.positions[i] - centre) * to_m);
            const glm::vec3& n = u.normals[i];
            const std::array<uint32_t, 3> key{bits(p.x), bits(p.y), bits(p.z)};
            auto [it, inserted] = first_at.emplace(key, static_cast<uint32_t>(m.positions.size()));
            uint32_t found = UINT32_MAX;
            if (!inserted) {
                for (uint32_t k = it->second; k != UINT32_MAX; k = next_same[k]) {
                    const glm::vec3 d = glm::abs(m.normals[k] - n);
                    if (d.x <= 1e-4f && d.y <= 1e-4f && d.z <= 1e-4f) {
                        found = k;
                        break;
                    }
                }
            }
            if (found == UINT32_MAX) {
                found = static_cast<uint32_t>(m.positions.size());
                m.positions.push_back(p);
                m.normals.push_back(n);
                next_same.push_back(UINT32_MAX);
                if (!inserted) {  // chain it after the first vertex at this position
                    next_same[found] = next_same[it->second];
                    next_same[it->second] = found;
                }
            }
            remap[i] = found;
        }
    }
    for (const auto& [slot, idx] : u.slots) {
        if (idx.empty()) continue;
        Primitive pr;
        pr.first_index = static_cast<uint32_t>(m.indices.size());
        pr.material = slot >= 0 ? slot : part_material;
        for (size_t t = 0; t + 2 < idx.size(); t += 3) {
            const uint32_t a = remap[idx[t]], b = remap[idx[t + 1]], c = remap[idx[t + 2]];
            if (a == b || b == c || a == c) {
                ++degenerate;
                continue;
            }
            m.indices.insert(m.indices.end(), {a, b, c});
        }
        pr.index_count = static_cast<uint32_t>(m.indices.size()) - pr.first_index;
        if (pr.index_count == 0) continue;
        m.primitives.push_back(pr);
    }
    // Merge adjacent primitives that ended up with the same material.
    std::vector<Primitive> merged;
    for (const auto& p : m.primitives) {
        if (!merged.empty() && merged.back().material == p.material) {
            merged.back().index_count += p.index_count;
        } else {
            merged.push_back(p);
        }
    }
    m.primitives = std::move(merged);
    m.compute_bounds();
    return m;
}

/// Meshes `uniques[jobs]` with at most `threads` workers. Each worker meshes a private copy
/// and hands the result back when done. A worker still busy well past the deadline (BRepMesh
/// stuck in a loop that never checks the indicator) is abandoned: detached, its shape counted
/// as timed out, its result never read. Returns the number of abandoned workers.
size_t run_tessellation_pool(std::vector<UniqueShape>& uniques, const std::vector<size_t>& jobs,
                             unsigned threads, const XdeUnits& units, const ImportOptions& opt,
                             double def_rel, const std::function<void()>& on_done,
                             double& worker_seconds) {
    struct Control {
        std::mutex m;
        std::condition_variable cv;
    };
    struct Work {
        UniqueShape u;
        bool done = false;
        std::atomic<long> tid{0};  ///< the worker's kernel thread id (Linux), 0 = unknown
    };
    struct Running {
        size_t job;
        Clock::time_point start;
        std::shared_ptr<Work> work;
        std::thread thread;
    };
    auto ctl = std::make_shared<Control>();
    const auto grace = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(tessellation_timeout_seconds() + 5.0));
    std::vector<Running> running;
    std::vector<size_t> queue = jobs;  // grows by the retries
    size_t next = 0, abandoned = 0;
    threads = std::max(1u, threads);
    while (next < queue.size() || !running.empty()) {
        while (running.size() < threads && next < queue.size()) {
            const size_t j = queue[next++];
            auto w = std::make_shared<Work>();
            // A retry meshes a deep copy: the abandoned worker may still be writing into
            // the original's faces.
            w->u.shape = uniques[j].coarsen == 1.0
                             ? uniques[j].shape
                             : BRepBuilderAPI_Copy(uniques[j].shape, true, false).Shape();
            w->u.face_material = uniques[j].face_material;
            w->u.face_count = uniques[j].face_count;
            w->u.coarsen = uniques[j].coarsen;
            const bool in_parallel = opt.parallel;
            std::thread t([w, ctl, units, opt, def_rel, in_parallel] {
#ifdef __linux__
                w->tid = static_cast<long>(::syscall(SYS_gettid));
#endif
                tessellate(w->u, units, opt, def_rel, in_parallel);
                std::lock_guard<std::mutex> g(ctl->m);
                w->done = true;
                ctl->cv.notify_all();
            });
            running.push_back({j, Clock::now(), std::move(w), std::move(t)});
        }
        std::unique_lock<std::mutex> lk(ctl->m);
        ctl->cv.wait_for(lk, std::chrono::milliseconds(200), [&] {
            for (const auto& r : running)
                if (r.work->done) return true;
            return false;
        });
        for (size_t k = 0; k < running.size();) {
            Running& r = running[k];
            UniqueShape& u = uniques[r.job];
            if (r.work->done) {
                lk.unlock();
                r.thread.join();
                const double busy = std::chrono::duration<double>(Clock::now() - r.start).count();
                worker_seconds += busy;
                if (busy > 2.0)
                    spdlog::debug("meshing a part ({} faces) took {:.1f} s", r.work->u.face_count,
                                  busy);
                u.positions = std::move(r.work->u.positions);
                u.normals = std::move(r.work->u.normals);
                u.slots = std::move(r.work->u.slots);
                u.untriangulated_faces = r.work->u.untriangulated_faces;
                u.failed = r.work->u.failed;
                u.remeshed_watson = r.work->u.remeshed_watson;
                u.deviation = r.work->u.deviation;
                u.timed_out = u.timed_out || r.work->u.timed_out;
                u.failure = std::move(r.work->u.failure);
                lk.lock();
            } else if (Clock::now() - r.start > grace) {
                r.thread.detach();
#ifdef __linux__
                // It cannot be stopped: at least let everything else run first.
                if (const long tid = r.work->tid; tid > 0)
                    (void)::setpriority(PRIO_PROCESS, static_cast<id_t>(tid), 19);
#endif
                u.timed_out = true;
                u.untriangulated_faces = u.face_count;
                ++abandoned;
                spdlog::warn("tessellation of part '{}' ({} faces) did not stop; abandoned it",
                             u.name, u.face_count);
            } else {
                ++k;
                continue;
            }
            running.erase(running.begin() + static_cast<std::ptrdiff_t>(k));
            if (u.timed_out && u.untriangulated_faces > 0 && u.coarsen == 1.0) {
                // One retry, ten times coarser: the stuck loops seen so far are at fine
                // deflections (bug22869_Spring.igs meshes at 0.5 mm, not at 0.05 mm).
                u.coarsen = 10.0;
                queue.push_back(r.job);
                continue;
            }
            lk.unlock();
            on_done();
            lk.lock();
        }
    }
    return abandoned;
}

// ---------------------------------------------------------------------------------------
// The tree walk

struct PendingNode {
    int32_t parent;  ///< index into pending nodes, -1 = the root
    NodeKind kind;
    std::string name;
    std::string path;
    glm::dmat4 local;         ///< document units
    int32_t unique = -1;      ///< for parts: index into unique shapes
    int32_t part_material = -1;
};

struct WalkItem {
    TDF_Label label;  ///< a reference (component) or a free top-level label
    int32_t parent;
    std::string parent_path;
    std::optional<Quantity_ColorRGBA> inherited;
};

}  // namespace

namespace {
std::mutex& xcaf_application_mutex() {
    static std::mutex m;
    return m;
}
}  // namespace

XcafDocument::XcafDocument() {
    std::lock_guard<std::mutex> g(xcaf_application_mutex());
    XCAFApp_Application::GetApplication()->NewDocument("MDTV-XCAF", doc_);
}

XcafDocument::~XcafDocument() {
    if (doc_.IsNull()) return;
    std::lock_guard<std::mutex> g(xcaf_application_mutex());
    try {
        XCAFApp_Application::GetApplication()->Close(doc_);
    } catch (const Standard_Failure&) {
        // Closing an unsaved document does not fail; nothing to do if it does.
    }
}

OcctMessageCapture::OcctMessageCapture() : lock_(reader_mutex()) {
    const Handle(Message_Messenger)& msgr = Message::DefaultMessenger();
    for (Message_SequenceOfPrinters::Iterator it(msgr->Printers()); it.More(); it.Next())
        saved_.push_back(it.Value());
    msgr->ChangePrinters().Clear();
    printer_ = new CapturingPrinter();
    msgr->AddPrinter(printer_);
}

OcctMessageCapture::~OcctMessageCapture() {
    const Handle(Message_Messenger)& msgr = Message::DefaultMessenger();
    msgr->RemovePrinter(printer_);
    for (const auto& p : saved_) msgr->AddPrinter(p);
}

std::vector<OcctMessageCapture::Line> OcctMessageCapture::lines() const {
    const auto* p = static_cast<const CapturingPrinter*>(printer_.get());
    std::lock_guard<std::mutex> g(p->mutex);
    return p->lines;
}

std::string clean_name(std::string s) {
    std::string out;
    out.reserve(s.size());
    bool space = false;
    for (char c : s) {
        if (c == '\r' || c == '\n' || c == '\t' || c == ' ') {
            space = true;
            continue;
        }
        if (space && !out.empty()) out.push_back(' ');
        space = false;
        out.push_back(c);
    }
    return out;
}

unsigned import_threads(const ImportOptions& opt) {
    if (!opt.parallel) return 1;
    return opt.threads ? opt.threads : std::max(1u, std::thread::hardware_concurrency());
}

HealedShapes heal_transferred(ShapeHealingGuard& healing, const ImportOptions& opt,
                              ImportReport& report) {
    HealedShapes healed = healing.heal_deferred(import_threads(opt));
    if (healed.recorded > 0) {
        report.stage_seconds["heal"] = healed.seconds;
        report.counts["healed_shapes"] = static_cast<int64_t>(healed.changed);
        spdlog::debug("light healing: {} of {} shapes changed, {} groups on {} threads, {:.3f} s",
                      healed.changed, healed.recorded, healed.groups, healed.threads,
                      healed.seconds);
    }
    return healed;
}

void ReaderFinisher::start(std::function<void()> work) {
    thread_ = std::thread([work = std::move(work)] {
#ifdef __linux__
        // Below the meshing threads: it takes the CPU they leave.
        (void)::setpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)), 10);
#endif
        work();
    });
}

ImportReport ReaderFinisher::run_checks(const Handle(XSControl_WorkSession)& ws,
                                        const std::vector<OcctMessageCapture::Line>& messages) {
    ImportReport found;
    auto failed = [&](const char* what) {
        found.warn(fmt::format("reader_errors: the model check failed: {}", what));
        ++found.counts["reader_errors"];
    };
    try {
        // The check list holds the model: turned into lines here, freed with the reader.
        add_reader_checks(ws->ModelCheckList(), messages, found);
    } catch (const Standard_Failure& e) {
        failed(e.GetMessageString() ? e.GetMessageString() : "OpenCASCADE exception");
    } catch (const std::exception& e) {
        failed(e.what());
    } catch (...) {
        failed("unknown exception");
    }
    return found;
}

void ReaderFinisher::add_checks(ImportReport& report) {
    if (!found_.valid()) return;  // added already
    const ImportReport found = found_.get();
    // The reader's findings come first, as they happened first.
    for (const auto& [k, v] : found.counts) report.counts[k] += v;
    report.warnings.insert(report.warnings.begin(), found.warnings.begin(),
                           found.warnings.end());
}

ReaderFinisher::~ReaderFinisher() {
    if (thread_.joinable()) thread_.join();
}

void add_reader_checks(const Interface_CheckIterator& checks,
                       const std::vector<OcctMessageCapture::Line>& messages,
                       ImportReport& report, size_t max_lines) {
    std::map<std::string, size_t> shown;
    auto add = [&](bool fail, const std::string& text, const std::string& where) {
        std::string lower = text;
        std::transform(lower.begin(), lower.end(), lower.begin(),
                       [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
        std::string kind = fail ? "reader_errors" : "reader_warnings";
        if (lower.find("unresolved") != std::string::npos) kind = "unresolved_references";
        else if (lower.find("syntax") != std::string::npos) kind = "syntax_errors";
        ++report.counts[kind];
        if (shown[kind]++ < max_lines)
            report.warn(fmt::format("{}: {}{}", kind, text, where));
    };
    Interface_CheckIterator it = checks;
    for (it.Start(); it.More(); it.Next()) {
        const Handle(Interface_Check)& ch = it.Value();
        if (ch.IsNull()) continue;
        const std::string where = it.Number() > 0 ? fmt::format(" (entity {})", it.Number()) : "";
        for (int i = 1; i <= ch->NbFails(); ++i) add(true, clean_name(ch->CFail(i)), where);
        for (int i = 1; i <= ch->NbWarnings(); ++i) add(false, clean_name(ch->CWarning(i)), where);
    }
    for (const auto& m : messages) {
        if (m.text.empty()) continue;
        add(m.gravity >= Message_Fail, m.text, "");
    }
    for (const auto& [kind, n] : shown)
        if (n > max_lines)
            report.warn(fmt::format("{}: ... {} more", kind, n - max_lines));
}

double unit_name_to_metre(std::string name) {
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return static_cast<char>(std::toupper(c)); });
    static const std::pair<const char*, double> table[] = {
        {"MILLIMETRE", 1e-3}, {"MILLIMETER", 1e-3}, {"MM", 1e-3},   {"CENTIMETRE", 1e-2},
        {"CENTIMETER", 1e-2}, {"CM", 1e-2},         {"METRE", 1.0}, {"METER", 1.0},
        {"M", 1.0},           {"KILOMETRE", 1e3},   {"KM", 1e3},    {"MICROMETRE", 1e-6},
        {"MICRON", 1e-6},     {"UM", 1e-6},         {"INCH", 0.0254}, {"IN", 0.0254},
        {"FOOT", 0.3048},     {"FT", 0.3048},       {"MILE", 1609.344}, {"MI", 1609.344},
        {"MIL", 2.54e-5},     {"UIN", 2.54e-8},     {"DECIMETRE", 0.1}, {"NANOMETRE", 1e-9}};
    for (const auto& [n, v] : table)
        if (name == n) return v;
    return 0.0;
}

Scene build_scene_from_xde(const Handle(TDocStd_Document)& doc, const XdeUnits& units,
                           const std::string& file, const ImportOptions& opt,
                           ImportReport& report, const HealedShapes* healed) {
    const Handle(XCAFDoc_ShapeTool) st = XCAFDoc_DocumentTool::ShapeTool(doc->Main());
    const Handle(XCAFDoc_ColorTool) ct = XCAFDoc_DocumentTool::ColorTool(doc->Main());
    const Handle(XCAFDoc_VisMaterialTool) vt = XCAFDoc_DocumentTool::VisMaterialTool(doc->Main());
    const double to_m = units.doc_unit_to_metre;

    const auto t_walk = Clock::now();
    SceneBuilder builder("root");
    std::map<std::string, int64_t> notes;

    TDF_LabelSequence free_labels;
    st->GetFreeShapes(free_labels);
    if (free_labels.IsEmpty()) throw NoGeometryError(file, "no geometry: the file holds no shape");

    std::vector<PendingNode> nodes;
    std::vector<UniqueShape> uniques;
    std::unordered_map<const void*, int32_t> unique_of;  // TShape (+orientation) -> unique

    std::vector<WalkItem> stack;
    for (int i = free_labels.Length(); i >= 1; --i)
        stack.push_back({free_labels.Value(i), -1, {}, std::nullopt});

    while (!stack.empty()) {
        WalkItem item = std::move(stack.back());
        stack.pop_back();
        TDF_Label ref, def;
        glm::dmat4 local(1.0);
        if (XCAFDoc_ShapeTool::IsReference(item.label)) {
            ref = item.label;
            if (!XCAFDoc_ShapeTool::GetReferredShape(ref, def)) continue;
            local = to_dmat4(XCAFDoc_ShapeTool::GetLocation(ref).Transformation());
        } else {
            def = item.label;
        }
        if ((!ref.IsNull() && !ct->IsVisible(ref)) || !ct->IsVisible(def)) {
            ++notes["invisible_items"];
            continue;
        }
        const std::string entry = label_entry(ref.IsNull() ? def : ref);
        const std::string path =
            item.parent_path.empty() ? entry : item.parent_path + "/" + entry;
        std::string name = label_name(ref);
        // CAD systems that leave occurrences unnamed write the NAUO entity's own id
        // ("NAUO12"): the product name says more.
        if (name.size() > 4 && name.compare(0, 4, "NAUO") == 0 &&
            std::all_of(name.begin() + 4, name.end(), [](char c) { return c >= '0' && c <= '9'; }))
            name.clear();
        if (name.empty()) name = label_name(def);

        std::optional<Quantity_ColorRGBA> color = label_color(ct, vt, ref);
        if (!color) color = label_color(ct, vt, def);
        if (!color) color = item.inherited;

        if (XCAFDoc_ShapeTool::IsAssembly(def)) {
            TDF_LabelSequence comps;
            XCAFDoc_ShapeTool::GetComponents(def, comps, false);
            if (comps.IsEmpty()) {
                ++notes["empty_assemblies"];
                continue;
            }
            PendingNode n;
            n.parent = item.parent;
            n.kind = NodeKind::Group;
            n.name = name.empty() ? "assembly " + label_entry(def) : name;
            n.path = path;
            n.local = local;
            nodes.push_back(std::move(n));
            const auto self = static_cast<int32_t>(nodes.size() - 1);
            for (int i = comps.Length(); i >= 1; --i)
                stack.push_back({comps.Value(i), self, path, color});
            continue;
        }

        // A part (simple shape).
        const TopoDS_Shape shape = XCAFDoc_ShapeTool::GetShape(def);
        PendingNode n;
        n.parent = item.parent;
        n.kind = NodeKind::Geometry;
        n.name = name.empty() ? "part " + label_entry(def) : name;
        n.path = path;
        if (shape.IsNull()) {
            n.kind = NodeKind::Transform;
            n.local = local;
            ++notes["parts_without_shape"];  // nothing to tessellate, nothing lost
            nodes.push_back(std::move(n));
            continue;
        }
        n.local = local * to_dmat4(shape.Location().Transformation());
        n.part_material = static_cast<int32_t>(builder.add_material(to_material(color)));
        // Key: the TShape and orientation (two key bits in the pointer are free).
        const void* key = reinterpret_cast<const void*>(
            reinterpret_cast<uintptr_t>(shape.TShape().get()) |
            (shape.Orientation() == TopAbs_REVERSED ? 1u : 0u));
        auto it = unique_of.find(key);
        if (it == unique_of.end()) {
            UniqueShape u;
            u.shape = shape.Located(TopLoc_Location());
            if (healed) u.shape = healed->apply(u.shape);
            u.definition = def;
            u.name = n.name;
            it = unique_of.emplace(key, static_cast<int32_t>(uniques.size())).first;
            uniques.push_back(std::move(u));
        }
        n.unique = it->second;
        nodes.push_back(std::move(n));
    }

    // Sub-shape colors of each unique part, resolved per face on this thread (the document
    // and the material table are not touched by the workers).
    std::unordered_map<const void*, int32_t> face_owner;
    for (size_t ui = 0; ui < uniques.size(); ++ui) {
        UniqueShape& u = uniques[ui];
        std::unordered_map<const void*, int32_t> face_color;  // face TShape -> material
        TDF_LabelSequence subs;
        XCAFDoc_ShapeTool::GetSubShapes(u.definition, subs);
        // Shells and solids first, faces last: a face's own color wins.
        for (int pass = 0; pass < 2; ++pass) {
            for (int i = 1; i <= subs.Length(); ++i) {
                const TopoDS_Shape sub = XCAFDoc_ShapeTool::GetShape(subs.Value(i));
                if (sub.IsNull()) continue;
                const bool is_face = sub.ShapeType() == TopAbs_FACE;
                if ((pass == 1) != is_face) continue;
                if (!ct->IsVisible(subs.Value(i))) continue;
                const auto c = label_color(ct, vt, subs.Value(i));
                if (!c) continue;
                const auto mat = static_cast<int32_t>(builder.add_material(to_material(c)));
                for (TopExp_Explorer ex(sub, TopAbs_FACE); ex.More(); ex.Next()) {
                    if (!healed) {
                        face_color[ex.Current().TShape().get()] = mat;
                        continue;
                    }
                    healed->for_each_face(ex.Current(), [&](const TopoDS_Shape& f) {
                        face_color[f.TShape().get()] = mat;
                    });
                }
            }
        }
        for (TopExp_Explorer ex(u.shape, TopAbs_FACE); ex.More(); ex.Next()) {
            const void* f = ex.Current().TShape().get();
            auto fc = face_color.find(f);
            u.face_material.push_back(fc == face_color.end() ? -1 : fc->second);
            auto [owner, inserted] = face_owner.emplace(f, static_cast<int32_t>(ui));
            if (!inserted && owner->second != static_cast<int32_t>(ui)) {
                u.serial = true;
                uniques[static_cast<size_t>(owner->second)].serial = true;
            }
        }
        u.face_count = u.face_material.size();
    }

    report.stage_seconds["xcaf"] = std::chrono::duration<double>(Clock::now() - t_walk).count();

    // Tessellate unique shapes: faces shared between two unique shapes would race, so
    // those are meshed one at a time first; the rest in a pool, largest first.
    const auto t0 = Clock::now();
    const double def_rel = opt.linear_deflection > 0.0 ? opt.linear_deflection : 0.001;
    ImportOptions eff = opt;
    eff.progress = nullptr;  // workers never call back: progress is reported from here
    if (opt.linear_deflection <= 0.0) eff.relative = true;
    std::vector<size_t> serial, order;
    for (size_t i = 0; i < uniques.size(); ++i) (uniques[i].serial ? serial : order).push_back(i);
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
        return uniques[a].face_count > uniques[b].face_count;
    });
    if (!eff.relative && opt.linear_deflection > 0.0 && !uniques.empty()) {
        // An absolute deflection far finer than the relative default costs triangles and
        // time in proportion: a chord of length h on radius R strays h^2 / 8R, so triangles
        // per area grow as 1 / deflection. Estimated before meshing, over the part sizes,
        // so the user can stop a run that would take minutes.
        const double abs_doc = opt.linear_deflection * units.model_unit_in_doc_units;
        // Face-weighted median of the per-part ratio: robust to a few parts whose boxes are
        // loose (B-spline poles, stray construction geometry).
        std::vector<std::pair<double, double>> ratio_faces;
        double faces = 0.0;
        for (const UniqueShape& u : uniques) {
            Bnd_Box box;
            BRepBndLib::Add(u.shape, box, false);
            if (box.IsVoid() || box.IsOpen()) continue;
            const double diag = std::sqrt(box.SquareExtent());
            if (!(diag > 0.0) || !std::isfinite(diag)) continue;
            ratio_faces.emplace_back(0.001 * diag / abs_doc, double(std::max<size_t>(u.face_count, 1)));
            faces += ratio_faces.back().second;
        }
        std::sort(ratio_faces.begin(), ratio_faces.end());
        double median = 1.0, acc = 0.0;
        for (const auto& [r, f] : ratio_faces) {
            acc += f;
            if (acc >= 0.5 * faces) {
                median = r;
                break;
            }
        }
        // A finer angular deflection than the default 20 deg adds about in proportion
        // (segments per arc grow as 1 / angle).
        const double factor =
            std::max(median, 1.0) * std::max(1.0, 20.0 / opt.angular_deflection_deg);
        report.counts["absolute_deflection_triangle_factor"] = std::llround(factor);
        if (factor >= 4.0)
            spdlog::warn("absolute --deflection {:g} (file units) is about {:.0f}x finer than the "
                         "relative default (0.001 of each part's size, 20 deg) on this model: expect "
                         "roughly {:.0f}x the triangles and meshing time; --relative "
                         "--deflection F gives a size-relative value",
                         opt.linear_deflection, factor, factor);
    }
    const unsigned threads = import_threads(opt);
    size_t done = 0;
    auto on_done = [&] {
        ++done;
        if (opt.progress) opt.progress("tessellate", double(done) / double(uniques.size()));
    };
    double worker_seconds = 0.0;
    const size_t abandoned =
        run_tessellation_pool(uniques, serial, 1, units, eff, def_rel, on_done, worker_seconds) +
        run_tessellation_pool(uniques, order, threads, units, eff, def_rel, on_done,
                              worker_seconds);
    report.stage_seconds["mesh_worker_sum"] = worker_seconds;

    // Exact B-rep bounds of the visible faces (on request), after meshing (nothing writes to
    // the shapes then): BRepBndLib::AddOptimal per unique shape in its own frame, reused for
    // every instance placed by a pure translation; rotated instances get their own box.
    if (opt.compute_brep_bounds) {
        const auto tbb = Clock::now();
        std::vector<glm::dmat4> world(nodes.size());
        std::vector<std::optional<Aabb>> part_box(uniques.size());
        auto box_of = [](const TopoDS_Shape& sh) {
            Aabb b;
            Bnd_Box box;  // faces only: wires and points are not drawn
            for (TopExp_Explorer ex(sh, TopAbs_FACE); ex.More(); ex.Next())
                BRepBndLib::AddOptimal(ex.Current(), box, false, false);
            if (!box.IsVoid()) {
                double x0, y0, z0, x1, y1, z1;
                box.Get(x0, y0, z0, x1, y1, z1);
                b.extend(glm::dvec3(x0, y0, z0));
                b.extend(glm::dvec3(x1, y1, z1));
            }
            return b;
        };
        for (size_t i = 0; i < nodes.size(); ++i) {
            const PendingNode& n = nodes[i];
            world[i] = n.parent < 0 ? n.local : world[static_cast<size_t>(n.parent)] * n.local;
            if (n.kind != NodeKind::Geometry || n.unique < 0) continue;
            const auto ui = static_cast<size_t>(n.unique);
            if (abandoned > 0 && uniques[ui].timed_out) continue;  // a worker may still write
            const glm::dmat4& w = world[i];
            const bool translation_only = glm::dmat3(w) == glm::dmat3(1.0);
            try {
                if (translation_only) {
                    if (!part_box[ui]) part_box[ui] = box_of(uniques[ui].shape);
                    if (part_box[ui]->empty()) continue;
                    const glm::dvec3 t(w[3]);
                    report.brep_bounds.extend((part_box[ui]->min + t) * to_m);
                    report.brep_bounds.extend((part_box[ui]->max + t) * to_m);
                } else {
                    gp_Trsf trsf;
                    trsf.SetValues(w[0][0], w[1][0], w[2][0], w[3][0], w[0][1], w[1][1], w[2][1],
                                   w[3][1], w[0][2], w[1][2], w[2][2], w[3][2]);
                    const Aabb b = box_of(uniques[ui].shape.Moved(TopLoc_Location(trsf)));
                    if (b.empty()) continue;
                    report.brep_bounds.extend(b.min * to_m);
                    report.brep_bounds.extend(b.max * to_m);
                }
            } catch (const Standard_Failure& e) {
                report.warn(fmt::format("B-rep bounds of a part: {}",
                                        e.GetMessageString() ? e.GetMessageString() : "failed"));
            }
        }
        report.stage_seconds["brep_bounds"] =
            std::chrono::duration<double>(Clock::now() - tbb).count();
    }
    if (abandoned > 0) notes["tessellation_abandoned"] = static_cast<int64_t>(abandoned);
    report.tessellate_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    report.stage_seconds["mesh"] = report.tessellate_seconds;

    // Meshes: one per unique shape (plus per-color variants where face colors forbid an
    // override), created lazily at the first instance.
    const auto tb = Clock::now();
    struct MeshRef {
        int32_t mesh = -1;
        glm::dvec3 centre{0.0};
    };
    std::map<std::pair<int32_t, int32_t>, MeshRef> variant;  // (unique, part material)
    std::vector<MeshRef> first(uniques.size());
    std::vector<int32_t> first_material(uniques.size(), -1);
    int64_t faces_total = 0, faces_untriangulated = 0, degenerate = 0;
    double deviation_sum_sq = 0.0;
    for (const auto& u : uniques) {
        faces_total += static_cast<int64_t>(u.face_count);
        faces_untriangulated += static_cast<int64_t>(u.untriangulated_faces);
        if (u.remeshed_watson) ++report.counts["watson_remeshes"];
        report.deviation_max = std::max(report.deviation_max, u.deviation.max * to_m);
        deviation_sum_sq += u.deviation.sum_sq * to_m * to_m;
        report.deviation_samples += u.deviation.samples;
        if (u.failed)
            report.warn(fmt::format("tessellation failed for part '{}': {}", u.name, u.failure));
        if (u.timed_out) {
            ++report.counts["tessellation_timeouts"];
            report.warn(fmt::format("tessellation of part '{}' stopped after {:.0f} s; {}", u.name,
                                    tessellation_timeout_seconds(),
                                    u.untriangulated_faces == 0
                                        ? fmt::format("meshed {}x coarser instead", u.coarsen)
                                        : fmt::format("{} of its {} faces untriangulated",
                                                      u.untriangulated_faces, u.face_count)));
        }
    }
    std::vector<int32_t> built(nodes.size(), -1);
    for (size_t i = 0; i < nodes.size(); ++i) {
        PendingNode& n = nodes[i];
        const uint32_t parent = n.parent < 0 ? 0u : static_cast<uint32_t>(built[n.parent]);
        if (n.kind != NodeKind::Geometry) {
            built[i] = static_cast<int32_t>(
                builder.add_node(parent, n.kind, n.name, to_metres(n.local, to_m), -1, n.path));
            continue;
        }
        const auto ui = static_cast<size_t>(n.unique);
        const UniqueShape& u = uniques[ui];
        bool has_triangles = false;
        bool has_part_slot = false;
        bool only_part_slot = true;
        for (const auto& [slot, idx] : u.slots) {
            if (idx.empty()) continue;
            has_triangles = true;
            if (slot < 0) has_part_slot = true; else only_part_slot = false;
        }
        if (!has_triangles) {
            // A part of wires or points only has nothing to tessellate: counted apart, so
            // that "untriangulated" means surface geometry lost.
            ++notes[u.face_count == 0 ? "parts_without_faces" : "untriangulated_parts"];
            built[i] = static_cast<int32_t>(builder.add_node(
                parent, NodeKind::Transform, n.name, to_metres(n.local, to_m), -1, n.path));
            continue;
        }
        MeshRef ref;
        int32_t override_material = -1;
        if (first[ui].mesh < 0) {
            Mesh m = make_mesh(u, n.part_material, to_m, first[ui].centre, degenerate);
            m.name = n.name;
            first[ui].mesh = static_cast<int32_t>(builder.add_mesh(std::move(m)));
            first_material[ui] = n.part_material;
            ref = first[ui];
        } else if (!has_part_slot || first_material[ui] == n.part_material) {
            ref = first[ui];
        } else if (only_part_slot) {
            ref = first[ui];
            override_material = n.part_material;
        } else {
            auto& v = variant[{n.unique, n.part_material}];
            if (v.mesh < 0) {
                Mesh m = make_mesh(u, n.part_material, to_m, v.centre, degenerate);
                m.name = n.name;
                v.mesh = static_cast<int32_t>(builder.add_mesh(std::move(m)));
            }
            ref = v;
        }
        const glm::dmat4 local =
            to_metres(n.local, to_m) * glm::translate(glm::dmat4(1.0), ref.centre * to_m);
        const uint32_t id =
            builder.add_node(parent, NodeKind::Geometry, n.name, local, ref.mesh, n.path);
        if (override_material >= 0) builder.set_material_override(id, override_material);
        built[i] = static_cast<int32_t>(id);
    }
    if (report.deviation_samples > 0)
        report.deviation_rms = std::sqrt(deviation_sum_sq / double(report.deviation_samples));
    if (degenerate > 0) notes["degenerate_triangles"] = degenerate;
    if (faces_untriangulated > 0) {
        notes["untriangulated_faces"] = faces_untriangulated;
        report.warn(fmt::format("{} of {} faces gave no triangles (left out of the meshes){}",
                                faces_untriangulated, faces_total,
                                healed && healed->recorded > 0
                                    ? "; --shape-healing 1 (full healing) may recover some"
                                    : ""));
    }
    report.counts["faces"] = faces_total;
    report.counts["triangulated_faces"] = faces_total - faces_untriangulated;
    report.counts["unique_shapes"] = static_cast<int64_t>(uniques.size());
    for (const auto& [k, v] : notes) builder.notes()[k] = v;

    if (builder.meshes().empty())
        throw NoGeometryError(file, uniques.empty()
                                   ? "no geometry: the file holds no part shape"
                                   : fmt::format("no geometry: none of its {} shape(s) could "
                                                 "be tessellated",
                                                 uniques.size()));
    Scene s = builder.build(file);
    report.build_seconds = std::chrono::duration<double>(Clock::now() - tb).count();
    report.stage_seconds["scene"] = report.build_seconds;
    return s;
}

}  // namespace cad2sg::detail
