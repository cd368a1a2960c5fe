// Stage 5 of a STEP or IGES import, build the scene: an XCAF document, transferred and
// healed (occt_transfer.h), into a Scene. It walks the document (xde_parts.h: names,
// colours, instancing), hands the unique shapes to the tessellation (brep_tessellate.h) and
// assembles the Scene from the walk's nodes and the triangles (shared meshes, colour
// variants, units, far-origin precision). The mapping rules are at the top of xde_scene.cpp.
#pragma once

#include <TDocStd_Document.hxx>
#include <string>

#include "cad2sg/importers/importer.h"
#include "occt_healing.h"
#include "occt_session.h"

namespace cad2sg::detail {

/// Builds the Scene of `doc` (see xde_scene.cpp for the mapping rules: node per part
/// instance, shared meshes, colors, units, far-origin precision). Fills the tessellation time
/// and counts in `report`. Part shapes and face colors go through `healed` (a deferred light
/// healing) where given. Throws NoGeometryError naming `file` when the document holds no
/// geometry at all.
[[nodiscard]] Scene build_scene_from_xde(const Handle(TDocStd_Document) & doc,
                                         const XdeUnits& units, const std::string& file,
                                         const ImportOptions& opt, ImportReport& report,
                                         const HealedShapes* healed = nullptr);

}  // namespace cad2sg::detail
