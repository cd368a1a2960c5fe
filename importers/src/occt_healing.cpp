#include "occt_healing.h"

#include <BRep_Builder.hxx>
#include <BRep_Tool.hxx>
#include <Geom_Surface.hxx>
#include <Message_ProgressRange.hxx>
#include <ShapeBuild_ReShape.hxx>
#include <ShapeFix_Face.hxx>
#include <ShapeFix_Shape.hxx>
#include <ShapeFix_Solid.hxx>
#include <ShapeFix_Wire.hxx>
#include <Standard_ErrorHandler.hxx>
#include <Standard_Failure.hxx>
#include <TopExp_Explorer.hxx>
#include <TopoDS.hxx>
#include <TopoDS_Iterator.hxx>
#include <XSAlgo.hxx>
#include <algorithm>
#include <chrono>
#include <mutex>
#include <numeric>
#include <unordered_set>

#include "cad2sg/graph/parallel.h"

namespace cad2sg::detail {

namespace {

/// XSAlgo container whose shape processing returns the transferred shape as is.
class NoHealingContainer : public XSAlgo_AlgoContainer {
  public:
    TopoDS_Shape ProcessShape(const TopoDS_Shape& shape, const Standard_Real, const Standard_Real,
                              const Standard_CString, const Standard_CString,
                              Handle(Standard_Transient) &, const Message_ProgressRange&,
                              const Standard_Boolean) const override {
        return shape;
    }
};

/// XSAlgo's default read-side ShapeFix_Shape pass (what runs when no resource file is
/// found, as here), minus the costly checks that only repair self-intersecting or tiny
/// geometry: wire/edge self-intersection, loop wires, face splitting, small-area removal,
/// notched edges, small edges. Pcurves, seams, wire order, gaps, degenerated edges, shell and
/// solid orientation stay (switching the solid pass off leaves most faces unmeshable).
/// Returns the healed shape (`shape` itself if the fix failed) and, in `faces`, what each
/// face that the fix replaced became (by face TShape; a null shape: removed).
TopoDS_Shape light_heal(const TopoDS_Shape& shape, double prec, double max_tol,
                        std::unordered_map<const void*, TopoDS_Shape>& faces) {
    try {
        OCC_CATCH_SIGNALS
        Handle(ShapeFix_Shape) sfs = new ShapeFix_Shape;
        sfs->Init(shape);
        sfs->SetPrecision(prec);
        sfs->SetMaxTolerance(max_tol);
        sfs->FixFaceTool()->FixWireTool()->FixSameParameterMode() = Standard_False;
        sfs->FixSolidTool()->CreateOpenSolidMode() = Standard_False;
        const Handle(ShapeFix_Face)& ff = sfs->FixFaceTool();
        const Handle(ShapeFix_Wire)& fw = ff->FixWireTool();
        ff->FixIntersectingWiresMode() = 0;
        ff->FixLoopWiresMode() = 0;
        ff->FixSplitFaceMode() = 0;
        ff->FixSmallAreaWireMode() = 0;
        ff->RemoveSmallAreaFaceMode() = 0;
        fw->FixSelfIntersectionMode() = 0;
        fw->FixIntersectingEdgesMode() = 0;
        fw->FixNonAdjacentIntersectingEdgesMode() = 0;
        fw->FixSelfIntersectingEdgeMode() = 0;
        fw->FixNotchedEdgesMode() = 0;
        fw->FixSmallMode() = 0;
        sfs->Perform();
        const TopoDS_Shape result = sfs->Shape();
        if (result.IsNull() || result == shape) return shape;
        // As XSAlgo records it for the transfer (ShapeProcess_ShapeContext): the final
        // replacement of each face, keys without location.
        const Handle(ShapeBuild_ReShape)& context = sfs->Context();
        for (TopExp_Explorer ex(shape, TopAbs_FACE); ex.More(); ex.Next()) {
            const TopoDS_Shape face = ex.Current().Located(TopLoc_Location());
            TopoDS_Shape res;
            if (context->Status(face, res, Standard_True) != 0 && !res.IsEqual(face))
                faces.emplace(face.TShape().get(), res);
        }
        return result;
    } catch (const Standard_Failure&) {
        // As XSAlgo: a failed fix leaves the shape as transferred.
        faces.clear();
        return shape;
    }
}

}  // namespace

/// Records every shape the transfer would heal; the healing runs later (heal_deferred).
class DeferredHealingContainer : public XSAlgo_AlgoContainer {
  public:
    struct Recorded {
        TopoDS_Shape shape;
        double precision;
        double max_tolerance;
    };

