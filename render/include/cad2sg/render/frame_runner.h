#pragma once
/// The frame runner: one frame loop for `bench`, `view` and `depth` that can cull while it
/// draws (issue 12 section 1; DESIGN.md section 2 "How the renderer holds the stack").
///
/// A frame is run by three kinds of parts, composed from a `--cull` spec by the registry
/// (make_runner):
///  * the immediate stages of CullPipeline (vfc, backface, contribution) answer at once;
///  * a **Traversal** decides the order in which nodes are visited and when drawing happens
///    (pre-order; front-to-back by the nearest box point, thesis 4.5; the occlusion-driven
///    traversal of chapter 6; CHC++; Hi-Z; the oracle);
///  * an **OcclusionTest** answers "is this box hidden by what has been drawn?" now or later
///    (hardware queries, stencil, depth read-back, ...), and **QueryAvoidance** stages answer
///    from cheaper state before a test is spent (occupancy map, software depth buffer,
///    temporal coherence; thesis chapter 5).
/// All of them talk to the frame through `Frame`: the per-frame screen-box cache, the queue
/// of parts to draw, the after-draw hook, the tests with their statistics.
///
/// Conventions: node ids are the Scene's pre-order ids; "part" = a Geometry node with a mesh.
/// Every traversal must be iterative (no recursion over the graph).
#include <glm/glm.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "cad2sg/graph/scene.h"
#include "cad2sg/render/cull.h"
#include "cad2sg/render/frame_stats.h"
#include "cad2sg/render/screen_box.h"

