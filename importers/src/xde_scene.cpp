// Stage 5 of a STEP or IGES import, build the scene: XCAF document -> Scene.
//
// Mapping rules (the contract the STEP and IGES importers share):
// * Structure: the root group holds every top-level free shape. An assembly becomes a Group
//   node; each component (XCAF reference label) becomes one node: a Group if it refers to an
//   assembly, a Geometry node if it refers to a part. The tree is walked with an explicit
//   stack (no recursion: deep files cannot overflow the C++ stack).
// * Names: the instance (reference label) name, else the product (referred label) name, else
//   "<kind> <label entry>". OpenCASCADE's generated "=>[0:1:1:2]" names are never used; raw
//   CR/LF from wrapped STEP strings are cleaned. source_path = the node's own label entry (the
//   path from the root is the entries of its ancestors and its own, joined with '/').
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
#include "xde_scene.h"

#include <fmt/format.h>

#include <BRepBndLib.hxx>
#include <Bnd_Box.hxx>
#include <Standard_Failure.hxx>
#include <TopExp_Explorer.hxx>
#include <TopoDS_Shape.hxx>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <glm/gtc/matrix_transform.hpp>
#include <gp_Trsf.hxx>
#include <map>
#include <optional>
#include <unordered_map>

#include "brep_tessellate.h"
#include "xde_parts.h"

