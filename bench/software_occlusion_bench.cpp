// Cost per operation of the CPU occlusion building blocks at the thesis's chapter 5 resolution
// (1140 x 755): OccupancyMap (thesis 5.2), SoftwareDepthBuffer (5.3), DepthReadback (4.2, with
// the GL fetch replaced by a copy from memory). Random boxes around the origin seen from a
// camera 12 m away; each benchmark reports ns per box. A table, not a test.
//   build/bench/software_occlusion_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <glm/glm.hpp>

#include <random>
#include <vector>

#include "cad2sg/render/camera.h"
#include "cad2sg/render/depth_readback.h"
#include "cad2sg/render/occupancy_map.h"
#include "cad2sg/render/screen_box.h"
#include "cad2sg/render/software_depth_buffer.h"

using namespace cad2sg;
using namespace cad2sg::render;

namespace {

constexpr int W = 1140, H = 755;

struct Setup {
    glm::dmat4 clip_from_world{1.0};
    std::vector<Aabb> boxes;
    std::vector<ScreenBox> screen;
    std::vector<float> depth;  // a synthetic depth image: a wall at window depth 0.9 on the left

    explicit Setup(double half_size) {
        Camera c;
        c.eye = {0, 0, 12};
        c.target = {0, 0, 0};
        c.fov_y_deg = 60;
        c.near_clip = 0.5;
        c.far_clip = 60;
        clip_from_world = projection_matrix(c, double(W) / H) * view_matrix(c);
        std::mt19937 rng(3);
        std::uniform_real_distribution<double> p(-5, 5), h(0.2 * half_size, half_size);
        for (int i = 0; i < 4096; ++i) {
            Aabb b;
            const glm::dvec3 ctr{p(rng), p(rng), p(rng)}, hs{h(rng), h(rng), h(rng)};
            b.extend(ctr - hs);
            b.extend(ctr + hs);
            boxes.push_back(b);
            screen.push_back(project_box(b, clip_from_world, W, H));
        }
        depth.assign(size_t(W) * H, 1.0f);
        for (int y = 0; y < H; ++y)
            for (int x = 0; x < W / 2; ++x) depth[size_t(y) * W + x] = 0.9f;
    }
};

const Setup& setup(int64_t size_class) {
    static const Setup small(0.1), large(1.0);
    return size_class == 0 ? small : large;
}

void BM_OccupancyMapTouchesUnset(benchmark::State& st) {
    const Setup& s = setup(st.range(0));
    OccupancyMap om(W, H);
    for (size_t i = 0; i < s.screen.size(); i += 2) om.set(s.screen[i]);
    size_t i = 0, hits = 0;
    for (auto _ : st) {
        hits += om.touches_unset(s.screen[i]);
        i = (i + 1) & 4095;
    }
    benchmark::DoNotOptimize(hits);
}
BENCHMARK(BM_OccupancyMapTouchesUnset)->Arg(0)->Arg(1);

void BM_OccupancyMapSet(benchmark::State& st) {
    const Setup& s = setup(st.range(0));
    OccupancyMap om(W, H);
    size_t i = 0;
    for (auto _ : st) {
        om.set(s.screen[i]);
        i = (i + 1) & 4095;
        if (!i) om.clear();
    }
    benchmark::DoNotOptimize(om.words());
}
BENCHMARK(BM_OccupancyMapSet)->Arg(0)->Arg(1);

void BM_SoftwareDepthBufferInsert(benchmark::State& st) {
    const Setup& s = setup(st.range(0));
    SoftwareDepthBuffer sdb(W, H);
    size_t i = 0;
    for (auto _ : st) {
        benchmark::DoNotOptimize(sdb.insert_occluded(s.boxes[i], s.clip_from_world));
        i = (i + 1) & 4095;
        if (!i) sdb.clear();
    }
}
BENCHMARK(BM_SoftwareDepthBufferInsert)->Arg(0)->Arg(1);

void BM_SoftwareDepthBufferTest(benchmark::State& st) {
    const Setup& s = setup(st.range(0));
    SoftwareDepthBuffer sdb(W, H);
    for (size_t i = 0; i < s.boxes.size(); i += 4) sdb.insert_occluded(s.boxes[i], s.clip_from_world);
    size_t i = 0, hits = 0;
    for (auto _ : st) {
        hits += sdb.occluded(s.screen[i]);
        i = (i + 1) & 4095;
    }
    benchmark::DoNotOptimize(hits);
}
BENCHMARK(BM_SoftwareDepthBufferTest)->Arg(0)->Arg(1);

/// The read-back test with every tile already fetched (the steady state within a frame).
void BM_DepthReadbackTest(benchmark::State& st) {
    const Setup& s = setup(st.range(0));
    DepthReadback zr(W, H, [&](int x, int y, int w, int h, float* dst) {
        for (int j = 0; j < h; ++j)
            for (int k = 0; k < w; ++k) dst[j * w + k] = s.depth[size_t(y + j) * W + x + k];
    });
    zr.begin_frame();
    ScreenBox all;
    all.x0 = 0, all.y0 = 0, all.x1 = W, all.y1 = H, all.visible = true;
    zr.on_drawn(all);
    size_t i = 0, vis = 0;
    int64_t pixels = 0;
    for (auto _ : st) {
        const auto r = zr.test(s.boxes[i], s.clip_from_world);
        vis += r.visible;
        pixels += r.pixels_tested;
        i = (i + 1) & 4095;
    }
    st.counters["pixels/test"] = benchmark::Counter(double(pixels) / double(st.iterations()));
    st.counters["visible"] = benchmark::Counter(double(vis) / double(st.iterations()));
    st.counters["fetches"] = benchmark::Counter(double(zr.total_fetches()));
}
BENCHMARK(BM_DepthReadbackTest)->Arg(0)->Arg(1);

}  // namespace

BENCHMARK_MAIN();