namespace cad2sg::render {

class SceneRenderer;
class Frame;

/// What a query-avoidance stage or a test says about a box.
enum class Verdict : uint8_t { Unknown, Visible, Occluded };

/// A ticket for a started occlusion test, valid during the frame that issued it.
using TestTicket = uint32_t;

/// "Is this box hidden by what has been drawn so far?" (thesis chapters 3-4).
class OcclusionTest {
public:
    virtual ~OcclusionTest() = default;
    /// As on the command line: "oq:0", "oqany", "stencil", "zread".
    [[nodiscard]] virtual std::string name() const = 0;
    /// False for tests that may call a box occluded although a pixel of it shows (oq:N > 0).
    [[nodiscard]] virtual bool conservative() const = 0;
    virtual void prepare(const Scene& s) { (void)s; }
    virtual void begin_frame(Frame& fr) { (void)fr; }
    /// Starts the test of `box` (world coordinates, already inflated by Frame::issue_test).
    /// Synchronous tests answer here and remember the answer under the ticket.
    [[nodiscard]] virtual TestTicket issue(Frame& fr, const Aabb& box) = 0;
    /// Starts one test over several boxes, visible when any is (a multiquery, CHC++).
    /// The default issues them one by one and needs visible() to OR them: not supported.
    [[nodiscard]] virtual bool supports_groups() const { return false; }
    [[nodiscard]] virtual TestTicket issue_group(Frame& fr, std::span<const Aabb> boxes) {
        (void)fr;
        (void)boxes;
        return 0;
    }
    /// True when the test can draw oriented boxes (hardware queries): Frame then hands it a
    /// node's oriented box where that is tighter than its world AABB (Frame::query_obb).
    [[nodiscard]] virtual bool supports_oriented() const { return false; }
    /// One test over `boxes` (one box or a multiquery), when supports_oriented().
    [[nodiscard]] virtual TestTicket issue_oriented(Frame& fr, std::span<const OrientedBox> boxes) {
        (void)fr;
        (void)boxes;
        return 0;
    }
    /// True when visible() would not wait (asynchronous queries).
    [[nodiscard]] virtual bool ready(Frame& fr, TestTicket t) {
        (void)fr;
        (void)t;
        return true;
    }
    /// The answer; waits for it if needed (the wait is timed by Frame::test_visible).
    [[nodiscard]] virtual bool visible(Frame& fr, TestTicket t) = 0;
    /// After-draw hook: `part` has just been drawn (the depth read-back invalidates tiles).
    virtual void on_drawn(Frame& fr, uint32_t part) {
        (void)fr;
        (void)part;
    }
};

/// Answers a box's visibility from cheaper state before a test is spent (thesis chapter 5).
class QueryAvoidance {
public:
    virtual ~QueryAvoidance() = default;
    [[nodiscard]] virtual std::string name() const = 0;
    [[nodiscard]] virtual bool conservative() const = 0;
    virtual void prepare(const Scene& s) { (void)s; }
    virtual void begin_frame(Frame& fr) { (void)fr; }
    /// Visible / Occluded saves the test (counted in FrameStats::saved for this stage);
    /// Unknown passes the node on to the next stage and finally to the test.
    [[nodiscard]] virtual Verdict pre_test(Frame& fr, uint32_t node) = 0;
    /// The result of a test this stage did not avoid (or of a free answer, `tested` false).
    virtual void on_result(Frame& fr, uint32_t node, bool visible, bool tested) {
        (void)fr;
        (void)node;
        (void)visible;
        (void)tested;
    }
    /// After-draw hook: `part` has just been drawn (the occupancy map sets its tiles here).
    virtual void on_drawn(Frame& fr, uint32_t part) {
        (void)fr;
        (void)part;
    }
    virtual void end_frame(Frame& fr) { (void)fr; }
};

/// Decides the visiting order and when to draw; runs one frame through `Frame`.
class Traversal {
public:
    virtual ~Traversal() = default;
    /// "preorder", "f2b", "odt", "oracle", ...
    [[nodiscard]] virtual std::string name() const = 0;
    virtual void prepare(const Scene& s) { (void)s; }
    /// Visits the frame's nodes, calls Frame::draw for every part it keeps. The runner
    /// flushes and ends the frame after run() returns.
    virtual void run(Frame& fr) = 0;
    /// The owner's wall time of the frame run() just drew (clear to glFinish, ms), when the
    /// owner measures one (bench); `auto` learns its costs from it instead of a glFinish.
    virtual void frame_done(double wall_ms) { (void)wall_ms; }
    /// Called by a traversal that runs others frame by frame (`auto`) before this one runs
    /// after frames it did not run: `last_drawn` = the parts the previous frame drew (a hint
    /// for traversals that keep last frame's visibility: hiz, chc++; the image must not
    /// depend on it).
    virtual void resume(std::span<const uint32_t> last_drawn) { (void)last_drawn; }
};

/// What a traversal, a test or an avoidance stage sees of the frame being run.
class Frame {
public:
    [[nodiscard]] const FrameContext& context() const { return *ctx_; }
    [[nodiscard]] const Scene& scene() const { return *ctx_->scene; }
    /// Null when culling only (bench --no-render): draws are then only counted.
    [[nodiscard]] SceneRenderer* renderer() const { return renderer_; }
    [[nodiscard]] FrameStats& stats() { return *stats_; }
    [[nodiscard]] int index() const { return ctx_->frame; }

    // --- Immediate stages (CullPipeline): state words are handed from parent to children.
    [[nodiscard]] size_t stage_count() const { return pipeline_->size(); }
    /// The root's state words (stage_count() of them).
    void root_states(uint32_t* out) const;
    /// Runs the immediate stages on `node`; false = culled.
    [[nodiscard]] bool cull_stages(uint32_t node, const uint32_t* inherited, uint32_t* handed_down);

    // --- The per-frame caches shared by every stage.
    /// Screen box of node's world box, projected once per frame (screen_box.h).
    [[nodiscard]] const ScreenBox& screen_box(uint32_t node);
    /// Distance from the eye to the nearest point of the node's world box (0 inside): the
    /// priority of the front-to-back traversals (thesis 4.5, 6.3).
    [[nodiscard]] double nearest_distance(uint32_t node) const;
    /// True when the node's (inflated) query box crosses the near plane or holds the eye:
    /// then it is visible without a test (a box drawn there would be clipped).
    [[nodiscard]] bool needs_no_test(uint32_t node);

