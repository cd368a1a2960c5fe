#include "cad2sg/importers/info.h"

#include <nlohmann/json.hpp>

namespace cad2sg {
namespace {

using nlohmann::json;

json box_json(const Aabb& b) {
    return {{"min", {b.min.x, b.min.y, b.min.z}}, {"max", {b.max.x, b.max.y, b.max.z}}};
}

json stats_json(const SceneStats& st) {
    json j;
    j["nodes"] = st.nodes;
    j["groups"] = st.groups;
    j["transforms"] = st.transforms;
    j["parts"] = st.parts;
    j["instances"] = st.parts;
    j["instanced_parts"] = st.instanced_parts;
    j["meshes"] = st.meshes;
    j["shared_meshes"] = st.shared_meshes;
    j["materials"] = st.materials;
    j["triangles"] = st.triangles;
    j["unique_triangles"] = st.unique_triangles;
    j["vertices"] = st.vertices;
    j["primitives"] = st.primitives;
    j["max_depth"] = st.max_depth;
    j["nodes_per_level"] = st.nodes_per_level;
    j["bounds"] = st.bounds.empty() ? json(nullptr) : box_json(st.bounds);
    return j;
}

json import_report_json(const ImportReport& r) {
    json j;
    j["format"] = r.format;
    j["unit"] = r.unit;
    j["unit_to_metre"] = r.unit_to_metre;
    j["warnings"] = r.warnings;
    j["counts"] = r.counts;
    j["read_seconds"] = r.read_seconds;
    j["tessellate_seconds"] = r.tessellate_seconds;
    if (!r.stage_seconds.empty()) j["stage_seconds"] = r.stage_seconds;
    if (r.deviation_samples > 0)
        j["deviation"] = {{"max_m", r.deviation_max},
                          {"rms_m", r.deviation_rms},
                          {"samples", r.deviation_samples}};
    if (!r.brep_bounds.empty()) j["brep_bounds"] = box_json(r.brep_bounds);
    return j;
}

}  // namespace

std::string stats_json_text(const SceneStats& stats) { return stats_json(stats).dump(); }

std::string import_report_json_text(const ImportReport& report) {
    return import_report_json(report).dump();
}

std::string info_json_text(const Scene& scene, const ImportReport& report, const std::string& file,
                           bool validate) {
    json j = stats_json(compute_stats(scene));
    j["file"] = file;
    j["import"] = import_report_json(report);
    if (j["import"].contains("brep_bounds")) j["brep_bounds"] = j["import"]["brep_bounds"];
    j["skipped"] = scene.notes;
    if (validate) {
        const std::vector<std::string> problems = scene.validate();
        j["valid"] = problems.empty();
        j["problems"] = problems;
    }
    return j.dump();
}

}  // namespace cad2sg
