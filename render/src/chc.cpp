// CHC++: coherent hierarchical culling revisited (Mattausch, Bittner, Wimmer, Eurographics
// 2008), on the frame runner (issue 12 section 2, "beyond the thesis").
//
// What is kept from the paper, and how it maps onto Frame:
//  * previous-frame visibility per node (vis_stamp_: the run in which the node was last found
//    visible; a visible leaf pulls visibility up to its ancestors);
//  * a front-to-back traversal (a priority queue on the nearest box distance, thesis 4.5);
//  * previously visible interior nodes are traversed without a query; previously visible
//    leaves are drawn at once and, when their re-query is due, wait in the v-queue (paper
//    4.2: "batching of previously visible nodes"); the v-queue is issued as a batch of single
//    queries right before its leaves are drawn (the queries see what lies in front of them;
//    their answers only decide the next frame), when it holds kVQueueBatch leaves, before
//    the i-queue is issued and when the traversal is otherwise done: one flush of the draw
//    list per batch instead of one per leaf;
//  * the re-query is randomized and grows with the node's visible history (paper 4.4, the
//    "randomized" assumed-visible interval): a leaf found visible by k queries in a row
//    is asked again after 1, 2, 3-4, 5-8, then 8-16 frames (TemporalCoherence::spread, by a
//    hash like `tc`), so a leaf that just became visible is asked again on the next frame, and
//    one visible for long stretches costs a query every 8-16 frames; intervals of 3 frames
//    or more end on every 4th frame (kQueryRunPeriod: where nothing is occluded, 3 of 4
//    frames issue no query at all);
//  * previously invisible nodes wait in the i-queue and are issued as multiqueries
//    (Frame::issue_test_group) sized by the paper's cost model (chc_multiquery_sizes); a
//    multiquery that answers visible is split into single queries;
//  * results are consumed when ready (the test's non-blocking ready(): GL_QUERY_RESULT_AVAILABLE
//    for oq/oqany), and waited for only when nothing else is left to do. `chc++:sync` instead
//    waits for each i-queue batch right after issuing it: on llvmpipe the "GPU" is the same
//    CPU, so waiting costs little, while late results let far nodes be tested against a depth
//    buffer still missing the near nodes that wait in the queue (measured: bigcity walk,
//    docs/benchmarks-occlusion.md);
//  * tight bounds = the node's own (inflated) box.
// Conservative: a node is skipped only when its own query (against a prefix of this frame's
// drawing) says occluded; every node found visible is drawn in the same frame, so the image
// equals --cull none. The kept state is a hint only (no world data is cached), so a moving
// scene (FrameRunner::scene_moved) needs nothing from this traversal.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "cad2sg/graph/errors.h"
#include "cad2sg/render/chc.h"
#include "cad2sg/render/frame_runner.h"
#include "cad2sg/render/temporal_coherence.h"
#include "front_to_back.h"
#include "occlusion_techniques.h"

namespace cad2sg::render {

double chc_stay_invisible_probability(int frames_invisible) {
    return 0.99 - 0.7 * std::exp(-double(std::max(1, frames_invisible)));
}

void chc_multiquery_sizes(std::span<const double> p, std::vector<uint32_t>& sizes, uint32_t max_group) {
    size_t k = 0;
    max_group = std::max<uint32_t>(1, max_group);
    while (k < p.size()) {
        double stay = 1.0, best = -1.0;
        uint32_t best_n = 1;
        for (uint32_t n = 1; n <= max_group && k + n <= p.size(); ++n) {
            stay *= p[k + n - 1];
            const double value = double(n) / (1.0 + (1.0 - stay) * double(n));
            if (value > best) {
                best = value;
                best_n = n;
            }
        }
        sizes.push_back(best_n);
        k += best_n;
    }
}

namespace {

class ChcTraversal final : public Traversal {
public:
    explicit ChcTraversal(bool sync) : sync_(sync) {}
    std::string name() const override { return sync_ ? "chc++:sync" : "chc++"; }
    void prepare(const Scene& s) override {
        const size_t n = s.node_count();
        vis_stamp_.assign(n, 0);
        next_query_.assign(n, 0);
        inv_frames_.assign(n, 1);
        vis_run_.assign(n, 0);
        run_ = 1;
        scene_ = &s;
        gathered_.fill(0);
        quiet_runs_ = 0;
        quiet_until_ = 0;
    }