    // --- Drawing.
    /// Queues a part for drawing (draws nothing yet); a part queued twice is drawn once.
    void draw(uint32_t part);
    /// Draws the queued parts (in the order queued, sorted inside the batch by the renderer)
    /// and runs the after-draw hooks of every avoidance stage on each.
    void flush();
    [[nodiscard]] bool has_pending() const { return !pending_.empty(); }
    /// Parts drawn (or queued) this frame, in order.
    [[nodiscard]] const std::vector<uint32_t>& drawn() const { return drawn_; }
    [[nodiscard]] bool was_drawn(uint32_t part) const { return drawn_stamp_[part] == stamp_; }
    /// True when the part has a transparent primitive: it is drawn last and never occludes
    /// (no occupancy bits, no depth for queries).
    [[nodiscard]] bool is_transparent(uint32_t part) const;

    // --- Occlusion tests and their avoidance.
    [[nodiscard]] bool has_test() const { return test_ != nullptr; }
    [[nodiscard]] OcclusionTest* test() const { return test_; }
    /// Asks the avoidance stages in order; the first definite answer is counted as saved.
    [[nodiscard]] Verdict avoid(uint32_t node);
    /// Starts the test of `node`'s box (inflated, inflate_query_box). The caller flushes
    /// first when the test must see the parts queued so far. Counts a query.
    [[nodiscard]] TestTicket issue_test(uint32_t node);
    /// One test over several nodes' boxes (multiquery), when the test supports groups.
    [[nodiscard]] TestTicket issue_test_group(std::span<const uint32_t> nodes);
    [[nodiscard]] bool test_ready(TestTicket t);
    /// The test's answer (timed as query_wait_ms); counted as a visible or occluded result.
    [[nodiscard]] bool test_visible(TestTicket t);
    /// Tells the avoidance stages what became of `node` (after a test or a free answer).
    void report(uint32_t node, bool visible, bool tested);
    /// The query box of `node` (inflated) for this frame's camera.
    [[nodiscard]] Aabb query_box(uint32_t node) const;
    /// The node's own box under its world matrix, inflated (inflate_query_obb), when that has
    /// under kObbVolumeShare of the volume of `aabb` (the node's query_box; a rotated node);
    /// false otherwise (axis-aligned nodes keep their world AABB, and their results do not
    /// change; their test costs no inversion).
    [[nodiscard]] bool query_obb(uint32_t node, const Aabb& aabb, OrientedBox& out) const;
    static constexpr double kObbVolumeShare = 0.8;

private:
    friend class FrameRunner;
    const FrameContext* ctx_ = nullptr;
    SceneRenderer* renderer_ = nullptr;
    FrameStats* stats_ = nullptr;
    CullPipeline* pipeline_ = nullptr;
    CullCounters counters_;
    uint32_t root_[CullPipeline::kMaxStages]{};
    OcclusionTest* test_ = nullptr;
    std::vector<QueryAvoidance*> avoid_;
    const std::vector<double>* origin_spread_ = nullptr;
    std::vector<ScreenBox> boxes_;
    std::vector<uint32_t> box_stamp_, drawn_stamp_;
    uint32_t stamp_ = 0;
    std::vector<uint32_t> pending_, drawn_;
    std::vector<Aabb> group_boxes_;
    std::vector<OrientedBox> group_obbs_;
};

/// What a technique's factory gets: the renderer (null when culling only) and settings.
struct TechniqueEnv {
    SceneRenderer* renderer = nullptr;
    bool gl_face_culling = true;
};

/// A name the `--cull` spec knows. Exactly one factory is set, by kind.
struct Technique {
    enum class Kind : uint8_t { Stage, Test, Avoidance, Traversal };
    std::string name;  ///< before an optional ":ARG"
    Kind kind = Kind::Stage;
    bool needs_gl = false;    ///< refused with --no-render
    bool needs_test = false;  ///< traversals: uses an OcclusionTest (oq:0 when none is given)
    bool forbids_test = false;  ///< traversals that test nothing (oracle)
    std::string help;         ///< one line for --help
    /// Factories must not touch GL: validate_cull_spec calls them with an empty env to check
    /// the argument (throw UsageError for a bad one).
    std::function<std::unique_ptr<OcclusionTest>(const std::string& arg, const TechniqueEnv&)> make_test;
    std::function<std::unique_ptr<QueryAvoidance>(const std::string& arg, const TechniqueEnv&)> make_avoidance;
    std::function<std::unique_ptr<Traversal>(const std::string& arg, const TechniqueEnv&)> make_traversal;
};

/// Every technique `--cull` knows (built-ins first). Further techniques are added by name in
/// register_builtin_techniques (frame_runner.cpp), one line each.
[[nodiscard]] const std::vector<Technique>& techniques();
/// The `--help` text of `--cull`: the names and the valid combinations.
[[nodiscard]] std::string cull_spec_help();

/// Runs frames of one `--cull` configuration.
class FrameRunner {
public:
    /// Parses `spec` ("none" or a comma list; see cull_spec_help) and builds its parts.
    /// `renderer` null = cull only. Throws UsageError for an unknown, repeated or invalid
    /// combination, and for a GL technique without a renderer.
    FrameRunner(const Scene& s, SceneRenderer* renderer, const std::string& spec, bool gl_face_culling = true);
    ~FrameRunner();
    FrameRunner(const FrameRunner&) = delete;
    FrameRunner& operator=(const FrameRunner&) = delete;