    TopoDS_Shape ProcessShape(const TopoDS_Shape& shape, const Standard_Real prec,
                              const Standard_Real max_tol, const Standard_CString,
                              const Standard_CString, Handle(Standard_Transient) &,
                              const Message_ProgressRange&, const Standard_Boolean) const override {
        if (shape.IsNull()) return shape;
        std::lock_guard<std::mutex> g(mutex_);
        if (seen_.emplace(shape.TShape().get()).second) recorded_.push_back({shape, prec, max_tol});
        return shape;
    }

    std::vector<Recorded> take() {
        std::lock_guard<std::mutex> g(mutex_);
        seen_.clear();
        return std::move(recorded_);
    }

  private:
    mutable std::mutex mutex_;
    mutable std::vector<Recorded> recorded_;
    mutable std::unordered_set<const void*> seen_;
};

ShapeHealingGuard::ShapeHealingGuard(bool heal, bool light) {
    if (heal && !light) return;
    XSAlgo::Init();
    saved_ = XSAlgo::AlgoContainer();
    if (heal) {
        deferred_ = new DeferredHealingContainer();
        XSAlgo::SetAlgoContainer(deferred_);
    } else {
        XSAlgo::SetAlgoContainer(new NoHealingContainer());
    }
}

ShapeHealingGuard::~ShapeHealingGuard() {
    if (!saved_.IsNull()) XSAlgo::SetAlgoContainer(saved_);
}

HealedShapes ShapeHealingGuard::heal_deferred(unsigned threads) {
    HealedShapes out;
    if (deferred_.IsNull()) return out;
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<DeferredHealingContainer::Recorded> rec = deferred_->take();
    out.recorded = rec.size();

    // Shapes that share a vertex (so an edge or face) or a surface are healed one after the
    // other on one thread: ShapeFix writes tolerances, pcurves and flags into shared edges and
    // vertices in place. Union-find over the shared keys.
    std::vector<size_t> parent(rec.size());
    std::iota(parent.begin(), parent.end(), size_t{0});
    auto find = [&](size_t i) {
        while (parent[i] != i) i = parent[i] = parent[parent[i]];
        return i;
    };
    std::unordered_map<const void*, size_t> owner;
    std::vector<size_t> faces(rec.size(), 0);
    for (size_t i = 0; i < rec.size(); ++i) {
        auto claim = [&](const void* key) {
            if (!key) return;
            auto [it, fresh] = owner.emplace(key, i);
            if (!fresh) parent[find(i)] = find(it->second);
        };
        for (TopExp_Explorer ex(rec[i].shape, TopAbs_VERTEX); ex.More(); ex.Next())
            claim(ex.Current().TShape().get());
        for (TopExp_Explorer ex(rec[i].shape, TopAbs_FACE); ex.More(); ex.Next()) {
            ++faces[i];
            TopLoc_Location loc;
            claim(BRep_Tool::Surface(TopoDS::Face(ex.Current()), loc).get());
        }
    }
    std::unordered_map<size_t, size_t> group_of_root;
    std::vector<std::vector<size_t>> groups;
    std::vector<size_t> group_faces;
    for (size_t i = 0; i < rec.size(); ++i) {
        auto [it, fresh] = group_of_root.emplace(find(i), groups.size());
        if (fresh) {
            groups.emplace_back();
            group_faces.push_back(0);
        }
        groups[it->second].push_back(i);
        group_faces[it->second] += faces[i];
    }
    // Largest first, so the last group to start is a small one.
    std::vector<size_t> order(groups.size());
    std::iota(order.begin(), order.end(), size_t{0});
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t a, size_t b) { return group_faces[a] > group_faces[b]; });

    struct Healed {
        TopoDS_Shape result;
        std::unordered_map<const void*, TopoDS_Shape> faces;
    };
    std::vector<Healed> healed(rec.size());
    out.groups = groups.size();
    out.threads =
        static_cast<unsigned>(std::clamp<size_t>(threads, 1, std::max<size_t>(1, groups.size())));
    parallel_for(order.size(), out.threads, [&](size_t k) {
        for (size_t i : groups[order[k]])
            healed[i].result =
                light_heal(rec[i].shape, rec[i].precision, rec[i].max_tolerance, healed[i].faces);
    });

    for (size_t i = 0; i < rec.size(); ++i) {
        const TopoDS_Shape& result = healed[i].result;
        if (result.IsNull() || result == rec[i].shape) continue;
        ++out.changed;
        out.items_.emplace(rec[i].shape.TShape().get(), HealedShapes::Item{rec[i].shape, result});
        out.faces_.merge(healed[i].faces);
    }
    out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return out;
}

