// Stage 5a: the XDE walk (see xde_parts.h; mapping rules in xde_scene.cpp).
#include "xde_parts.h"

#include <Quantity_ColorRGBA.hxx>
#include <TCollection_AsciiString.hxx>
#include <TDF_Label.hxx>
#include <TDF_LabelSequence.hxx>
#include <TDF_Tool.hxx>
#include <TDataStd_Name.hxx>
#include <TopExp_Explorer.hxx>
#include <TopoDS_Shape.hxx>
#include <XCAFDoc_ColorTool.hxx>
#include <XCAFDoc_DocumentTool.hxx>
#include <XCAFDoc_ShapeTool.hxx>
#include <XCAFDoc_VisMaterial.hxx>
#include <XCAFDoc_VisMaterialTool.hxx>
#include <algorithm>
#include <cmath>
#include <gp_Trsf.hxx>
#include <optional>
#include <unordered_map>

#include "occt_session.h"

namespace cad2sg::detail {
namespace {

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

std::optional<Quantity_ColorRGBA> label_color(const Handle(XCAFDoc_ColorTool) & ct,
                                              const Handle(XCAFDoc_VisMaterialTool) & vt,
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
    m.name =
        fmt::format("color_{:02x}{:02x}{:02x}", int(std::lround(m.base_color.r * 255)),
                    int(std::lround(m.base_color.g * 255)), int(std::lround(m.base_color.b * 255)));
    if (m.opacity < 1.0f) m.name += fmt::format("_a{:02x}", int(std::lround(m.opacity * 255)));
    return m;
}

struct WalkItem {
    TDF_Label label;  ///< a reference (component) or a free top-level label
    int32_t parent;
    std::optional<Quantity_ColorRGBA> inherited;
};

/// The assembly tree: nodes, unique shapes and the part materials, in pre-order.
void walk_labels(const TDF_LabelSequence& free_labels, const Handle(XCAFDoc_ColorTool) & ct,
                 const Handle(XCAFDoc_VisMaterialTool) & vt, const HealedShapes* healed,
                 SceneBuilder& builder, XdeParts& parts) {
    std::vector<PendingNode>& nodes = parts.nodes;
    std::vector<UniqueShape>& uniques = parts.uniques;
    std::map<std::string, int64_t>& notes = parts.notes;
    std::unordered_map<const void*, int32_t> unique_of;  // TShape (+orientation) -> unique

    std::vector<WalkItem> stack;
    for (int i = free_labels.Length(); i >= 1; --i)
        stack.push_back({free_labels.Value(i), -1, std::nullopt});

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
        // The node's own entry: the whole path from the root on every node would make the
        // output grow with the square of the assembly depth (issue 17).
        const std::string& path = entry;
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
                stack.push_back({comps.Value(i), self, color});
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
        const void* key =
            reinterpret_cast<const void*>(reinterpret_cast<uintptr_t>(shape.TShape().get()) |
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
}

/// Sub-shape colors of each unique part, resolved per face on this thread (the document
/// and the material table are not touched by the workers); marks the shapes that share
/// faces (`serial`).
void resolve_face_colors(const Handle(XCAFDoc_ColorTool) & ct,
                         const Handle(XCAFDoc_VisMaterialTool) & vt, const HealedShapes* healed,
                         SceneBuilder& builder, std::vector<UniqueShape>& uniques) {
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
}

}  // namespace

XdeParts collect_xde_parts(const Handle(TDocStd_Document) & doc, const std::string& file,
                           const HealedShapes* healed, SceneBuilder& builder) {
    const Handle(XCAFDoc_ShapeTool) st = XCAFDoc_DocumentTool::ShapeTool(doc->Main());
    const Handle(XCAFDoc_ColorTool) ct = XCAFDoc_DocumentTool::ColorTool(doc->Main());
    const Handle(XCAFDoc_VisMaterialTool) vt = XCAFDoc_DocumentTool::VisMaterialTool(doc->Main());
    TDF_LabelSequence free_labels;
    st->GetFreeShapes(free_labels);
    if (free_labels.IsEmpty()) throw NoGeometryError(file, "no geometry: the file holds no shape");
    XdeParts parts;
    walk_labels(free_labels, ct, vt, healed, builder, parts);
    resolve_face_colors(ct, vt, healed, builder, parts.uniques);
    return parts;
}

}  // namespace cad2sg::detail
