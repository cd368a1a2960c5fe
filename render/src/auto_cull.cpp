// `--cull auto`: occlusion work only where it pays (issue 15, "Pay only for what the scene
// needs"). A Traversal with two sides that decides, frame by frame, from what it measured in the
// frames before, whether occlusion tests pay:
//  * the plain side: the pre-order traversal with the immediate stages only (with `vfc` in the
//    spec: view-frustum culling); it starts no test and so begins no GL query object;
//  * the occlusion side: the occlusion-driven traversal (thesis chapter 6, Listings 6.1-6.3;
//    `auto`) or the front-to-back traversal with a test per node (thesis 4.5; `auto:f2b`), with
//    the spec's occlusion test (oq:0 unless one is given) and its avoidance stages.
//
// The rule (AutoCullPolicy, auto_cull.h), in the spirit of the thesis's adaptive max_tests
// (6.4): the current side's cost follows its frames, the other side is probed every few frames
// (4 to 32), r = cost(occlusion) / cost(plain) of two probes in a row beyond a 5 % band changes
// the side, and an occlusion frame that found nothing occluded sends auto to the plain side
// at once. The cost of a frame = the owner's wall time of it, clear to glFinish, when the owner
// reports one (bench: FrameRunner::frame_done); else the CPU time of the side's traversal, its
// draws and queries and a glFinish after them (so the GPU's work counts: llvmpipe rasterizes
// asynchronously). That glFinish costs the CPU/GPU overlap of a frame (the viewer); measured
// on bench, it made the plain side 6-29 % slower than vfc on 6-8 ms frames, hence frame_done.
// Probing costs at most 1/kMaxInterval of the difference between the sides in a steady stretch
// (about 3 % where one side is twice as fast, plus a confirming probe per change); see docs/pay-only.md for the measurements.
//
// Conservative as its sides: both draw every part a conservative test cannot prove hidden, and
// the renderer's draw order depends only on the node and the camera, so the image is the one of
// --cull none (tests: AutoCull.* in render/tests/auto_cull_test.cpp, e2e pay_only_f1anim_play).
#include "cad2sg/render/auto_cull.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>

#include "cad2sg/graph/errors.h"
#include "cad2sg/render/frame_runner.h"
#include "cad2sg/render/renderer.h"
#include "occlusion_techniques.h"

namespace cad2sg::render {
namespace {

using Clock = std::chrono::steady_clock;

class AutoCullTraversal final : public Traversal {
public:
    AutoCullTraversal(std::unique_ptr<Traversal> occlusion, std::string name)
        : plain_(make_preorder_traversal()), occlusion_(std::move(occlusion)), name_(std::move(name)) {}

    std::string name() const override { return name_; }
    void prepare(const Scene& s) override {
        plain_->prepare(s);
        occlusion_->prepare(s);
        policy_ = AutoCullPolicy{};
        owner_times_ = waiting_ = false;
    }