    /// `auto` ran another side the frame before: its drawn parts (and their ancestors) become
    /// the previous frame's visible set, as if this traversal had found them (paper 4.1's
    /// previous-frame visibility), each resumed leaf with the history of two visible answers:
    /// its re-query comes due 1-4 runs later (spread by a hash, like `tc`), its next interval
    /// is 3-4 frames. (Due all on the next run with no history, f1anim's ~900 resumed leaves
    /// were queried together and then again in lockstep 1 and 2 frames later: 100-186 ms frames
    /// against 20-35 ms of the fixed chc++ run.) Nodes not in the set keep stamps older than the
    /// last run: previously invisible, queried (i-queue). A hint only: a stale leaf is drawn for
    /// at most 3 frames before its query, the image cannot change.
    void resume(std::span<const uint32_t> last_drawn) override {
        if (!scene_ || vis_stamp_.size() != scene_->node_count()) return;
        begin_run();
        for (const uint32_t p : last_drawn) {
            if (p >= vis_stamp_.size()) continue;
            mark_visible(*scene_, p);
            next_query_[p] = cur_ + TemporalCoherence::spread(p, cur_, 1, TemporalCoherence::kMaxSkip);
            vis_run_[p] = 2;
        }
    }

    /// A new run (a frame, or the resumed state's frame): its number, and its query-run slot
    /// emptied for the re-queries gathered from now on (next_query_run).
    void begin_run() {
        cur_ = ++run_;
        gathered_[size_t(cur_ % int64_t(gathered_.size()))] = 0;
    }

