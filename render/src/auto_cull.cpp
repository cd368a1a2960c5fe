// `--cull auto`: occlusion work only where it pays (issue 15, "Pay only for what the scene
// needs"). A Traversal with up to four sides that decides, frame by frame, from what it measured
// in the frames before, which one pays:
//  * the plain side: the pre-order traversal with the immediate stages only (with `vfc` in the
//    spec: view-frustum culling); it starts no test and so begins no GL query object;
//  * the occlusion side: the occlusion-driven traversal (thesis chapter 6, Listings 6.1-6.3;
//    `auto`) or the front-to-back traversal with a test per node (thesis 4.5; `auto:f2b`), with
//    the spec's occlusion test (oq:0 unless one is given) and its avoidance stages;
//  * the Hi-Z side: two-phase Hi-Z (hiz.cpp; no GL query, a depth read-back and a pyramid;
//    measured 2.2x odt on bigcity's walk, 0.56x on the picker); `auto:nohiz` leaves it out;
//  * the CHC++ side (chc.cpp, with the spec's test; the best fixed mode on moving f1anim,
//    quiet machine: 17.2 ms against Hi-Z's 20.7 and vfc's 27.5); `auto:nochc` and `auto:nohiz`
//    leave it out. Its kept state (previous-frame visibility) is resumed on switch-in.
//
// The rule (AutoCullPolicy, auto_cull.h), in the spirit of the thesis's adaptive max_tests
// (6.4): the current side's cost follows its frames, each other side is probed every few frames
// (4 to 32, up to 128 for a side far more expensive) for up to two frames, the second of which
// (no switch-in cost) changes the side when it beats the current side beyond a 5 % band, and a
// frame of the current non-plain side that found nothing occluded sends auto to the plain side
// at once. On the plain side an occlusion-potential gate (OcclusionPotential: the share of the
// frustum's parts whose screen box lies, tile by tile, behind nearer boxes) holds every probe
// back while that share is below kGateShare: where nothing can be hidden auto runs vfc's work
// and begins no GL query object. The cost of a frame = the
// owner's wall time of it, clear to glFinish, when the owner reports one (bench:
// FrameRunner::frame_done); else the CPU time of the side's traversal, its draws and queries and
// a glFinish after them (so the GPU's work counts: llvmpipe rasterizes asynchronously). That
// glFinish costs the CPU/GPU overlap of a frame (the viewer); measured on bench, it made the
// plain side 6-29 % slower than vfc on 6-8 ms frames, hence frame_done.
// A culling side that did not run the last culling frame is resumed (Traversal::resume) with the
// parts that frame drew: Hi-Z's phase 1 then draws the current visible set, not the one of its
// last probe (a hint only: Hi-Z tests everything phase 1 did not draw); CHC++ takes them as
// the previous frame's visible set, each due for a re-query. A plain frame's set is
// not used (everything in the frustum: measured on bigcity's walk, Hi-Z after a vfc probe drew
// 6,000 parts). See docs/pay-only.md.
//
// Conservative as its sides: each draws every part a conservative test cannot prove hidden, and
// the renderer's draw order depends only on the node and the camera, so the image is the one of
// --cull none (tests: AutoCull.* in render/tests/auto_cull_test.cpp, e2e pay_only_f1anim_play).
#include "cad2sg/render/auto_cull.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>

#include "cad2sg/graph/errors.h"
#include "cad2sg/render/frame_runner.h"
#include "cad2sg/render/renderer.h"
#include "occlusion_techniques.h"

namespace cad2sg::render {
namespace {

using Clock = std::chrono::steady_clock;

class AutoCullTraversal final : public Traversal {
public:
    AutoCullTraversal(std::unique_ptr<Traversal> occlusion, std::unique_ptr<Traversal> hiz, std::unique_ptr<Traversal> chc,
                      std::string name)
        : name_(std::move(name)), with_hiz_(hiz != nullptr), with_chc_(chc != nullptr) {
        sides_[AutoCullPolicy::Plain] = make_preorder_traversal();
        sides_[AutoCullPolicy::Occlusion] = std::move(occlusion);
        sides_[AutoCullPolicy::Hiz] = std::move(hiz);
        sides_[AutoCullPolicy::Chc] = std::move(chc);
    }

