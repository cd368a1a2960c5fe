#include "cad2sg/importers/info.h"

#include <cctype>
#include <cmath>
#include <nlohmann/json.hpp>
#include <utility>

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
    j["unit"] = unit_name(r);
    j["unit_declared"] = r.unit;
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

std::string unit_name(const ImportReport& r) {
    static const std::pair<double, const char*> kUnits[] = {
        {1.0, "metre"},       {1e-3, "millimetre"}, {1e-2, "centimetre"}, {1e-1, "decimetre"},
        {1e-6, "micrometre"}, {1e3, "kilometre"},   {0.0254, "inch"},     {0.3048, "foot"},
        {0.9144, "yard"},     {1609.344, "mile"},   {2.54e-5, "mil"},     {1e-9, "nanometre"}};
    if (r.unit.empty()) return {};
    if (r.unit.find("assumed") != std::string::npos) return r.unit;  // OBJ: no declared unit
    for (const auto& [scale, name] : kUnits)
        if (std::abs(r.unit_to_metre - scale) <= 1e-9 * scale) return name;
    std::string u = r.unit;
    for (char& c : u) c = char(std::tolower(static_cast<unsigned char>(c)));
    return u;
}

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