    void run(Frame& fr) override {
        // Without a test the occlusion side would test nothing: the policy keeps to Plain.
        const AutoCullPolicy::Choice c = policy_.next(fr.has_test());
        FrameStats& st = fr.stats();
        const uint64_t occluded0 = st.queries_occluded, saved0 = saved(st);

        const auto t0 = Clock::now();
        (c.side == AutoCullPolicy::Plain ? plain_ : occlusion_)->run(fr);
        const bool found_nothing =
            c.side == AutoCullPolicy::Occlusion && st.queries_occluded == occluded0 && saved(st) == saved0;
        st.auto_side = c.side;
        st.auto_probe = c.probe;
        st.auto_ratio = policy_.ratio();
        if (owner_times_) {  // the cost arrives with frame_done, no extra synchronization
            last_ = c;
            last_nothing_ = found_nothing;
            waiting_ = true;
            return;
        }
        // No owner's frame time (yet): time the side and a glFinish here.
        fr.flush();
        if (fr.renderer()) {
            const auto t1 = Clock::now();
            gl_finish();
            st.finish_ms += std::chrono::duration<double, std::milli>(Clock::now() - t1).count();
        }
        const double cost = std::max(1e-6, std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        policy_.learn(c, cost, found_nothing);
        waiting_ = false;
    }

    void frame_done(double wall_ms) override {
        owner_times_ = true;
        if (waiting_) policy_.learn(last_, std::max(1e-6, wall_ms), last_nothing_);
        waiting_ = false;
    }

private:
    static uint64_t saved(const FrameStats& st) {
        uint64_t n = 0;
        for (uint64_t v : st.saved) n += v;
        return n;
    }
    std::unique_ptr<Traversal> plain_, occlusion_;
    std::string name_;
    AutoCullPolicy policy_;
    bool owner_times_ = false;  ///< frame_done was called: the owner measures every frame
    bool waiting_ = false;      ///< last_ waits for its frame_done
    AutoCullPolicy::Choice last_;
    bool last_nothing_ = false;
};

}  // namespace

AutoCullPolicy::Choice AutoCullPolicy::next(bool can_occlude) const {
    if (!can_occlude) return {Plain, false};
    if (frames_ == 1 || confirm_ || since_probe_ >= interval_) return {current_ == Plain ? Occlusion : Plain, true};
    return {current_, false};
}

double AutoCullPolicy::current_cost() const {
    // Median of the current side's last (up to) 3 frames: one frame slowed by a shared
    // machine does not make the other side look cheaper.
    double v[3];
    const int n = std::min(recent_n_, 3);
    std::copy_n(recent_, n, v);
    std::sort(v, v + n);
    return n == 0 ? -1.0 : (n == 2 ? 0.5 * (v[0] + v[1]) : v[n / 2]);
}

void AutoCullPolicy::learn(Choice c, double cost_ms, bool found_nothing) {
    ++frames_;
    const bool nothing = c.side == Occlusion && found_nothing;
    bool beyond = false;  // this probe's R is outside the band, against the current side
    if (!c.probe) {
        recent_[recent_n_++ % 3] = cost_ms;
        ++since_probe_;
    } else {
        since_probe_ = 0;
        const double cur = current_cost();
        if (cur > 0.0) {
            const double r = c.side == Occlusion ? cost_ms / cur : cur / cost_ms;
            ratio_ = ratio_ < 0.0 ? r : 0.5 * (ratio_ + r);
            beyond = current_ == Plain ? r < 1.0 - kHysteresis : r > 1.0 + kHysteresis;
        }
    }
    if (nothing) ratio_ = std::max(ratio_, 1.0 + kHysteresis);
    // A change needs two probes in a row beyond the band (the second confirms the first);
    // an occlusion frame that found nothing changes at once.
    bool change = false;
    if (nothing) {
        change = current_ == Occlusion;
        confirm_ = false;
    } else if (c.probe) {
        change = beyond && confirm_;
        confirm_ = beyond && !confirm_;
    }
    if (change) {
        current_ = current_ == Plain ? Occlusion : Plain;
        interval_ = kMinInterval;
        since_probe_ = 0;
        recent_n_ = 0;
        if (c.side == current_) recent_[recent_n_++] = cost_ms;  // the probe was the new side
    } else if (c.probe && !confirm_) {
        interval_ = std::min(kMaxInterval, 2 * interval_);
    }
}

void add_auto_technique(std::vector<Technique>& t) {
    Technique a;
    a.name = "auto";
    a.kind = Technique::Kind::Traversal;
    a.needs_gl = true;
    a.needs_test = true;
    a.help = "auto[:f2b] occlusion tests only where they pay: per frame the plain traversal or odt "
             "(f2b), chosen from the measured cost of both, probed now and then (docs/pay-only.md)";
    a.make_traversal = [](const std::string& arg, const TechniqueEnv&) -> std::unique_ptr<Traversal> {
        if (arg.empty()) return std::make_unique<AutoCullTraversal>(make_occlusion_driven_traversal(), "auto");
        if (arg == "f2b") return std::make_unique<AutoCullTraversal>(make_front_to_back_traversal(), "auto:f2b");
        throw UsageError(fmt::format("--cull: 'auto:{}' is not known (auto or auto:f2b)", arg));
    };
    t.push_back(std::move(a));
}

}  // namespace cad2sg::render