    void run(Frame& fr) override {
        const Scene& s = fr.scene();
        if (s.node_count() == 0) return;
        if (vis_stamp_.size() != s.node_count()) prepare(s);
        begin_run();
        f2b_.clear();
        iq_.clear();
        queue_.clear();
        groups_.clear();
        vq_.clear();
        qhead_ = 0;
        invisible_pending_ = 0;
        occluded_run_ = 0;
        // Quiet (kQuietMax): re-queries of visible leaves wait for the quiet interval's end,
        // then at most kGatherMax of them go on that run.
        requery_budget_ = quiet_runs_ == 0 ? std::numeric_limits<uint32_t>::max()
                                           : (cur_ >= quiet_until_ ? kGatherMax : 0u);
        const uint64_t tests0 = fr.stats().queries;
        f2b_.push(TraversalEntry::root(fr));
        for (;;) {
            // Results that are ready; wait for one only when nothing else is left.
            bool polled = false;
            while (qhead_ < queue_.size()) {
                const bool idle = f2b_.empty() && iq_.empty() && vq_.empty();
                // Only the answers of invisible nodes decide this frame (a visible leaf's decides
                // the next one, its part is drawn already): with none outstanding, no poll.
                if (!idle && invisible_pending_ == 0) break;
                if (!idle && !polled) {
                    // Polling is not free: on llvmpipe an unfinished query's availability check
                    // flushes the GL's command stream (llvmpipe_get_query_result), which cuts
                    // the draws into small scenes. Poll every kPollEvery visited nodes only.
                    if (++since_poll_ < kPollEvery) break;
                    since_poll_ = 0;
                    polled = true;
                }
                if (!idle && !fr.test_ready(queue_[qhead_].ticket)) break;
                // About to block on a result with nothing else to do: hand the GL every draw
                // kept so far first (the leaves of the last v-queue batch), so it renders them
                // while we wait instead of after (measured on synthetic:parts:60, nothing
                // occluded: docs/pay-only.md).
                if (idle) fr.flush();
                const Pending q = queue_[qhead_++];
                handle(fr, q);
            }
            if (!f2b_.empty()) {
                const Entry e = f2b_.pop();
                visit(fr, e);
                if (vq_.size() >= kVQueueBatch) issue_visible(fr);
                if (iq_.size() >= kIQueueBatch) {
                    issue_visible(fr);
                    issue_invisible(fr);
                    if (sync_) drain(fr);
                }
                continue;
            }
            if (!vq_.empty()) {
                issue_visible(fr);
                continue;
            }
            if (!iq_.empty()) {
                issue_invisible(fr);
                continue;
            }
            if (qhead_ >= queue_.size()) break;
        }
        // A run whose tests found nothing occluded: the next quiet interval is 4, 8, then
        // kQuietMax runs; an occluded answer ends it.
        if (occluded_run_ > 0) {
            quiet_runs_ = 0;
            quiet_until_ = 0;
        } else if (fr.stats().queries > tests0) {
            quiet_runs_ = std::min(quiet_runs_ + 1, 16);
            if (cur_ >= quiet_until_)
                quiet_until_ = cur_ + std::min<int64_t>(int64_t(4) << std::min(quiet_runs_ - 1, 8), kQuietMax);
        }
    }

private:
    /// Issue the i-queue when it holds this many nodes. Measured on bigcity's walk (800x600,
    /// llvmpipe, shared machine): 16 beat 64 (fewer far nodes tested against a depth buffer
    /// that lacks the near nodes still waiting in the queue).
    static constexpr size_t kIQueueBatch = 16;
    /// Visited nodes between two readiness polls. Measured on picker, 800x600, orbit, llvmpipe
    /// (shared machine), CPU outside draws and waits per frame: polling at every node 26 ms,
    /// every 16 nodes 20 ms, every 64 7 ms, never (wait at the end) 3.5 ms.
    static constexpr int kPollEvery = 64;
    /// The cap of a visible leaf's re-query interval (paper 4.4: assumed visible for a number of
    /// frames, the start randomized), reached after 4-5 visible answers in a row (the interval
    /// doubles with the visible history, next_query_run: a leaf just seen is asked again on the
    /// next frame; growing by one frame per answer, 63 frames of synthetic:parts:60 still asked
    /// 9 queries per frame, doubling 5). It was the 2-4 frames of the thesis's `tc` (5.4): on a path where
    /// nothing is occluded (synthetic:parts:60) every leaf was then re-queried every ~3 frames,
    /// 20 queries in each frame, chc++ 1.46x vfc on the quiet machine; 8-16 frames cut that to
    /// a few per frame (docs/pay-only.md). A leaf that becomes hidden after such a long
    /// visible stretch is drawn for at most that many frames more (the image cannot change).
    static constexpr int kMinAssumedVisible = 8;
    static constexpr int kMaxAssumedVisible = 16;
    /// Re-query intervals of kGatherFrom frames or more end on runs that are multiples of this: on llvmpipe a frame
    /// with any query pays a fixed cost (the queries' state changes, the draw list cut before
    /// the v-queue, the wait for the last answer): measured on synthetic:parts:60, frames with
    /// 1-11 queries 1.07-1.14x vfc's frame on the same path frame, frames without 0.96-0.98x.
    /// With the leaves' long intervals spread over every frame, 38 of 50 frames had queries;
    /// gathered on every 4th run, the other 3 of 4 have none once every leaf has a long visible
    /// history. A departure from the paper's fully randomized spread, which still spreads the
    /// leaves over the query runs; the short intervals of leaves just found visible (1-2
    /// frames) are not gathered.
    static constexpr int64_t kQueryRunPeriod = 4;
    /// Intervals from this length on are gathered on query runs: with only the 8-16-frame
    /// intervals gathered, the ~15 frames in which the leaves' histories grow still had
    /// queries on almost every frame (a 20-frame benchmark saw mostly query frames).
    static constexpr int64_t kGatherFrom = 3;
    /// At most this many re-queries are gathered on one query run; the rest keep their spread
    /// run. Where few leaves are visible the fixed cost of a frame with queries dominates and
    /// all of them gather; where many are (f1anim: ~900 visible leaves) gathering them all
    /// made every 4th frame a burst of ~300 queries, 125-200 ms against 20-30 ms between
    /// (measured, shared machine): the burst the paper's randomized spread is there to avoid.
    static constexpr uint32_t kGatherMax = 32;
    /// Quiet stretches (like odt's quiet frames, docs/pay-only.md): after a run whose tests all
    /// answered visible, the visible leaves' re-queries that come due wait 4, then 8, then up to
    /// kQuietMax runs, and the run that ends the wait takes at most kGatherMax of them (the rest
    /// wait for the next such run). On llvmpipe a frame with 25-35 re-queries cost 4-5x a frame
    /// without (synthetic:parts:60, nothing occluded, quiet machine: 8-10 ms against 1.8 ms),
    /// so with re-queries gathered on every 4th run chc++ stayed 1.14x vfc frame by frame.
    /// Only the re-queries of leaves drawn anyway wait: previously invisible nodes are tested
    /// every run, so nothing that shows is missed; a leaf that becomes hidden in a quiet stretch
    /// is drawn for at most kQuietMax runs more. Any occluded answer ends the stretch.
    static constexpr int64_t kQuietMax = 16;
    /// Issue the v-queue (previously visible leaves due for a re-query) at this many leaves.
    static constexpr size_t kVQueueBatch = 16;
    using Entry = TraversalEntry;  ///< state: inherited (f2b_) / handed down (iq_, groups_)
    enum class Kind : uint8_t { VisibleLeaf, Invisible };
    struct Pending {
        TestTicket ticket = 0;
        Kind kind = Kind::Invisible;
        uint32_t first = 0, count = 0;  ///< VisibleLeaf: first = node; Invisible: range of groups_
    };
    static bool is_part(const Scene& s, uint32_t n) { return s.kind[n] == NodeKind::Geometry && s.mesh[n] >= 0; }
    [[nodiscard]] bool was_visible(uint32_t n) const { return vis_stamp_[n] == cur_ - 1; }