namespace cad2sg::detail {
namespace {

using Clock = std::chrono::steady_clock;

/// A document-unit transform expressed in metres: same linear part, translation scaled.
glm::dmat4 to_metres(glm::dmat4 m, double s) {
    m[3] = glm::dvec4(glm::dvec3(m[3]) * s, 1.0);
    return m;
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

/// Exact B-rep bounds of the visible faces, after meshing (nothing writes to the shapes
/// then): BRepBndLib::AddOptimal per unique shape in its own frame, reused for every instance
/// placed by a pure translation; rotated instances get their own box. Shapes of abandoned
/// workers are skipped (a worker may still write). In metres, into report.brep_bounds.
void add_brep_bounds(const XdeParts& parts, size_t abandoned, double to_m, ImportReport& report) {
    const auto tbb = Clock::now();
    std::vector<glm::dmat4> world(parts.nodes.size());
    std::vector<std::optional<Aabb>> part_box(parts.uniques.size());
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
    for (size_t i = 0; i < parts.nodes.size(); ++i) {
        const PendingNode& n = parts.nodes[i];
        world[i] = n.parent < 0 ? n.local : world[static_cast<size_t>(n.parent)] * n.local;
        if (n.kind != NodeKind::Geometry || n.unique < 0) continue;
        const auto ui = static_cast<size_t>(n.unique);
        if (abandoned > 0 && parts.uniques[ui].timed_out) continue;  // a worker may still write
        const glm::dmat4& w = world[i];
        const bool translation_only = glm::dmat3(w) == glm::dmat3(1.0);
        try {
            if (translation_only) {
                if (!part_box[ui]) part_box[ui] = box_of(parts.uniques[ui].shape);
                if (part_box[ui]->empty()) continue;
                const glm::dvec3 t(w[3]);
                report.brep_bounds.extend((part_box[ui]->min + t) * to_m);
                report.brep_bounds.extend((part_box[ui]->max + t) * to_m);
            } else {
                gp_Trsf trsf;
                trsf.SetValues(w[0][0], w[1][0], w[2][0], w[3][0], w[0][1], w[1][1], w[2][1],
                               w[3][1], w[0][2], w[1][2], w[2][2], w[3][2]);
                const Aabb b = box_of(parts.uniques[ui].shape.Moved(TopLoc_Location(trsf)));
                if (b.empty()) continue;
                report.brep_bounds.extend(b.min * to_m);
                report.brep_bounds.extend(b.max * to_m);
            }
        } catch (const Standard_Failure& e) {
            report.warn(fmt::format("B-rep bounds of a part: {}",
                                    e.GetMessageString() ? e.GetMessageString() : "failed"));
        }
    }
    report.stage_seconds["brep_bounds"] = std::chrono::duration<double>(Clock::now() - tbb).count();
}

/// The Scene of the walk's nodes and the tessellated unique shapes: meshes created lazily at
/// the first instance (plus per-color variants where face colors forbid an override), face
/// and triangle counts, tessellation warnings.
Scene assemble_scene(XdeParts& parts, SceneBuilder& builder, double to_m, const std::string& file,
                     const HealedShapes* healed, ImportReport& report) {
    // Meshes: one per unique shape (plus per-color variants where face colors forbid an
    // override), created lazily at the first instance.
    const auto tb = Clock::now();
    struct MeshRef {
        int32_t mesh = -1;
        glm::dvec3 centre{0.0};
    };
    std::map<std::pair<int32_t, int32_t>, MeshRef> variant;  // (unique, part material)
    std::vector<MeshRef> first(parts.uniques.size());
    std::vector<int32_t> first_material(parts.uniques.size(), -1);
    int64_t faces_total = 0, faces_untriangulated = 0, degenerate = 0;
    double deviation_sum_sq = 0.0;
    for (const auto& u : parts.uniques) {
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
    std::vector<int32_t> built(parts.nodes.size(), -1);
    for (size_t i = 0; i < parts.nodes.size(); ++i) {
        PendingNode& n = parts.nodes[i];
        const uint32_t parent = n.parent < 0 ? 0u : static_cast<uint32_t>(built[n.parent]);
        if (n.kind != NodeKind::Geometry) {
            built[i] = static_cast<int32_t>(
                builder.add_node(parent, n.kind, n.name, to_metres(n.local, to_m), -1, n.path));
            continue;
        }
        const auto ui = static_cast<size_t>(n.unique);
        const UniqueShape& u = parts.uniques[ui];
        bool has_triangles = false;
        bool has_part_slot = false;
        bool only_part_slot = true;
        for (const auto& [slot, idx] : u.slots) {
            if (idx.empty()) continue;
            has_triangles = true;
            if (slot < 0)
                has_part_slot = true;
            else
                only_part_slot = false;
        }
        if (!has_triangles) {
            // A part of wires or points only has nothing to tessellate: counted apart, so
            // that "untriangulated" means surface geometry lost.
            ++parts.notes[u.face_count == 0 ? "parts_without_faces" : "untriangulated_parts"];
            built[i] = static_cast<int32_t>(builder.add_node(parent, NodeKind::Transform, n.name,
                                                             to_metres(n.local, to_m), -1, n.path));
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
    if (degenerate > 0) parts.notes["degenerate_triangles"] = degenerate;
    if (faces_untriangulated > 0) {
        parts.notes["untriangulated_faces"] = faces_untriangulated;
        report.warn(fmt::format("{} of {} faces gave no triangles (left out of the meshes){}",
                                faces_untriangulated, faces_total,
                                healed && healed->recorded > 0
                                    ? "; --shape-healing 1 (full healing) may recover some"
                                    : ""));
    }
    report.counts["faces"] = faces_total;
    report.counts["triangulated_faces"] = faces_total - faces_untriangulated;
    report.counts["unique_shapes"] = static_cast<int64_t>(parts.uniques.size());
    for (const auto& [k, v] : parts.notes) builder.notes()[k] = v;

    if (builder.meshes().empty())
        throw NoGeometryError(file, parts.uniques.empty()
                                        ? "no geometry: the file holds no part shape"
                                        : fmt::format("no geometry: none of its {} shape(s) could "
                                                      "be tessellated",
                                                      parts.uniques.size()));
    Scene s = builder.build(file);
    report.build_seconds = std::chrono::duration<double>(Clock::now() - tb).count();
    report.stage_seconds["scene"] = report.build_seconds;
    return s;
}

}  // namespace

Scene build_scene_from_xde(const Handle(TDocStd_Document) & doc, const XdeUnits& units,
                           const std::string& file, const ImportOptions& opt, ImportReport& report,
                           const HealedShapes* healed) {
    const double to_m = units.doc_unit_to_metre;
    const auto t_walk = Clock::now();
    SceneBuilder builder("root");
    XdeParts parts = collect_xde_parts(doc, file, healed, builder);
    report.stage_seconds["xcaf"] = std::chrono::duration<double>(Clock::now() - t_walk).count();

    const auto t0 = Clock::now();
    const size_t abandoned = tessellate_unique_shapes(parts.uniques, units, opt, report);
    if (opt.compute_brep_bounds) add_brep_bounds(parts, abandoned, to_m, report);
    if (abandoned > 0) parts.notes["tessellation_abandoned"] = static_cast<int64_t>(abandoned);
    report.tessellate_seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    report.stage_seconds["mesh"] = report.tessellate_seconds;
    return assemble_scene(parts, builder, to_m, file, healed, report);
}

}  // namespace cad2sg::detail
