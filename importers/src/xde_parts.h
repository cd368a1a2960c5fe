// Stage 5a of a STEP or IGES import, the XDE walk (the first half of building the scene):
// which part instances the XCAF document holds, under which names, in which colours, and
// which of them share a shape (instancing). It reads the document and writes nothing to it;
// its unique shapes go to the tessellation (brep_tessellate.h), its nodes to the scene
// assembly (xde_scene.h). The mapping rules are at the top of xde_scene.cpp.
#pragma once

#include <TDocStd_Document.hxx>
#include <cstdint>
#include <glm/glm.hpp>
#include <map>
#include <string>
#include <vector>

#include "brep_tessellate.h"
#include "cad2sg/graph/scene.h"
#include "occt_healing.h"

namespace cad2sg::detail {

/// A scene node found by the walk, in pre-order (a parent before its children).
struct PendingNode {
    int32_t parent;  ///< index into the pending nodes, -1 = the root
    NodeKind kind;
    std::string name;
    std::string path;
    glm::dmat4 local;     ///< document units
    int32_t unique = -1;  ///< for parts: index into the unique shapes
    int32_t part_material = -1;
};

/// What the walk found.
struct XdeParts {
    std::vector<PendingNode> nodes;
    /// One per distinct part shape (its TShape and orientation), with its per-face materials;
    /// shapes healed (HealedShapes::apply) where a light healing ran.
    std::vector<UniqueShape> uniques;
    std::map<std::string, int64_t> notes;  ///< "invisible_items", "empty_assemblies", ...
};

/// Walks the free shapes of `doc` with an explicit stack (no recursion: deep files cannot
/// overflow the C++ stack). Materials (part, instance, inherited and face colours) are added
/// to `builder` in the order they are met. `healed` may be null. Throws NoGeometryError
/// naming `file` when the document holds no free shape.
[[nodiscard]] XdeParts collect_xde_parts(const Handle(TDocStd_Document) & doc,
                                         const std::string& file, const HealedShapes* healed,
                                         SceneBuilder& builder);

}  // namespace cad2sg::detail