    /// Marks `n` visible this frame and pulls visibility up to its ancestors.
    void mark_visible(const Scene& s, uint32_t n) {
        for (int64_t a = n; a >= 0 && vis_stamp_[size_t(a)] != cur_; a = s.parent[size_t(a)]) vis_stamp_[size_t(a)] = cur_;
        inv_frames_[n] = 0;
    }

    /// A node known visible: its part is drawn (and marked), its children pushed.
    void traverse(Frame& fr, const Entry& e) {
        const Scene& s = fr.scene();
        if (is_part(s, e.node)) {
            fr.draw(e.node);
            mark_visible(s, e.node);
        }
        const uint32_t end = e.node + s.subtree_size[e.node];
        Entry ch;
        std::copy_n(e.state, CullPipeline::kMaxStages, ch.state);
        for (uint32_t c = e.node + 1; c < end; c += s.subtree_size[c]) {
            ch.node = c;
            ch.dist = fr.nearest_distance(c);
            f2b_.push(ch);
        }
    }

    void visit(Frame& fr, const Entry& in) {
        const Scene& s = fr.scene();
        Entry e = in;
        if (!fr.cull_stages(in.node, in.state, e.state)) return;
        const uint32_t n = e.node;
        const bool leaf = s.subtree_size[n] == 1;
        if (was_visible(n) && !leaf) {  // previously visible interior node: no query
            traverse(fr, e);
            return;
        }
        // Visible leaf whose re-query is not due, or due but deferred by a quiet stretch.
        if (was_visible(n) && (next_query_[n] > cur_ || requery_budget_ == 0)) {
            traverse(fr, e);
            if (!is_part(s, n)) mark_visible(s, n);
            return;
        }
        const Verdict v = fr.avoid(n);
        if (v != Verdict::Unknown) {
            fr.report(n, v == Verdict::Visible, false);
            if (v == Verdict::Visible) {
                if (!is_part(s, n) && leaf) mark_visible(s, n);
                traverse(fr, e);
            }
            return;
        }
        if (was_visible(n)) {
            // Visible leaf, re-query due: to the v-queue; its query goes before the leaf is
            // drawn (drawn, its own depth would pass any query of its box).
            if (requery_budget_ != std::numeric_limits<uint32_t>::max()) --requery_budget_;
            vq_.push_back(n);
            return;
        }
        iq_.push_back(e);
    }

