// Design -> XCAF document -> STEP AP214 (STEPCAFControl_Writer), and the independent
// read-back used by the tests (STEPCAFControl_Reader). OpenCASCADE stays inside this file.
#include <APIHeaderSection_MakeHeader.hxx>
#include <BRepBndLib.hxx>
#include <BRepBuilderAPI_MakeFace.hxx>
#include <BRepBuilderAPI_MakePolygon.hxx>
#include <BRepBuilderAPI_Transform.hxx>
#include <BRepMesh_IncrementalMesh.hxx>
#include <BRepPrimAPI_MakeBox.hxx>
#include <BRepPrimAPI_MakeCone.hxx>
#include <BRepPrimAPI_MakeCylinder.hxx>
#include <BRepPrimAPI_MakePrism.hxx>
#include <BRepPrimAPI_MakeRevol.hxx>
#include <BRepPrimAPI_MakeSphere.hxx>
#include <BRepPrimAPI_MakeTorus.hxx>
#include <BRep_Builder.hxx>
#include <BRep_Tool.hxx>
#include <Bnd_Box.hxx>
#include <IFSelect_ReturnStatus.hxx>
#include <Interface_HArray1OfHAsciiString.hxx>
#include <Interface_Static.hxx>
#include <Message.hxx>
#include <Message_Messenger.hxx>
#include <Message_Printer.hxx>
#include <Message_ProgressIndicator.hxx>
#include <Message_ProgressScope.hxx>
#include <Quantity_Color.hxx>
#include <STEPCAFControl_Reader.hxx>
#include <STEPCAFControl_Writer.hxx>
#include <STEPControl_Writer.hxx>
#include <Standard_Failure.hxx>
#include <StepData_StepModel.hxx>
#include <TCollection_ExtendedString.hxx>
#include <TCollection_HAsciiString.hxx>
#include <TDF_Label.hxx>
#include <TDF_LabelSequence.hxx>
#include <TDF_Tool.hxx>
#include <TDataStd_Name.hxx>
#include <TDocStd_Document.hxx>
#include <TopExp_Explorer.hxx>
#include <TopLoc_Location.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Compound.hxx>
#include <TopoDS_Face.hxx>
#include <XCAFApp_Application.hxx>
#include <XCAFDoc_ColorTool.hxx>
#include <XCAFDoc_DocumentTool.hxx>
#include <XCAFDoc_ShapeTool.hxx>
#include <gp_Ax1.hxx>
#include <gp_Pln.hxx>
#include <gp_Trsf.hxx>
#include <Poly_Triangulation.hxx>
#include <spdlog/spdlog.h>

#include <cmath>
#include <map>
#include <set>
#include <unordered_map>

#include "cad2sg/graph/errors.h"
#include "design.h"

namespace cad2sg::samples::detail {
namespace {

/// A rigid (or mirrored rigid) glm matrix as a gp_Trsf. A mirror is carried as gp_Trsf's
/// negative scale factor (det -1), which is how OCCT represents it.
gp_Trsf to_trsf(const glm::dmat4& m) {
    gp_Trsf t;
    // glm is column-major: m[col][row].
    t.SetValues(m[0][0], m[1][0], m[2][0], m[3][0],  //
                m[0][1], m[1][1], m[2][1], m[3][1],  //
                m[0][2], m[1][2], m[2][2], m[3][2]);
    return t;
}

bool is_identity(const glm::dmat4& m) { return m == glm::dmat4(1.0); }

TopoDS_Shape make_prim(const Prim& p) {
    TopoDS_Shape s;
    switch (p.kind) {
    case PrimKind::Box: s = BRepPrimAPI_MakeBox(p.a, p.b, p.c).Shape(); break;
    case PrimKind::Cylinder: s = BRepPrimAPI_MakeCylinder(p.a, p.b).Shape(); break;
    case PrimKind::Cone: s = BRepPrimAPI_MakeCone(p.a, p.b, p.c).Shape(); break;
    case PrimKind::Sphere: s = BRepPrimAPI_MakeSphere(p.a).Shape(); break;
    case PrimKind::Torus: s = BRepPrimAPI_MakeTorus(p.a, p.b).Shape(); break;
    case PrimKind::Ring: {
        BRepBuilderAPI_MakePolygon poly(gp_Pnt(p.a, 0, 0), gp_Pnt(p.b, 0, 0), gp_Pnt(p.b, 0, p.c),
                                        gp_Pnt(p.a, 0, p.c), Standard_True);
        const TopoDS_Face f = BRepBuilderAPI_MakeFace(poly.Wire(), Standard_True).Face();
        s = BRepPrimAPI_MakeRevol(f, gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1))).Shape();
        break;
    }
    case PrimKind::Prism: {
        BRepBuilderAPI_MakePolygon poly;
        for (const auto& q : p.poly) poly.Add(gp_Pnt(q.x, q.y, 0));
        poly.Close();
        const TopoDS_Face f = BRepBuilderAPI_MakeFace(poly.Wire(), Standard_True).Face();
        s = BRepPrimAPI_MakePrism(f, gp_Vec(0, 0, p.a)).Shape();
        break;
    }
    case PrimKind::Face:
        s = BRepBuilderAPI_MakeFace(gp_Pln(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 0, p.a, 0, p.b).Face();
        break;
    }
    if (!is_identity(p.at)) s = BRepBuilderAPI_Transform(s, to_trsf(p.at), Standard_True).Shape();
    return s;
}

TopoDS_Shape make_part_shape(const Part& part) {
    if (part.prims.size() == 1) return make_prim(part.prims[0]);
    BRep_Builder bb;
    TopoDS_Compound c;
    bb.MakeCompound(c);
    for (const auto& p : part.prims) bb.Add(c, make_prim(p));
    return c;
}

Quantity_Color to_color(const Rgb& c) { return Quantity_Color(c.r, c.g, c.b, Quantity_TOC_RGB); }

void set_name(const TDF_Label& l, const std::string& name) {
    if (!name.empty()) TDataStd_Name::Set(l, TCollection_ExtendedString(name.c_str()));
}

/// Forwards OCCT's progress to a ProgressFn.
class ProgressBridge : public Message_ProgressIndicator {
public:
    ProgressBridge(const ProgressFn& fn, double lo, double hi) : fn_(fn), lo_(lo), hi_(hi) {}
    void Show(const Message_ProgressScope&, const Standard_Boolean) override {
        if (fn_) fn_("samples: write", lo_ + (hi_ - lo_) * GetPosition());
    }

private:
    const ProgressFn& fn_;
    double lo_, hi_;
};

Handle(TCollection_HAsciiString) hstr(const char* s) { return new TCollection_HAsciiString(s); }

}  // namespace

