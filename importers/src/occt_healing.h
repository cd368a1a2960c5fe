// Shape healing of the STEP and IGES transfers: full (OpenCASCADE's own), light, or none.
//
// Light healing is deferred: while the transfer runs, the shapes XSAlgo would heal one by
// one are only recorded; afterwards they are healed on all cores (each shape, or each group
// of shapes that share a vertex or a surface, on one thread: ShapeFix edits edges and
// vertices in place). The document keeps the transferred shapes; HealedShapes maps a part's
// shape and its colored faces to their healed versions.
#pragma once

#include <Standard_Handle.hxx>
#include <TopoDS_Shape.hxx>
#include <XSAlgo_AlgoContainer.hxx>
#include <functional>
#include <memory>
#include <unordered_map>
#include <vector>

namespace cad2sg::detail {

/// The result of a deferred light healing: what each recorded shape (and face) became.
class HealedShapes {
  public:
    /// `s` with every healed shape in it replaced by its healed version (location and
    /// orientation of `s` kept); `s` itself where nothing in it was healed.
    [[nodiscard]] TopoDS_Shape apply(const TopoDS_Shape& s) const;
    /// Calls `f` with each face that the face `original` became (itself if unchanged).
    void for_each_face(const TopoDS_Shape& original,
                       const std::function<void(const TopoDS_Shape&)>& f) const;
    [[nodiscard]] bool empty() const { return items_.empty() && faces_.empty(); }

    size_t recorded = 0;  ///< shapes the transfer handed over
    size_t changed = 0;   ///< of which healing changed
    size_t groups = 0;    ///< independent groups (healed in parallel)
    unsigned threads = 0;
    double seconds = 0.0;

  private:
    friend class ShapeHealingGuard;
    struct Item {
        TopoDS_Shape original;  ///< as the transfer gave it
        TopoDS_Shape result;    ///< healed, same location as `original`
    };
    std::unordered_map<const void*, Item> items_;          ///< original TShape -> item
    std::unordered_map<const void*, TopoDS_Shape> faces_;  ///< original face TShape -> result
};

class DeferredHealingContainer;

/// While it lives, the STEP and IGES transfers run the shape healing (the ShapeFix_Shape pass
/// XSAlgo runs on every transferred shape) in full, `light` (without the costly
/// self-intersection and small-geometry repairs, deferred: see heal_deferred), or not at all
/// (`heal` false); restores the previous container after. Use under an OcctMessageCapture
/// (the container is process-wide).
class ShapeHealingGuard {
  public:
    explicit ShapeHealingGuard(bool heal, bool light = false);
    ~ShapeHealingGuard();
    ShapeHealingGuard(const ShapeHealingGuard&) = delete;
    ShapeHealingGuard& operator=(const ShapeHealingGuard&) = delete;

    /// With light healing: heals what the transfer recorded, on up to `threads` threads.
    /// Empty otherwise. Call once, after the transfer.
    [[nodiscard]] HealedShapes heal_deferred(unsigned threads);

  private:
    Handle(XSAlgo_AlgoContainer) saved_;
    Handle(DeferredHealingContainer) deferred_;
};

}  // namespace cad2sg::detail