    /// The normalized spec ("none", "vfc,oq:0", ...).
    [[nodiscard]] const std::string& name() const { return name_; }
    /// The immediate stages' names (FrameStats::culled follows them).
    [[nodiscard]] std::vector<std::string> stage_names() const { return pipeline_.stage_names(); }
    /// The avoidance stages' names (FrameStats::saved follows them).
    [[nodiscard]] std::vector<std::string> avoidance_names() const;
    [[nodiscard]] std::string traversal_name() const;
    [[nodiscard]] std::string test_name() const;
    [[nodiscard]] bool conservative() const;

    /// Runs one frame seen from `f.camera` into the framebuffer bound now (begin frame,
    /// traversal, flush, end frame; no glFinish). Returns the frame's statistics (times are
    /// CPU times; the caller adds the wall time including glFinish).
    FrameStats run(const FrameContext& f);
    /// Tells the traversal the wall time of the frame run() just drew (see Traversal::frame_done).
    void frame_done(double wall_ms) { traversal_->frame_done(wall_ms); }
    /// Nodes moved between frames (a moving scene): `roots` are the subtrees whose world data
    /// were recomputed, `ancestors` the nodes refitted above them (DirtyPathUpdater's
    /// last_roots / last_ancestors). Refreshes every cache of world data (query-box inflation,
    /// the immediate stages' per-node matrices). Costs the moved subtrees and their ancestors'
    /// children only; a static scene never calls it.
    void scene_moved(std::span<const uint32_t> roots, std::span<const uint32_t> ancestors);
    /// The parts drawn by the last run, in drawing order.
    [[nodiscard]] const std::vector<uint32_t>& drawn() const { return frame_.drawn(); }

private:
    /// Distance of geometry node k's world origin outside its own world box (max norm).
    [[nodiscard]] double own_origin_spread(uint32_t k) const;

    const Scene& scene_;
    SceneRenderer* renderer_;
    std::string name_;
    CullPipeline pipeline_;
    std::unique_ptr<Traversal> traversal_;
    std::unique_ptr<OcclusionTest> test_;
    std::vector<std::unique_ptr<QueryAvoidance>> avoid_;
    std::vector<double> origin_spread_;
    Frame frame_;
};

/// Checks a spec without a scene (for early usage errors). `render` false = --no-render.
void validate_cull_spec(const std::string& spec, bool render = true);
/// Whether every part of a valid `spec` is conservative (FrameRunner::conservative without a
/// scene or GL). Throws UsageError as validate_cull_spec.
[[nodiscard]] bool cull_spec_conservative(const std::string& spec);

// --- Built-in traversals and tests, for tests and for other traversals to reuse.
/// Pre-order over the flat arrays with the immediate stages (what CullPipeline::cull does);
/// draws every kept part at the end. Ignores any test.
[[nodiscard]] std::unique_ptr<Traversal> make_preorder_traversal();
/// Front-to-back hierarchical traversal (thesis 4.5): a priority queue on the nearest box
/// distance; each node passing the immediate stages is tested (after the avoidance stages)
/// against everything drawn so far, synchronously; occluded subtrees are skipped, visible
/// parts drawn at once, visible inner nodes' children pushed.
[[nodiscard]] std::unique_ptr<Traversal> make_front_to_back_traversal();

}  // namespace cad2sg::render