/// Keeps OCCT's translators from printing their statistics to stdout while alive (only
/// failures pass); restores the printers' levels afterwards.
class QuietOcct {
public:
    QuietOcct() {
        const auto& printers = Message::DefaultMessenger()->Printers();
        for (auto it = printers.cbegin(); it != printers.cend(); ++it) {
            saved_.emplace_back(*it, (*it)->GetTraceLevel());
            (*it)->SetTraceLevel(Message_Fail);
        }
    }
    ~QuietOcct() {
        for (auto& [p, level] : saved_) p->SetTraceLevel(level);
    }
    QuietOcct(const QuietOcct&) = delete;
    QuietOcct& operator=(const QuietOcct&) = delete;

private:
    std::vector<std::pair<Handle(Message_Printer), Message_Gravity>> saved_;
};

void write_step(const Design& d, const std::filesystem::path& path, const ProgressFn& progress) {
    QuietOcct quiet;
    try {
        Handle(XCAFApp_Application) app = XCAFApp_Application::GetApplication();
        Handle(TDocStd_Document) doc;
        app->NewDocument("MDTV-XCAF", doc);
        Handle(XCAFDoc_ShapeTool) st = XCAFDoc_DocumentTool::ShapeTool(doc->Main());
        Handle(XCAFDoc_ColorTool) ct = XCAFDoc_DocumentTool::ColorTool(doc->Main());
        XCAFDoc_ShapeTool::SetAutoNaming(Standard_False);

        // Only what the top assembly reaches is written (an unreferenced label would become a
        // second root).
        const std::vector<uint64_t> pinst = part_instances(d);
        std::vector<char> reach(d.assemblies.size(), 0);
        reach[d.top()] = 1;
        for (size_t i = d.assemblies.size(); i-- > 0;)
            if (reach[i])
                for (const auto& c : d.assemblies[i].comps)
                    if (!c.is_part) reach[c.ref] = 1;

        const double total = static_cast<double>(d.parts.size() + d.assemblies.size());
        std::vector<TDF_Label> plabel(d.parts.size()), alabel(d.assemblies.size());
        for (size_t i = 0; i < d.parts.size(); ++i) {
            if (!pinst[i]) continue;
            const Part& p = d.parts[i];
            plabel[i] = st->AddShape(make_part_shape(p), Standard_False);
            set_name(plabel[i], p.name);
            ct->SetColor(plabel[i], to_color(p.color), XCAFDoc_ColorGen);
            if (progress && i % 64 == 0) progress("samples: build", 0.5 * i / total);
        }
        for (size_t i = 0; i < d.assemblies.size(); ++i) {
            if (!reach[i]) continue;
            const Assembly& a = d.assemblies[i];
            alabel[i] = st->NewShape();
            set_name(alabel[i], a.name);
            for (const auto& c : a.comps) {
                const TDF_Label& ref = c.is_part ? plabel[c.ref] : alabel[c.ref];
                if (glm::determinant(glm::dmat3(c.place)) < 0.0)
                    throw Error("samples: component " + c.name + " has a mirrored placement (STEP cannot carry it)");
                const TDF_Label cl = st->AddComponent(alabel[i], ref, TopLoc_Location(to_trsf(c.place)));
                if (cl.IsNull()) throw Error("samples: cannot add component " + c.name);
                set_name(cl, c.name);
                if (c.color) ct->SetColor(cl, to_color(*c.color), XCAFDoc_ColorGen);
            }
            if (progress && i % 16 == 0)
                progress("samples: build", 0.5 * (d.parts.size() + i) / total);
        }
        st->UpdateAssemblies();
        if (progress) progress("samples: build", 0.5);

        STEPCAFControl_Writer w;
        w.SetColorMode(Standard_True);
        w.SetNameMode(Standard_True);
        w.SetLayerMode(Standard_False);
        w.SetPropsMode(Standard_False);  // validation properties cost a mass computation per part
        w.SetSHUOMode(Standard_False);
        w.SetDimTolMode(Standard_False);
        w.SetMaterialMode(Standard_False);
        Interface_Static::SetCVal("write.step.schema", "AP214IS");
        Interface_Static::SetCVal("write.step.unit", "MM");
        Interface_Static::SetIVal("write.step.assembly", 1);
        Interface_Static::SetCVal("write.step.product.name", "part");
        // No p-curves: about a third of the file for these analytic surfaces, and readers
        // rebuild them on planes, cylinders, cones, spheres and tori exactly.
        Interface_Static::SetIVal("write.surfacecurve.mode", 0);

        Handle(ProgressBridge) bridge = new ProgressBridge(progress, 0.5, 0.95);
        if (!w.Transfer(doc, STEPControl_AsIs, nullptr, bridge->Start()))
            throw Error("samples: STEP transfer failed");

        // A fixed header: FILE_NAME's name and time stamp would otherwise carry the temporary
        // path and the current time, and the file would differ on every run.
        Handle(StepData_StepModel) model = w.ChangeWriter().Model();
        APIHeaderSection_MakeHeader header(model);
        header.SetName(hstr(d.assemblies[d.top()].name.c_str()));
        header.SetTimeStamp(hstr("2000-01-01T00:00:00"));
        Handle(Interface_HArray1OfHAsciiString) author = new Interface_HArray1OfHAsciiString(1, 1);
        author->SetValue(1, hstr("cad2sg samples"));
        header.SetAuthor(author);
        Handle(Interface_HArray1OfHAsciiString) org = new Interface_HArray1OfHAsciiString(1, 1);
        org->SetValue(1, hstr("cad2sg"));
        header.SetOrganization(org);
        header.SetOriginatingSystem(hstr("cad2sg sample generator"));
        header.SetAuthorisation(hstr(""));
        header.Apply(model);

        if (w.Write(path.string().c_str()) != IFSelect_RetDone)
            throw OutputError(path.string() + ": cannot write STEP file");
        app->Close(doc);
        if (progress) progress("samples: write", 1.0);
    } catch (const Standard_Failure& e) {
        throw Error(std::string("samples: OpenCASCADE failed: ") + e.GetMessageString());
    }
}