    std::string name() const override { return name_; }
    void prepare(const Scene& s) override {
        for (auto& t : sides_)
            if (t) t->prepare(s);
        policy_ = AutoCullPolicy(with_hiz_, with_chc_);
        owner_times_ = waiting_ = false;
        gate_open_ = true;
        last_occl_side_ = -1;
        last_occl_drawn_.clear();
    }

    void run(Frame& fr) override {
        // Without a test the occlusion side would test nothing: the policy keeps to Plain.
        const AutoCullPolicy::Choice c = policy_.next(fr.has_test(), gate_open_);
        FrameStats& st = fr.stats();
        const uint64_t occluded0 = st.queries_occluded, saved0 = saved(st);

        const auto t0 = Clock::now();
        Traversal& side = *sides_[size_t(c.side)];
        // Resume a culling side with the set of the last frame that culled by occlusion (a
        // plain frame's set is everything in the frustum: after a plain probe, a side keeps
        // its own state, one frame old).
        const bool culls = c.side != AutoCullPolicy::Plain;
        if (culls && last_occl_side_ >= 0 && last_occl_side_ != c.side) side.resume(last_occl_drawn_);
        side.run(fr);
        if (culls) {
            last_occl_side_ = c.side;
            last_occl_drawn_.assign(fr.drawn().begin(), fr.drawn().end());
        } else if (fr.has_test()) {
            gate(fr);
        }
        const bool found_nothing =
            c.side != AutoCullPolicy::Plain && st.queries_occluded == occluded0 && saved(st) == saved0;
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
    /// The occlusion-potential gate (OcclusionPotential, auto_cull.h) on a plain frame's parts
    /// (every part in the frustum): opens for the next frame when their occludable share
    /// reaches kGateShare. Timed into the frame's auto_gate_ms (and so into its cost).
    void gate(Frame& fr) {
        const auto t0 = Clock::now();
        boxes_.clear();
        occluder_.clear();
        for (const uint32_t p : fr.drawn()) {
            boxes_.push_back(fr.screen_box(p));
            occluder_.push_back(fr.is_transparent(p) ? 0 : 1);
        }
        const double share = potential_.share(boxes_, occluder_, fr.context().width, fr.context().height);
        gate_open_ = share >= AutoCullPolicy::kGateShare;
        FrameStats& st = fr.stats();
        st.auto_occludable = share;
        st.auto_gate_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    }
    static uint64_t saved(const FrameStats& st) {
        uint64_t n = 0;
        for (uint64_t v : st.saved) n += v;
        return n;
    }
    std::array<std::unique_ptr<Traversal>, AutoCullPolicy::kSides> sides_;
    std::string name_;
    bool with_hiz_, with_chc_;
    AutoCullPolicy policy_{true, true};
    bool owner_times_ = false;  ///< frame_done was called: the owner measures every frame
    bool waiting_ = false;      ///< last_ waits for its frame_done
    AutoCullPolicy::Choice last_;
    bool last_nothing_ = false;
    int last_occl_side_ = -1;                ///< the non-plain side that ran last
    std::vector<uint32_t> last_occl_drawn_;  ///< the parts it drew
    OcclusionPotential potential_;
    bool gate_open_ = true;  ///< the last plain frame's occludable share reached kGateShare
    std::vector<ScreenBox> boxes_;
    std::vector<uint8_t> occluder_;
};

}  // namespace

void OcclusionPotential::reset(int width, int height) {
    width_ = std::max(width, 1);
    height_ = std::max(height, 1);
    tw_ = (width_ + kColumns - 1) / kColumns;
    th_ = (height_ + kRows - 1) / kRows;
    cols_ = (width_ + tw_ - 1) / tw_;
    rows_ = (height_ + th_ - 1) / th_;
    nearest_.assign(size_t(cols_) * size_t(rows_), 2.0);
}

void OcclusionPotential::add_occluder(const ScreenBox& b) {
    if (!b.visible || nearest_.empty()) return;
    // The tiles the rectangle covers wholly: tile c spans [c tw, min((c + 1) tw, W)).
    const int c0 = int(std::ceil(b.min.x / tw_)), r0 = int(std::ceil(b.min.y / th_));
    const int c1 = b.max.x >= width_ ? cols_ : std::min(cols_, int(std::floor(b.max.x / tw_)));
    const int r1 = b.max.y >= height_ ? rows_ : std::min(rows_, int(std::floor(b.max.y / th_)));
    for (int r = std::max(r0, 0); r < r1; ++r) {
        double* row = nearest_.data() + size_t(r) * size_t(cols_);
        for (int c = std::max(c0, 0); c < c1; ++c) row[c] = std::min(row[c], b.min_depth);
    }
}

bool OcclusionPotential::occludable(const ScreenBox& b) const {
    if (!b.visible || !(b.min_depth > 0.0) || nearest_.empty()) return false;
    // The tiles the box touches (its pixel range), every one behind a nearer occluder.
    const int c0 = std::clamp(b.x0 / tw_, 0, cols_ - 1), c1 = std::clamp((b.x1 - 1) / tw_, 0, cols_ - 1);
    const int r0 = std::clamp(b.y0 / th_, 0, rows_ - 1), r1 = std::clamp((b.y1 - 1) / th_, 0, rows_ - 1);
    for (int r = r0; r <= r1; ++r) {
        const double* row = nearest_.data() + size_t(r) * size_t(cols_);
        for (int c = c0; c <= c1; ++c)
            if (!(row[c] < b.min_depth)) return false;
    }
    return true;
}

double OcclusionPotential::share(const std::vector<ScreenBox>& boxes, const std::vector<uint8_t>& occluder, int width,
                                 int height) {
    reset(width, height);
    for (size_t k = 0; k < boxes.size(); ++k)
        if (occluder.empty() || occluder[k]) add_occluder(boxes[k]);
    size_t n = 0, hidden = 0;
    for (const ScreenBox& b : boxes) {
        if (!b.visible) continue;
        ++n;
        hidden += occludable(b);
    }
    return n ? double(hidden) / double(n) : 0.0;
}

AutoCullPolicy::AutoCullPolicy(bool with_hiz, bool with_chc) {
    enabled_ = {true, true, with_hiz, with_chc};
    ratio_.fill(-1.0);
    interval_.fill(kMinInterval);
    last_probe_.fill(std::numeric_limits<int64_t>::min() / 2);  // never probed: due at once
    seen_cost_.fill(-1.0);
}

AutoCullPolicy::Choice AutoCullPolicy::next(bool can_occlude, bool occludable) const {
    if (!can_occlude) return {Plain, false};
    if (second_ >= 0) return {Side(second_), true};
    if (recent_n_ == 0) return {current_, false};  // the current side's cost is not known yet
    // The gate: nothing in the frustum can be hidden, no occlusion side can pay; the due probes
    // wait until the gate opens (a side never probed stays due).
    if (current_ == Plain && !occludable) return {Plain, false};
    // kUndercut: a side last seen well under the current side's recent cost is probed now.
    const double cur = current_cost();
    int under = -1;
    for (int k = 0; k < kSides; ++k) {
        const size_t u = size_t(k);
        if (k == current_ || !enabled_[u] || seen_cost_[u] <= 0.0 || frames_ - last_probe_[u] < kMinInterval) continue;
        if (seen_cost_[u] < kUndercut * cur && (under < 0 || seen_cost_[u] < seen_cost_[size_t(under)])) under = k;
    }
    if (under >= 0) return {Side(under), true};
    int best = -1;
    for (int k = 0; k < kSides; ++k) {
        if (k == current_ || !enabled_[size_t(k)] || frames_ - last_probe_[size_t(k)] < interval_[size_t(k)]) continue;
        if (best < 0 || last_probe_[size_t(k)] < last_probe_[size_t(best)]) best = k;
    }
    return best < 0 ? Choice{current_, false} : Choice{Side(best), true};
}

double AutoCullPolicy::ratio() const {
    double r = -1.0;
    for (int k = 0; k < kSides; ++k)
        if (k != current_ && ratio_[size_t(k)] >= 0.0 && (r < 0.0 || ratio_[size_t(k)] < r)) r = ratio_[size_t(k)];
    return r;
}

double AutoCullPolicy::current_cost() const {
    // Median of the current side's last (up to) 3 frames: one frame slowed by a shared
    // machine does not make another side look cheaper.
    const int n = std::min(recent_n_, 3);
    if (n == 0) return -1.0;
    if (n == 1) return recent_[0];
    if (n == 2) return 0.5 * (recent_[0] + recent_[1]);
    const double a = recent_[0], b = recent_[1], c = recent_[2];
    return std::max(std::min(a, b), std::min(std::max(a, b), c));  // the median of three
}

void AutoCullPolicy::change_to(Side k, double cost_ms) {
    const double cur = current_cost();
    const Side old = current_;
    current_ = k;
    seen_cost_[size_t(old)] = cost_ms > 0.0 ? cur : -1.0;  // left for k (or found nothing)
    seen_cost_[size_t(k)] = -1.0;
    // Every other side's r is carried over to the new current side: r'(j) = r(j) * cost(old) /
    // cost(new) (both measured on adjacent frames), and the side is next probed after the
    // interval that r' asks for, at least kMinInterval frames after the change (not at once:
    // measured on bigcity's walk, a vfc probe right after a change to hiz cost a 136 ms frame
    // for nothing; and with four sides, probing all three again 4 frames after each change
    // made half of f1anim's 20 frames probes). A side never probed stays due at once.
    const double scale = cur > 0.0 && cost_ms > 0.0 ? cur / cost_ms : -1.0;

    if (scale > 0.0) ratio_[size_t(old)] = scale;
    if (cost_ms <= 0.0) ratio_[size_t(old)] = std::max(ratio_[size_t(old)], 1.0 + kHysteresis);  // found nothing
    for (int j = 0; j < kSides; ++j) {
        const size_t u = size_t(j);
        if (j == int(k) || (j != int(old) && last_probe_[u] <= std::numeric_limits<int64_t>::min() / 2)) continue;
        if (j != int(old)) ratio_[u] = scale > 0.0 && ratio_[u] >= 0.0 ? ratio_[u] * scale : -1.0;
        interval_[u] = std::max(kMinInterval, costly_interval(ratio_[u]));
        last_probe_[u] = frames_;
    }
    ratio_[size_t(k)] = -1.0;
    cap_untrusted_plain();
    second_ = -1;
    recent_n_ = 0;
    if (cost_ms > 0.0) recent_[recent_n_++] = cost_ms;  // the probe was the new side
}

void AutoCullPolicy::cap_untrusted_plain() {
    // The plain side runs the run's first frames, which are slow for every side (measured,
    // f1anim's animation under load: timed frames 0-2 of every configuration 3-15x frames 3-19):
    // a plain cost from there, carried over at r = 5.3, kept vfc unprobed for 86 frames while
    // CHC++ ran at 1.3-1.4x vfc. Until plain has run after the first kTrustAfter frames, its next
    // probe is at most 2 kMinInterval frames away. Not where plain is costlier than any slow
    // start explains (r >= kSlowStart; picker: vfc 40x odt, a 330 ms frame for nothing).
    if (!plain_trusted_ && ratio_[Plain] < kSlowStart)
        interval_[Plain] = std::min(interval_[Plain], 2 * kMinInterval);
}

int AutoCullPolicy::costly_interval(double r) {
    return r > 1.0 ? int(std::min<double>(kMaxCostlyInterval, std::ceil((r - 1.0) / kProbeBudget))) : 0;
}

void AutoCullPolicy::confirm_choice(size_t k) {
    // The choice is confirmed against k: probe k more rarely, the more expensive it is.
    int iv = std::min(kMaxInterval, 2 * interval_[k]);
    iv = std::max(iv, costly_interval(ratio_[k]));
    interval_[k] = iv;
    cap_untrusted_plain();
}

void AutoCullPolicy::learn(Choice c, double cost_ms, bool found_nothing) {
    ++frames_;
    if (c.side == Plain && frames_ > kTrustAfter) plain_trusted_ = true;
    const bool nothing = c.side != Plain && found_nothing;
    if (!c.probe) {
        // The very first frame pays the one-time costs of the GL and the runner (measured on
        // f1anim: plain's first frame 2-4x its next ones, which made every probe look cheap
        // and, carried over, kept vfc unprobed): not a cost of the side.
        if (frames_ == 1) return;
        recent_[recent_n_++ % 3] = cost_ms;
        // The current non-plain side paid for its tests and found nothing: plain at once.
        if (nothing && current_ != Plain && enabled_[Plain]) change_to(Plain, -1.0);
        return;
    }
    const size_t k = size_t(c.side);
    const bool cold = last_probe_[k] <= std::numeric_limits<int64_t>::min() / 2;  // never ran before
    last_probe_[k] = frames_;
    // The probe's cheaper frame (a shared machine only adds time); none when it found nothing.
    seen_cost_[k] = nothing ? -1.0 : (second_ == int(k) && first_cost_ > 0.0 ? std::min(cost_ms, first_cost_) : cost_ms);
    const double cur = current_cost();
    const double r = cur > 0.0 ? cost_ms / cur : -1.0;
    if (r >= 0.0) ratio_[k] = r;
    if (second_ == int(k)) {  // the deciding frame: k ran the frame before, no switch-in paid
        second_ = -1;
        // A shared machine only ever adds time to a frame: the cheaper of the probe's two frames
        // is the better estimate of k. For a side with kept state (whose first frame may lie
        // above the band) it decides; for every side it bounds the next probe's interval, so
        // one slowed frame does not push k's next probe (r - 1) / kProbeBudget frames away
        // (measured, picker orbit under load: Hi-Z's probe frames 17 and 63 ms against odt's
        // 33, Hi-Z rejected for 80 frames while it was the best fixed mode).
        const double r_min = r >= 0.0 && first_r_ >= 0.0 ? std::min(r, first_r_) : r;
        const bool keeps_state = c.side == Hiz || c.side == Chc;
        const double r_decide = keeps_state ? r_min : r;
        if (r_decide >= 0.0 && r_decide < 1.0 - kHysteresis && !nothing) {
            // The new side's first cost: the frame r_decide came from (picker under load: Hi-Z
            // taken on its 14 ms frame but costed at its slowed 35 ms one made CHC++, 17-20 ms,
            // look cheaper).
            change_to(c.side, keeps_state && first_cost_ > 0.0 ? std::min(cost_ms, first_cost_) : cost_ms);
            return;
        }
        if (r_min >= 0.0) ratio_[k] = r_min;
        confirm_choice(k);
        return;
    }
    // The first frame of the probe paid the switch-in (a side never run: its one-time costs; a
    // side with kept state: its resumed state): it only rejects such a side when far too costly
    // (or when it found nothing occluded); else the next frame decides. A side without kept
    // state (plain, odt) changes only after two frames in a row below the band.
    const bool keeps_state = c.side == Hiz || c.side == Chc;
    if (!nothing && cold && r >= kColdReject) {  // beyond any one-time cost measured
        interval_[k] = kMaxInterval;
        return;
    }
    if (!nothing && (cold || (r >= 0.0 && r < (keeps_state ? kRecheck : 1.0 - kHysteresis)))) {
        second_ = int(k);
        first_r_ = r;
        first_cost_ = cost_ms;
        return;
    }
    confirm_choice(k);
}

void add_auto_technique(std::vector<Technique>& t) {
    Technique a;
    a.name = "auto";
    a.kind = Technique::Kind::Traversal;
    a.needs_gl = true;
    a.needs_test = true;
    a.help = "auto[:f2b|:nochc|:nohiz] occlusion work only where it pays: per frame the plain traversal, odt "
             "(f2b), hiz or chc++, chosen from the measured cost of each, the others probed now and then (not while "
             "too few parts in the frustum lie behind nearer ones); nochc "
             "leaves chc++ out, nohiz both hiz and chc++ (docs/pay-only.md)";
    a.make_traversal = [](const std::string& arg, const TechniqueEnv& env) -> std::unique_ptr<Traversal> {
        if (arg.empty())
            return std::make_unique<AutoCullTraversal>(make_occlusion_driven_traversal(), make_hiz_traversal(env.renderer),
                                                       make_chc_traversal(), "auto");
        if (arg == "f2b")
            return std::make_unique<AutoCullTraversal>(make_front_to_back_traversal(), make_hiz_traversal(env.renderer),
                                                       make_chc_traversal(), "auto:f2b");
        if (arg == "nochc")
            return std::make_unique<AutoCullTraversal>(make_occlusion_driven_traversal(), make_hiz_traversal(env.renderer),
                                                       nullptr, "auto:nochc");
        if (arg == "nohiz")
            return std::make_unique<AutoCullTraversal>(make_occlusion_driven_traversal(), nullptr, nullptr, "auto:nohiz");
        throw UsageError(fmt::format("--cull: 'auto:{}' is not known (auto, auto:f2b, auto:nochc or auto:nohiz)", arg));
    };
    t.push_back(std::move(a));
}

}  // namespace cad2sg::render
