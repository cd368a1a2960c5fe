#pragma once
/// Renders a scene along a camera path with a culling pipeline and records per-frame
/// statistics (what `cad2sg bench` prints). Headless.
#include <glm/glm.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include "cad2sg/graph/scene.h"
#include "cad2sg/render/camera_path.h"
#include "cad2sg/render/frame_stats.h"

namespace cad2sg::render {

struct BenchOptions {
    int width = 1024;
    int height = 768;
    int egl_device = -1;
    int frames = 100;
    int warmup_frames = 2;          ///< rendered before timing starts, not reported
    std::vector<std::string> culls{"vfc"};  ///< one run per pipeline spec (make_pipeline)
    bool gl_face_culling = true;
    bool compare_to_none = false;   ///< render the no-culling reference every frame and diff
    std::filesystem::path images_dir;  ///< empty: none; else <dir>/<cull>/frame_NNNN.png
    bool render = true;             ///< false: cull only (no context), for traversal timing
};

struct BenchRun {
    std::string cull;               ///< the pipeline's name
    std::vector<std::string> stages;
    bool conservative = true;
    std::vector<FrameStats> frames;
    Summary wall_ms, cull_ms, fps, parts, triangles;
    int64_t frames_with_diff = 0;   ///< with compare_to_none
    int64_t max_diff_pixels = -1;
    double mean_diff_pixels = -1.0;
};

struct BenchResult {
    std::string gl_description;
    int width = 0, height = 0;
    std::vector<BenchRun> runs;
};

/// Throws RenderError (context), UsageError (bad cull spec), OutputError (images).
[[nodiscard]] BenchResult run_bench(const Scene& s, const CameraPath& path, const BenchOptions& opt);

}  // namespace cad2sg::render