namespace {

/// The 8 corners of `b` through `t`.
Aabb transformed_box(const Bnd_Box& b, const gp_Trsf& t) {
    Aabb out;
    if (b.IsVoid()) return out;
    double x0, y0, z0, x1, y1, z1;
    b.Get(x0, y0, z0, x1, y1, z1);
    for (int k = 0; k < 8; ++k) {
        gp_Pnt p(k & 1 ? x1 : x0, k & 2 ? y1 : y0, k & 4 ? z1 : z0);
        p.Transform(t);
        out.extend(glm::dvec3(p.X(), p.Y(), p.Z()));
    }
    return out;
}

}  // namespace

}  // namespace cad2sg::samples::detail

namespace cad2sg::samples {

StepSummary inspect_step(const std::filesystem::path& path) {
    using namespace detail;
    StepSummary out;
    QuietOcct quiet;
    try {
        Handle(XCAFApp_Application) app = XCAFApp_Application::GetApplication();
        Handle(TDocStd_Document) doc;
        app->NewDocument("MDTV-XCAF", doc);
        STEPCAFControl_Reader r;
        r.SetColorMode(Standard_True);
        r.SetNameMode(Standard_True);
        if (r.ReadFile(path.string().c_str()) != IFSelect_RetDone)
            throw InputError(path.string(), "cannot read STEP file");
        if (!r.Transfer(doc)) throw InputError(path.string(), "STEP transfer failed");
        Handle(XCAFDoc_ShapeTool) st = XCAFDoc_DocumentTool::ShapeTool(doc->Main());
        Handle(XCAFDoc_ColorTool) ct = XCAFDoc_DocumentTool::ColorTool(doc->Main());
        auto has_color = [&](const TDF_Label& l) {
            return ct->IsSet(l, XCAFDoc_ColorGen) || ct->IsSet(l, XCAFDoc_ColorSurf);
        };
        auto has_name = [](const TDF_Label& l) {
            Handle(TDataStd_Name) n;
            return l.FindAttribute(TDataStd_Name::GetID(), n) && n->Get().Length() > 0;
        };

        struct Item {
            TDF_Label label;
            gp_Trsf world;
            uint32_t level;
        };
        std::vector<Item> stack;
        TDF_LabelSequence roots;
        st->GetFreeShapes(roots);
        for (int i = 1; i <= roots.Length(); ++i) stack.push_back({roots.Value(i), gp_Trsf(), 0});
        std::map<std::string, Bnd_Box> part_boxes;
        std::set<std::string> seen_labels;
        Aabb bounds_mm;
        while (!stack.empty()) {  // iterative: deep chains must not overflow the stack
            Item it = stack.back();
            stack.pop_back();
            TCollection_AsciiString entry;
            TDF_Tool::Entry(it.label, entry);
            const std::string key = entry.ToCString();
            const bool first = seen_labels.insert(key).second;
            if (first && has_name(it.label)) ++out.named;
            if (XCAFDoc_ShapeTool::IsAssembly(it.label)) {
                TDF_LabelSequence comps;
                XCAFDoc_ShapeTool::GetComponents(it.label, comps);
                for (int i = 1; i <= comps.Length(); ++i) {
                    const TDF_Label c = comps.Value(i);
                    TDF_Label ref;
                    if (!XCAFDoc_ShapeTool::GetReferredShape(c, ref)) continue;
                    if (first && has_color(c)) ++out.colored_instances;
                    gp_Trsf w = it.world;
                    w.Multiply(XCAFDoc_ShapeTool::GetLocation(c).Transformation());
                    stack.push_back({ref, w, it.level + 1});
                }
                continue;
            }
            ++out.parts;
            out.depth = std::max(out.depth, it.level);
            auto pb = part_boxes.find(key);
            if (pb == part_boxes.end()) {
                Bnd_Box b;
                BRepBndLib::AddOptimal(XCAFDoc_ShapeTool::GetShape(it.label), b, Standard_False,
                                       Standard_False);
                pb = part_boxes.emplace(key, b).first;
                if (has_color(it.label)) ++out.colored_parts;
            }
            bounds_mm.extend(transformed_box(pb->second, it.world));
        }
        out.unique_parts = part_boxes.size();
        if (!bounds_mm.empty()) {
            // The reader converts to its session unit (mm by default).
            out.bounds.extend(bounds_mm.min * 0.001);
            out.bounds.extend(bounds_mm.max * 0.001);
        }
        app->Close(doc);
    } catch (const Standard_Failure& e) {
        throw InputError(path.string(), std::string("OpenCASCADE: ") + e.GetMessageString());
    }
    return out;
}

}  // namespace cad2sg::samples