    /// Issues the v-queue's queries (one flush for the batch), then draws its leaves.
    void issue_visible(Frame& fr) {
        if (vq_.empty()) return;
        fr.flush();  // the queries must see every part drawn so far
        for (const uint32_t n : vq_) {
            Pending q;
            q.kind = Kind::VisibleLeaf;
            q.first = n;
            q.ticket = fr.issue_test(n);
            queue_.push_back(q);
        }
        for (const uint32_t n : vq_)
            if (is_part(fr.scene(), n)) fr.draw(n);
        vq_.clear();
    }

    /// The run in which a leaf just found visible by its query is asked again. After k visible
    /// answers in a row the interval is 1, 2, 3-4, 5-8, then kMinAssumedVisible-kMaxAssumedVisible
    /// (doubling with the visible history, each step spread by a hash so that leaves found
    /// visible together do not come due together); an interval of kGatherFrom frames or more
    /// ends on a query run (kQueryRunPeriod) unless kGatherMax leaves wait for that run already.
    int64_t next_query_run(uint32_t n) {
        vis_run_[n] = std::min(vis_run_[n] + 1, 1 << 20);
        const int k = std::min(vis_run_[n], 20);
        int64_t iv = k <= 1 ? 1 : TemporalCoherence::spread(n, cur_, (1 << (k - 2)) + 1, 1 << (k - 1));
        iv = std::min<int64_t>(iv, TemporalCoherence::spread(n, cur_, kMinAssumedVisible, kMaxAssumedVisible));
        if (iv < kGatherFrom) return cur_ + iv;
        const int64_t gathered = (cur_ + iv + kQueryRunPeriod - 1) / kQueryRunPeriod * kQueryRunPeriod;
        uint32_t& on_run = gathered_[size_t(gathered % int64_t(gathered_.size()))];
        if (on_run >= kGatherMax) return cur_ + iv;  // that query run is full: spread as the paper does
        ++on_run;
        return gathered;
    }

    /// Issues the i-queue as multiqueries (paper 4.3), nodes invisible longest first.
    void issue_invisible(Frame& fr) {
        fr.flush();  // the queries must see every part drawn so far
        std::stable_sort(iq_.begin(), iq_.end(),
                         [&](const Entry& a, const Entry& b) { return inv_frames_[a.node] > inv_frames_[b.node]; });
        probs_.clear();
        for (const Entry& e : iq_) probs_.push_back(chc_stay_invisible_probability(inv_frames_[e.node]));
        sizes_.clear();
        const bool groups = fr.test()->supports_groups();
        if (groups)
            chc_multiquery_sizes(probs_, sizes_);
        else
            sizes_.assign(iq_.size(), 1);
        size_t k = 0;
        for (const uint32_t sz : sizes_) {
            Pending q;
            q.kind = Kind::Invisible;
            q.first = uint32_t(groups_.size());
            q.count = sz;
            ids_.clear();
            for (uint32_t j = 0; j < sz; ++j) {
                groups_.push_back(iq_[k + j]);
                ids_.push_back(iq_[k + j].node);
            }
            q.ticket = sz == 1 ? fr.issue_test(ids_[0]) : fr.issue_test_group(ids_);
            queue_.push_back(q);
            ++invisible_pending_;
            k += sz;
        }
        ++fr.stats().batches;
        iq_.clear();
    }

    /// Consumes every issued result (waiting), in issue order.
    void drain(Frame& fr) {
        while (qhead_ < queue_.size()) {
            const Pending q = queue_[qhead_++];
            handle(fr, q);
        }
    }

