// The per-configuration figures of a bench run as JSON: `cad2sg bench --json` and the Python
// module's Scene.bench() both give this array, key for key (render/bench.h).
#include <algorithm>
#include <nlohmann/json.hpp>

#include "cad2sg/render/bench.h"

namespace cad2sg::render {
namespace {

using json = nlohmann::json;

json summary_json(const Summary& s) {
    return {{"mean", s.mean},     {"stddev", s.stddev}, {"min", s.min}, {"max", s.max},
            {"median", s.median}, {"p5", s.p5},         {"p95", s.p95}, {"count", s.count}};
}

}  // namespace

std::string bench_runs_json(const BenchResult& r, bool rendered) {
    json runs = json::array();
    for (const auto& run : r.runs) {
        json rj;
        rj["cull"] = run.cull;
        rj["stages"] = run.stages;
        rj["avoidance"] = run.avoidance;
        rj["traversal"] = run.traversal;
        rj["test"] = run.test;
        rj["conservative"] = run.conservative;
        rj["frame_ms"] = summary_json(run.wall_ms);
        rj["cull_ms"] = summary_json(run.cull_ms);
        if (rendered) {
            rj["fps"] = summary_json(run.fps);
            rj["mean_fps"] = run.wall_ms.mean > 0 ? 1000.0 / run.wall_ms.mean : 0.0;
            rj["median_fps"] = run.wall_ms.median > 0 ? 1000.0 / run.wall_ms.median : 0.0;
        }
        if (!r.runs.empty() && run.wall_ms.median > 0)
            rj["speedup_over_first"] = r.runs.front().wall_ms.median / run.wall_ms.median;
        {
            std::vector<double> upd;
            for (const auto& f : run.frames) upd.push_back(double(f.nodes_updated));
            rj["nodes_updated"] = summary_json(render::summarize(upd));
        }
        rj["parts"] = summary_json(run.parts);
        rj["triangles"] = summary_json(run.triangles);
        rj["queries"] = summary_json(run.queries);
        rj["queries_occluded"] = summary_json(run.queries_occluded);
        rj["query_wait_ms"] = summary_json(run.query_wait_ms);
        rj["batches"] = summary_json(run.batches);
        rj["oracle_ms"] = summary_json(run.oracle_ms);
        // Passes run (issue 15 "Pay only for what the scene needs"): zeros for what was skipped.
        rj["gl_queries"] = summary_json(run.gl_queries);
        rj["passes"] = {{"transparent", run.transparent_passes}, {"update", run.update_passes}};
        if (run.auto_occlusion_frames >= 0)
            rj["auto"] = {{"occlusion_frames", run.auto_occlusion_frames},
                          {"plain_frames", int64_t(run.frames.size()) - run.auto_occlusion_frames},
                          {"hiz_frames", std::max<int64_t>(run.auto_hiz_frames, 0)},
                          {"chc_frames", std::max<int64_t>(run.auto_chc_frames, 0)},
                          {"probes", run.auto_probes}};
        json sv = json::object();
        for (size_t k = 0; k < run.avoidance.size() && k < run.saved.size(); ++k)
            sv[run.avoidance[k]] = summary_json(run.saved[k]);
        rj["queries_saved"] = sv;
        if (run.max_diff_pixels >= 0) {
            rj["diff_pixels"] = {{"max", run.max_diff_pixels},
                                 {"mean", run.mean_diff_pixels},
                                 {"frames_with_diff", run.frames_with_diff}};
        }
        if (run.mean_wasted >= 0)
            rj["oracle"] = {{"mean_wasted", run.mean_wasted},
                            {"mean_missed", run.mean_missed},
                            {"max_missed", run.max_missed}};
        json fr = json::array();
        for (const auto& f : run.frames) {
            json o;
            o["frame"] = f.frame;
            o["frame_ms"] = f.wall_ms;
            o["cull_ms"] = f.cull_ms;
            o["draw_ms"] = f.draw_ms;
            o["nodes_visited"] = f.nodes_visited;
            o["nodes_updated"] = f.nodes_updated;
            json culled;
            for (size_t k = 0; k < run.stages.size(); ++k) culled[run.stages[k]] = f.culled[k];
            o["culled"] = culled.is_null() ? json::object() : culled;
            o["parts"] = f.parts_drawn;
            o["triangles"] = f.triangles;
            o["draw_calls"] = f.draw_calls;
            o["queries"] = f.queries;
            o["queries_visible"] = f.queries_visible;
            o["queries_occluded"] = f.queries_occluded;
            o["free_visible"] = f.free_visible;
            json saved = json::object();
            for (size_t k = 0; k < run.avoidance.size() && k < f.saved.size(); ++k)
                saved[run.avoidance[k]] = f.saved[k];
            o["queries_saved"] = saved;
            o["batches"] = f.batches;
            if (f.max_tests >= 0) o["max_tests"] = f.max_tests;
            o["query_wait_ms"] = f.query_wait_ms;
            o["gl_queries"] = f.gl_queries;
            if (f.finish_ms > 0) o["finish_ms"] = f.finish_ms;
            o["transparent_passes"] = f.transparent_passes;
            o["update_passes"] = f.update_passes;
            if (f.auto_side >= 0) {
                o["auto_side"] =
                    f.auto_side == 3 ? "chc++" : (f.auto_side == 2 ? "hiz" : (f.auto_side == 1 ? "occlusion" : "plain"));
                o["auto_probe"] = f.auto_probe;
                if (f.auto_ratio >= 0) o["auto_ratio"] = f.auto_ratio;
                if (f.auto_occludable >= 0) {
                    o["auto_occludable"] = f.auto_occludable;
                    o["auto_gate_ms"] = f.auto_gate_ms;
                }
            }
            if (f.oracle_ms > 0) o["oracle_ms"] = f.oracle_ms;
            if (f.diff_pixels >= 0) o["diff_pixels"] = f.diff_pixels;
            if (f.tie_pixels >= 0) o["tie_pixels"] = f.tie_pixels;
            if (f.parts_wasted >= 0) {
                o["parts_wasted"] = f.parts_wasted;
                o["parts_missed"] = f.parts_missed;
            }
            fr.push_back(o);
        }
        rj["per_frame"] = fr;
        runs.push_back(rj);
    }
    return runs.dump();
}

}  // namespace cad2sg::render
