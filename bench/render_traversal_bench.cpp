// CPU cost of the culling traversal (render/cull.h) per visited node, rendering off, and
// the whole-frame cost of `--cull vfc` against `--cull none` on a path where everything is in
// view (headless llvmpipe or a GPU through EGL). Targets (issue 6): <= 30 ns per visited
// node on one core on a 100,000-node scene; vfc at most 3% slower than none when all is in view.
//
//   render_traversal_bench [--benchmark_filter=...] [--no-render] [--frames N] [--size WxH]
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <glm/gtc/matrix_transform.hpp>

#include <cstring>
#include <string>
#include <vector>

#include "cad2sg/render/bench.h"
#include "cad2sg/render/camera_path.h"
#include "cad2sg/render/cull.h"
#include "cad2sg/render/errors.h"
#include "cad2sg/render/synthetic_scenes.h"

using namespace cad2sg;
using namespace cad2sg::render;

namespace {

const Scene& tree_scene() {
    static const Scene s = make_tree_scene(100000);
    return s;
}

// view: 0 = orbit (all in view), 1 = zoom halfway (planes cut the hierarchy), 2 = zoom end.
Camera view_of(const Scene& s, int view) {
    const Aabb b = s.world_bounds[0];
    if (view == 0) return with_clip_planes(CameraPath::orbit(b, {0, 1, 0}).frame(3, 10), b);
    const CameraPath z = CameraPath::zoom(b, {0, 1, 0});
    return with_clip_planes(z.frame(view == 1 ? 5 : 9, 10), b);
}

void run_traversal(benchmark::State& state, const std::string& spec) {
    const Scene& s = tree_scene();
    CullPipeline p = make_pipeline(spec);
    p.prepare(s);
    const FrameContext f = FrameContext::make(s, view_of(s, int(state.range(0))), 1024, 768);
    std::vector<uint32_t> visible;
    visible.reserve(s.node_count());
    CullCounters cc;
    uint64_t visited = 0;
    for (auto _ : state) {
        visible.clear();
        p.cull(f, visible, cc);
        visited += cc.nodes_visited;
        benchmark::DoNotOptimize(visible.data());
    }
    state.counters["visited/frame"] = double(cc.nodes_visited);
    state.counters["visible/frame"] = double(visible.size());
    state.counters["s/visited"] =
        benchmark::Counter(double(visited), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_Traversal_None(benchmark::State& st) { run_traversal(st, "none"); }
void BM_Traversal_Vfc(benchmark::State& st) { run_traversal(st, "vfc"); }
void BM_Traversal_VfcBackface(benchmark::State& st) { run_traversal(st, "vfc,backface"); }
void BM_Traversal_VfcContribution(benchmark::State& st) { run_traversal(st, "vfc,contribution:4"); }
BENCHMARK(BM_Traversal_None)->Arg(0)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Traversal_Vfc)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Traversal_VfcBackface)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Traversal_VfcContribution)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// The worst case for plane masks: every node is tested against all 6 planes (each node's
// box straddles a plane is impossible to build in a tree, so disable masks by putting the
// camera so that most boxes intersect some plane: zoom halfway, above). Also a flat scene.
void BM_Traversal_Vfc_Flat(benchmark::State& state) {
    static const Scene flat = [] {
        SceneBuilder b;
        const int m = int(b.add_mesh(make_box_mesh({0.8, 0.8, 0.8})));
        for (int k = 0; k < 100000; ++k)
            b.add_node(0, NodeKind::Geometry, "p",
                       glm::translate(glm::dmat4(1.0), glm::dvec3(k % 47, (k / 47) % 47, k / (47 * 47))), m);
        return b.build();
    }();
    CullPipeline p = make_pipeline("vfc");
    const FrameContext f = FrameContext::make(flat, view_of(flat, int(state.range(0))), 1024, 768);
    std::vector<uint32_t> visible;
    CullCounters cc;
    uint64_t visited = 0;
    for (auto _ : state) {
        visible.clear();
        p.cull(f, visible, cc);
        visited += cc.nodes_visited;
        benchmark::DoNotOptimize(visible.data());
    }
    state.counters["visited/frame"] = double(cc.nodes_visited);
    state.counters["visible/frame"] = double(visible.size());
    state.counters["s/visited"] =
        benchmark::Counter(double(visited), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_Traversal_Vfc_Flat)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// Whole frames: none vs vfc on the orbit path (everything in view), alternating the two
// configurations `rounds` times and keeping each one's best mean (llvmpipe shares the cores
// with everything else on the machine).
void render_comparison(int frames, int width, int height) {
    const Scene s = make_parts_scene(2000);
    const CameraPath path = CameraPath::orbit(s.world_bounds[0], {0, 1, 0});
    BenchOptions o;
    o.width = width;
    o.height = height;
    o.frames = frames;
    o.warmup_frames = 2;
    const int rounds = 3;
    double best_none = 1e300, best_vfc = 1e300;
    double cull_none = 0, cull_vfc = 0;
    std::string gl;
    fmt::print("\nWhole frames, synthetic:parts:2000 ({} nodes), orbit path (all in view), {}x{}, {} frames\n",
               s.node_count(), width, height, frames);
    fmt::print("{:<6} {:<6} {:>10} {:>9} {:>9} {:>9} {:>8} {:>10}\n", "round", "cull", "frame_ms", "stddev", "min",
               "max", "fps", "cull_ms");
    for (int r = 0; r < rounds; ++r) {
        for (const char* c : {"none", "vfc"}) {
            o.culls = {c};
            BenchResult res;
            try {
                res = run_bench(s, path, o);
            } catch (const RenderError& e) {
                fmt::print("rendering unavailable: {}\n", e.what());
                return;
            }
            gl = res.gl_description;
            const BenchRun& run = res.runs[0];
            fmt::print("{:<6} {:<6} {:>10.3f} {:>9.3f} {:>9.3f} {:>9.3f} {:>8.1f} {:>10.4f}\n", r, c, run.wall_ms.mean,
                       run.wall_ms.stddev, run.wall_ms.min, run.wall_ms.max, 1000.0 / run.wall_ms.mean,
                       run.cull_ms.mean);
            if (std::strcmp(c, "none") == 0) {
                best_none = std::min(best_none, run.wall_ms.mean);
                cull_none = run.cull_ms.mean;
            } else {
                best_vfc = std::min(best_vfc, run.wall_ms.mean);
                cull_vfc = run.cull_ms.mean;
            }
        }
    }
    fmt::print("GL: {}\n", gl);
    fmt::print("best mean frame: none {:.3f} ms, vfc {:.3f} ms -> vfc/none = {:.3f} (target <= 1.03); "
               "traversal none {:.4f} ms, vfc {:.4f} ms\n",
               best_none, best_vfc, best_vfc / best_none, cull_none, cull_vfc);
}

}  // namespace

int main(int argc, char** argv) {
    bool render = true;
    int frames = 60, width = 1024, height = 768;
    std::vector<char*> args;
    for (int i = 0; i < argc; ++i) {
        if (std::strcmp(argv[i], "--no-render") == 0) {
            render = false;
        } else if (std::strcmp(argv[i], "--frames") == 0 && i + 1 < argc) {
            frames = std::max(1, std::atoi(argv[++i]));
        } else if (std::strcmp(argv[i], "--size") == 0 && i + 1 < argc) {
            std::sscanf(argv[++i], "%dx%d", &width, &height);
        } else {
            args.push_back(argv[i]);
        }
    }
    int n = int(args.size());
    benchmark::Initialize(&n, args.data());
    fmt::print("Traversal + culling on synthetic:tree:100000 ({} nodes), rendering off, one thread.\n"
               "Arg: 0 = orbit view (all in view), 1 = zoom halfway, 2 = zoom end\n",
               tree_scene().node_count());
    benchmark::RunSpecifiedBenchmarks();
    benchmark::Shutdown();
    if (render) render_comparison(frames, width, height);
    return 0;
}