TopoDS_Shape HealedShapes::apply(const TopoDS_Shape& s) const {
    if (s.IsNull() || items_.empty()) return s;
    // A recorded shape: its result relative to the original's location and orientation,
    // then placed and oriented as the use.
    auto replaced = [&](const TopoDS_Shape& use, TopoDS_Shape& out) {
        auto it = items_.find(use.TShape().get());
        if (it == items_.end()) return false;
        const Item& item = it->second;
        out = item.result.Located(item.result.Location() * item.original.Location().Inverted());
        out.Move(use.Location());
        if (use.Orientation() != item.original.Orientation()) out.Reverse();
        return true;
    };
    auto is_container = [](const TopoDS_Shape& x) {
        return x.ShapeType() == TopAbs_COMPOUND || x.ShapeType() == TopAbs_COMPSOLID;
    };
    TopoDS_Shape result;
    if (replaced(s, result)) return result;
    if (!is_container(s)) return s;
    // Compounds of recorded shapes (a part with several representation items), rebuilt
    // bottom-up with an explicit stack (no recursion, however deep the file nests them).
    struct Frame {
        TopoDS_Shape shape;
        std::vector<TopoDS_Shape> children;  // the originals (relative placement)
        std::vector<TopoDS_Shape> done;      // their replacements so far
        bool changed = false;
    };
    auto open = [](const TopoDS_Shape& x) {
        Frame f;
        f.shape = x;
        for (TopoDS_Iterator it(x, false, false); it.More(); it.Next())
            f.children.push_back(it.Value());
        return f;
    };
    std::vector<Frame> stack;
    stack.push_back(open(s));
    for (;;) {
        Frame& top = stack.back();
        if (top.done.size() < top.children.size()) {
            const TopoDS_Shape& child = top.children[top.done.size()];
            TopoDS_Shape r;
            if (replaced(child, r)) {
                top.done.push_back(r);
                top.changed = true;
            } else if (is_container(child)) {
                stack.push_back(open(child));
            } else {
                top.done.push_back(child);
            }
            continue;
        }
        TopoDS_Shape built = top.shape;
        if (top.changed) {
            built = top.shape.EmptyCopied();
            built.Orientation(TopAbs_FORWARD);
            built.Location(TopLoc_Location());
            BRep_Builder b;
            for (const auto& ch : top.done) b.Add(built, ch);
            built.Orientation(top.shape.Orientation());
            built.Location(top.shape.Location());
        }
        const bool changed = top.changed;
        stack.pop_back();
        if (stack.empty()) return built;
        stack.back().done.push_back(built);
        stack.back().changed = stack.back().changed || changed;
    }
}

void HealedShapes::for_each_face(const TopoDS_Shape& original,
                                 const std::function<void(const TopoDS_Shape&)>& f) const {
    auto it = faces_.find(original.TShape().get());
    if (it == faces_.end()) {
        f(original);
        return;
    }
    if (it->second.IsNull()) return;  // removed
    for (TopExp_Explorer ex(it->second, TopAbs_FACE); ex.More(); ex.Next()) f(ex.Current());
}

}  // namespace cad2sg::detail