namespace cad2sg::samples::detail {

uint64_t part_triangles(const Part& part, double linear_deflection) {
    TopoDS_Shape s = make_part_shape(part);
    if (!(linear_deflection > 0.0)) {
        Bnd_Box b;
        BRepBndLib::Add(s, b);
        const double diag = b.IsVoid() ? 1.0 : std::sqrt(b.SquareExtent());
        linear_deflection = 0.001 * diag;
    }
    // The importer's default: linear 0.001 of the part's diagonal, angular 20 degrees.
    BRepMesh_IncrementalMesh mesh(s, linear_deflection, Standard_False, 20.0 * M_PI / 180.0, Standard_False);
    uint64_t tris = 0;
    for (TopExp_Explorer ex(s, TopAbs_FACE); ex.More(); ex.Next()) {
        TopLoc_Location loc;
        Handle(Poly_Triangulation) t = BRep_Tool::Triangulation(TopoDS::Face(ex.Current()), loc);
        if (!t.IsNull()) tris += static_cast<uint64_t>(t->NbTriangles());
    }
    return tris;
}

uint64_t estimate_design_triangles(const Design& d) {
    const std::vector<uint64_t> pinst = part_instances(d);
    uint64_t total = 0;
    for (size_t i = 0; i < d.parts.size(); ++i)
        if (pinst[i]) total += part_triangles(d.parts[i]) * pinst[i];
    return total;
}

}  // namespace cad2sg::samples::detail