    void handle(Frame& fr, const Pending& q) {
        const Scene& s = fr.scene();
        if (q.kind == Kind::Invisible) --invisible_pending_;
        const bool visible = fr.test_visible(q.ticket);
        if (!visible) ++occluded_run_;
        if (q.kind == Kind::VisibleLeaf) {
            fr.report(q.first, visible, true);
            if (visible) {
                mark_visible(s, q.first);
                next_query_[q.first] = next_query_run(q.first);
            } else {
                vis_run_[q.first] = 0;
            }
            return;
        }
        if (!visible) {
            for (uint32_t j = 0; j < q.count; ++j) {
                const uint32_t n = groups_[q.first + j].node;
                fr.report(n, false, true);
                inv_frames_[n] = std::min(inv_frames_[n] + 1, 1 << 20);
                vis_run_[n] = 0;
            }
            return;
        }
        if (q.count == 1) {
            const Entry e = groups_[q.first];
            fr.report(e.node, true, true);
            vis_run_[e.node] = 0;
            next_query_[e.node] = next_query_run(e.node);
            if (s.subtree_size[e.node] == 1 && !is_part(s, e.node)) mark_visible(s, e.node);
            traverse(fr, e);
            return;
        }
        // A multiquery answered visible: query its nodes one by one (paper 4.3).
        fr.flush();
        for (uint32_t j = 0; j < q.count; ++j) {
            Pending one;
            one.kind = Kind::Invisible;
            one.first = q.first + j;
            one.count = 1;
            one.ticket = fr.issue_test(groups_[q.first + j].node);
            queue_.push_back(one);
            ++invisible_pending_;
        }
    }

    const Scene* scene_ = nullptr;  ///< the scene of prepare()
    bool sync_;  ///< chc++:sync: wait for each i-queue batch's results before going on
    std::vector<int64_t> vis_stamp_, next_query_;
    std::vector<int> inv_frames_;
    std::vector<int> vis_run_;  ///< visible query results in a row (a leaf's visible history)
    int64_t run_ = 1, cur_ = 1;
    FrontToBackQueue f2b_;
    std::vector<Entry> iq_, groups_;
    std::vector<uint32_t> vq_;  ///< v-queue: previously visible leaves due for a re-query
    std::vector<Pending> queue_;
    size_t qhead_ = 0;
    int since_poll_ = 0;
    size_t invisible_pending_ = 0;  ///< issued queries of kind Invisible not handled yet
    uint32_t occluded_run_ = 0;     ///< answers "occluded" in this run
    int quiet_runs_ = 0;            ///< runs in a row whose tests found nothing occluded
    int64_t quiet_until_ = 0;       ///< while quiet: visible leaves' re-queries wait for this run
    uint32_t requery_budget_ = 0;   ///< re-queries of visible leaves this run may still issue
    /// Leaves gathered on each of the next query runs (slot = run % size, longer than any
    /// interval; a slot is cleared when its run starts: a count only, stale entries of leaves
    /// asked earlier just gather fewer).
    std::array<uint32_t, 64> gathered_{};
    std::vector<double> probs_;
    std::vector<uint32_t> sizes_, ids_;
};

}  // namespace

std::unique_ptr<Traversal> make_chc_traversal() { return std::make_unique<ChcTraversal>(false); }

void add_chc_technique(std::vector<Technique>& t) {
    Technique c;
    c.name = "chc++";
    c.kind = Technique::Kind::Traversal;
    c.needs_gl = true;
    c.needs_test = true;
    c.help = "chc++[:sync] CHC++ (Mattausch et al. 2008): last frame's visibility, asynchronous queries, "
             "multiqueries of invisible nodes, randomized re-query; :sync waits for each batch of invisible "
             "nodes (faster on llvmpipe); test oq:0 unless oqany/oq:N is given";
    c.make_traversal = [](const std::string& arg, const TechniqueEnv&) -> std::unique_ptr<Traversal> {
        if (!arg.empty() && arg != "sync") throw UsageError("--cull: 'chc++' takes no ':' argument but ':sync'");
        return std::make_unique<ChcTraversal>(arg == "sync");
    };
    t.push_back(std::move(c));
}

}  // namespace cad2sg::render
