#pragma once
/// Renders a scene along a camera path with one or more `--cull` configurations and records
/// per-frame statistics (what `cad2sg bench` prints). Headless.
///
/// Methodology (issue 17/18): every configuration has its own FrameRunner and framebuffer
/// (state kept from frame to frame, e.g. last frame's depth or visibility, is never disturbed
/// by another configuration); configurations are interleaved frame by frame (for each path
/// frame every configuration renders it, the starting configuration rotating), so slow drifts
/// of a shared machine hit all alike; an untimed warm-up runs until frame times settle;
/// summaries carry medians and p5/p95 next to means.
#include <glm/glm.hpp>

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "cad2sg/graph/animation.h"
#include "cad2sg/graph/scene.h"
#include "cad2sg/render/camera_path.h"
#include "cad2sg/render/frame_stats.h"

namespace cad2sg::render {

struct BenchOptions {
    /// Upper bound of `frames` (per-frame records are kept for every frame).
    static constexpr int kMaxFrames = 100000;
    int width = 1024;
    int height = 768;
    int egl_device = -1;
    int frames = 100;
    /// Untimed warm-up rounds (each renders one frame of every configuration). >= 0: exactly
    /// that many. -1 (auto): at least 10 rounds, then until each configuration's median frame
    /// time over the last 5 rounds is within 5 % of the 5 before, at most 60 rounds or 3 s.
    int warmup_frames = 2;
    std::vector<std::string> culls{"vfc"};  ///< one run per `--cull` spec (FrameRunner)
    bool gl_face_culling = true;
    /// Render the no-culling reference into its own framebuffer every frame and diff; also
    /// run the visibility oracle to count wasted and missed parts per configuration.
    bool compare_to_none = false;
    std::filesystem::path images_dir;  ///< empty: none; else <dir>/<cull>/frame_NNNN.png
    bool render = true;             ///< false: cull only (no context), for traversal timing
    /// false: run the configurations one after the other (the old behaviour).
    bool interleave = true;
    /// Frames per second at which an animation is played (frame i shows time i / fps);
    /// 0 = the animation's own rate (30 when it has none).
    double animation_fps = 0.0;
    /// >= 0: the camera chases this (animated) node instead of following the path
    /// (chase_camera; `--path follow`), with `follow_up` as up. Needs an animation.
    int64_t follow_node = -1;
    glm::dvec3 follow_up{0.0, 1.0, 0.0};
    /// Called after every timed round with (rounds done, rounds in all); may be empty.
    std::function<void(int, int)> progress;
};

struct BenchRun {
    std::string cull;               ///< the runner's normalized spec
    std::vector<std::string> stages;     ///< immediate stages (FrameStats::culled order)
    std::vector<std::string> avoidance;  ///< query-avoidance stages (FrameStats::saved order)
    std::string traversal;
    std::string test;                    ///< occlusion test, empty if none
    bool conservative = true;
    std::vector<FrameStats> frames;
    Summary wall_ms, cull_ms, fps, parts, triangles;
    Summary queries, queries_occluded, query_wait_ms, batches, oracle_ms;
    std::vector<Summary> saved;          ///< per avoidance stage
    int64_t frames_with_diff = 0;   ///< with compare_to_none
    int64_t max_diff_pixels = -1;
    double mean_diff_pixels = -1.0;
    double mean_wasted = -1.0, mean_missed = -1.0;  ///< with compare_to_none (oracle)
    int64_t max_missed = -1;
    // Passes run (FrameStats; issue 15 "Pay only for what the scene needs").
    Summary gl_queries;              ///< GL query objects begun per frame
    int64_t transparent_passes = 0;  ///< frames whose transparent pass drew
    int64_t update_passes = 0;       ///< frames preceded by an animation update pass
    int64_t auto_occlusion_frames = -1;  ///< `auto`: frames not run on the plain side; -1 = not auto
    int64_t auto_hiz_frames = -1;        ///< `auto`: frames run on the Hi-Z side (part of the above)
    int64_t auto_chc_frames = -1;        ///< `auto`: frames run on the CHC++ side (part of the above)
    int64_t auto_probes = -1;            ///< `auto`: frames run as probes of the other side
};

struct BenchResult {
    std::string gl_description;
    int width = 0, height = 0;
    int warmup_rounds = 0;          ///< warm-up rounds actually run
    std::vector<BenchRun> runs;
};

/// The runs of `r` as a JSON array (text), one object per configuration: summaries (mean,
/// stddev, min, max, median, p5, p95, count) of frame/cull times, parts, triangles, queries,
/// the passes run, the oracle's and the reference's counts, and `per_frame` records; `fps`
/// only when `rendered`. Shared by `cad2sg bench --json` and the Python module.
[[nodiscard]] std::string bench_runs_json(const BenchResult& r, bool rendered);

/// Throws RenderError (context), UsageError (bad cull spec, frames out of range),
/// OutputError (images).
[[nodiscard]] BenchResult run_bench(const Scene& s, const CameraPath& path, const BenchOptions& opt);
/// A moving scene: before path frame i is rendered (by every configuration; warm-up frames
/// too), `anim` is sampled at time i / fps and only what moved is recomputed
/// (DirtyPathUpdater; FrameStats::nodes_updated counts it); every runner's and stage's world
/// caches follow. `s` is left at the pose of the last frame rendered.
[[nodiscard]] BenchResult run_bench(Scene& s, const CameraPath& path, const BenchOptions& opt,
                                    const Animation& anim);

}  // namespace cad2sg::render
