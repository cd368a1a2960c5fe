#include "cad2sg/render/frame_runner.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <queue>

#include "cad2sg/graph/errors.h"
#include "cad2sg/render/renderer.h"
#include "front_to_back.h"
#include "occlusion_techniques.h"

namespace cad2sg::render {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace

// --- Frame -------------------------------------------------------------------------------

void Frame::root_states(uint32_t* out) const { std::copy_n(root_, pipeline_->size(), out); }

bool Frame::cull_stages(uint32_t node, const uint32_t* inherited, uint32_t* handed_down) {
    return pipeline_->visit(*ctx_, node, inherited, handed_down, counters_);
}

const ScreenBox& Frame::screen_box(uint32_t node) {
    if (box_stamp_[node] != stamp_) {
        box_stamp_[node] = stamp_;
        boxes_[node] = project_box(scene().world_bounds[node], ctx_->clip_from_world, ctx_->width, ctx_->height);
    }
    return boxes_[node];
}

double Frame::nearest_distance(uint32_t node) const {
    const Aabb& b = scene().world_bounds[node];
    if (b.empty()) return 0.0;
    const glm::dvec3 e = ctx_->camera.eye;
    return glm::length(glm::clamp(e, b.min, b.max) - e);
}

Aabb Frame::query_box(uint32_t node) const {
    return inflate_query_box(scene().world_bounds[node], ctx_->camera.eye, (*origin_spread_)[node],
                             ctx_->camera.fov_y_deg, ctx_->height);
}

bool Frame::needs_no_test(uint32_t node) {
    const Aabb q = query_box(node);
    if (q.empty()) return false;
    const glm::dvec3 e = ctx_->camera.eye;
    if (glm::all(glm::greaterThanEqual(e, q.min)) && glm::all(glm::lessThanEqual(e, q.max))) return true;
    return project_box(q, ctx_->clip_from_world, ctx_->width, ctx_->height).crosses_near;
}

void Frame::draw(uint32_t part) {
    if (drawn_stamp_[part] == stamp_) return;
    drawn_stamp_[part] = stamp_;
    pending_.push_back(part);
    drawn_.push_back(part);
}

bool Frame::is_transparent(uint32_t part) const { return renderer_ && renderer_->has_transparency(part); }

void Frame::flush() {
    if (pending_.empty()) return;
    const auto t0 = Clock::now();
    if (renderer_) {
        const DrawCounts dc = renderer_->draw_parts(*ctx_, pending_);
        stats_->parts_drawn += dc.parts;
        stats_->triangles += dc.triangles;
        stats_->draw_calls += dc.draw_calls;
    } else {
        stats_->parts_drawn += pending_.size();
    }
    stats_->draw_ms += ms_since(t0);
    for (uint32_t p : pending_) {
        if (test_) test_->on_drawn(*this, p);
        for (QueryAvoidance* a : avoid_) a->on_drawn(*this, p);
    }
    pending_.clear();
}

Verdict Frame::avoid(uint32_t node) {
    if (needs_no_test(node)) {
        ++stats_->free_visible;
        return Verdict::Visible;
    }
    for (size_t k = 0; k < avoid_.size(); ++k) {
        const Verdict v = avoid_[k]->pre_test(*this, node);
        if (v != Verdict::Unknown) {
            ++stats_->saved[k];
            return v;
        }
    }
    return Verdict::Unknown;
}

bool Frame::query_obb(uint32_t node, const Aabb& aabb, OrientedBox& out) const {
    const Scene& s = scene();
    const glm::dmat4& w = s.world[node];
    // Axis-aligned frames (most nodes of a CAD assembly): the oriented box is the AABB.
    if (w[0][1] == 0.0 && w[0][2] == 0.0 && w[1][0] == 0.0 && w[1][2] == 0.0 && w[2][0] == 0.0 && w[2][1] == 0.0)
        return false;
    if (!inflate_query_obb(s.local_bounds[node], w, ctx_->camera.eye, (*origin_spread_)[node],
                           ctx_->camera.fov_y_deg, ctx_->height, out))
        return false;
    const glm::dvec3 a = aabb.max - aabb.min, o = out.local.max - out.local.min;
    const double obb_volume = o.x * o.y * o.z * std::abs(glm::determinant(glm::dmat3(out.world)));
    return obb_volume < kObbVolumeShare * (a.x * a.y * a.z);
}

TestTicket Frame::issue_test(uint32_t node) {
    ++stats_->queries;
    const Aabb q = query_box(node);
    if (test_->supports_oriented()) {
        group_obbs_.resize(1);
        if (query_obb(node, q, group_obbs_[0])) return test_->issue_oriented(*this, group_obbs_);
    }
    return test_->issue(*this, q);
}

TestTicket Frame::issue_test_group(std::span<const uint32_t> nodes) {
    ++stats_->queries;
    group_boxes_.clear();
    group_obbs_.clear();
    bool any = false;
    for (uint32_t n : nodes) {
        group_boxes_.push_back(query_box(n));
        if (!test_->supports_oriented()) continue;
        OrientedBox ob{group_boxes_.back(), glm::dmat4(1.0)};  // the AABB, drawn about its centre
        any = query_obb(n, group_boxes_.back(), ob) || any;
        group_obbs_.push_back(ob);
    }
    return any ? test_->issue_oriented(*this, group_obbs_) : test_->issue_group(*this, group_boxes_);
}

bool Frame::test_ready(TestTicket t) { return test_->ready(*this, t); }

bool Frame::test_visible(TestTicket t) {
    const auto t0 = Clock::now();
    const bool v = test_->visible(*this, t);
    stats_->query_wait_ms += ms_since(t0);
    ++(v ? stats_->queries_visible : stats_->queries_occluded);
    return v;
}

void Frame::report(uint32_t node, bool visible, bool tested) {
    for (QueryAvoidance* a : avoid_) a->on_result(*this, node, visible, tested);
}

// --- Built-in traversals -------------------------------------------------------------------
namespace {

class PreorderTraversal final : public Traversal {
public:
    std::string name() const override { return "preorder"; }
    void run(Frame& fr) override {
        const Scene& s = fr.scene();
        const uint32_t n = uint32_t(s.node_count());
        if (n == 0) return;
        // Stack of open subtrees [.., end) with the states their children inherit.
        stack_.clear();
        Entry root{n, {}};
        fr.root_states(root.state);
        stack_.push_back(root);
        uint32_t i = 0;
        while (i < n) {
            while (stack_.back().end <= i) stack_.pop_back();
            Entry e;
            if (!fr.cull_stages(i, stack_.back().state, e.state)) {
                i += s.subtree_size[i];
                continue;
            }
            if (s.kind[i] == NodeKind::Geometry && s.mesh[i] >= 0) fr.draw(i);
            if (s.subtree_size[i] > 1) {
                e.end = i + s.subtree_size[i];
                stack_.push_back(e);
            }
            ++i;
        }
    }

private:
    struct Entry {
        uint32_t end;
        uint32_t state[CullPipeline::kMaxStages];
    };
    std::vector<Entry> stack_;  // reused across frames
};

/// Thesis 4.5: hierarchical front-to-back traversal with a test per node.
class FrontToBackTraversal final : public Traversal {
public:
    std::string name() const override { return "f2b"; }
    void run(Frame& fr) override {
        const Scene& s = fr.scene();
        if (s.node_count() == 0) return;
        queue_.clear();
        queue_.push(TraversalEntry::root(fr));
        while (!queue_.empty()) {
            const TraversalEntry e = queue_.pop();
            TraversalEntry child;
            if (!fr.cull_stages(e.node, e.state, child.state)) continue;
            if (fr.has_test()) {
                const Verdict v = fr.avoid(e.node);
                bool visible = v == Verdict::Visible;
                if (v == Verdict::Unknown) {
                    fr.flush();  // the test must see every part drawn so far
                    const TestTicket t = fr.issue_test(e.node);
                    visible = fr.test_visible(t);
                    fr.report(e.node, visible, true);
                } else {
                    fr.report(e.node, visible, false);
                }
                if (!visible) continue;
            }
            if (s.kind[e.node] == NodeKind::Geometry && s.mesh[e.node] >= 0) fr.draw(e.node);
            const uint32_t end = e.node + s.subtree_size[e.node];
            for (uint32_t c = e.node + 1; c < end; c += s.subtree_size[c]) {
                child.node = c;
                child.dist = fr.nearest_distance(c);
                queue_.push(child);
            }
        }
    }

private:
    FrontToBackQueue queue_;
};

// --- Built-in tests ------------------------------------------------------------------------

/// Hardware occlusion queries (thesis 3.3, 4.4): the box drawn under GL_SAMPLES_PASSED
/// (visible when more than `threshold` samples pass; 0 = conservative) or
/// GL_ANY_SAMPLES_PASSED_CONSERVATIVE.
class HardwareQueryTest final : public OcclusionTest {
public:
    HardwareQueryTest(QueryKind kind, int threshold) : kind_(kind), threshold_(threshold) {}
    std::string name() const override {
        return kind_ == QueryKind::AnySamples ? "oqany" : fmt::format("oq:{}", threshold_);
    }
    bool conservative() const override { return threshold_ == 0; }
    TestTicket issue(Frame& fr, const Aabb& box) override {
        return fr.renderer()->query_boxes(fr.context(), std::span<const Aabb>(&box, 1), kind_);
    }
    bool supports_groups() const override { return true; }
    TestTicket issue_group(Frame& fr, std::span<const Aabb> boxes) override {
        return fr.renderer()->query_boxes(fr.context(), boxes, kind_);
    }
    bool supports_oriented() const override { return true; }
    TestTicket issue_oriented(Frame& fr, std::span<const OrientedBox> boxes) override {
        return fr.renderer()->query_oriented_boxes(fr.context(), boxes, kind_);
    }
    bool ready(Frame& fr, TestTicket t) override { return fr.renderer()->query_ready(t); }
    bool visible(Frame& fr, TestTicket t) override {
        const uint64_t r = fr.renderer()->query_result(t);
        return kind_ == QueryKind::AnySamples ? r > 0 : r > uint64_t(threshold_);
    }

private:
    QueryKind kind_;
    int threshold_;
};

/// Stencil test (thesis 4.3): the box rasterized with the stencil set where it passes the
/// depth test, the covered rectangle read back and counted. Synchronous.
class StencilTest final : public OcclusionTest {
public:
    std::string name() const override { return "stencil"; }
    bool conservative() const override { return true; }
    void begin_frame(Frame&) override { results_.clear(); }
    TestTicket issue(Frame& fr, const Aabb& box) override {
        const FrameContext& f = fr.context();
        const ScreenBox sb = project_box(box, f.clip_from_world, f.width, f.height);
        bool vis = false;
        if (sb.visible) vis = fr.renderer()->stencil_box_pixels(f, box, sb.x0, sb.y0, sb.x1, sb.y1) > 0;
        results_.push_back(vis ? 1 : 0);
        return TestTicket(results_.size() - 1);
    }
    bool visible(Frame&, TestTicket t) override { return results_.at(t) != 0; }

private:
    std::vector<uint8_t> results_;
};

int parse_int_arg(const std::string& item, const std::string& arg, int lo, int hi, int fallback) {
    if (arg.empty()) return fallback;
    int n = 0;
    auto [p, ec] = std::from_chars(arg.data(), arg.data() + arg.size(), n);
    if (ec != std::errc() || p != arg.data() + arg.size() || n < lo || n > hi)
        throw UsageError(fmt::format("--cull: '{}' needs a number in [{}, {}]", item, lo, hi));
    return n;
}

void no_arg(const std::string& item, const std::string& arg) {
    if (!arg.empty()) throw UsageError(fmt::format("--cull: '{}' takes no ':' argument", item));
}

std::vector<Technique> builtin_techniques() {
    std::vector<Technique> t;
    auto stage = [&](std::string n, std::string help) {
        Technique x;
        x.name = std::move(n);
        x.kind = Technique::Kind::Stage;
        x.help = std::move(help);
        t.push_back(std::move(x));
    };
    stage("vfc", "hierarchical view-frustum culling (conservative)");
    stage("backface", "normal-cone backface culling (conservative)");
    stage("contribution", "contribution[:N] skips boxes under N pixels (aggressive, default 4)");

    Technique oq;
    oq.name = "oq";
    oq.kind = Technique::Kind::Test;
    oq.needs_gl = true;
    oq.help = "oq[:N] synchronous GL_SAMPLES_PASSED query, visible above N pixels (0 = conservative)";
    oq.make_test = [](const std::string& arg, const TechniqueEnv&) -> std::unique_ptr<OcclusionTest> {
        return std::make_unique<HardwareQueryTest>(QueryKind::SamplesPassed,
                                                   parse_int_arg("oq:" + arg, arg, 0, 1 << 24, 0));
    };
    t.push_back(oq);
    Technique oqany = oq;
    oqany.name = "oqany";
    oqany.help = "boolean GL_ANY_SAMPLES_PASSED_CONSERVATIVE query (conservative)";
    oqany.make_test = [](const std::string& arg, const TechniqueEnv&) -> std::unique_ptr<OcclusionTest> {
        no_arg("oqany", arg);
        return std::make_unique<HardwareQueryTest>(QueryKind::AnySamples, 0);
    };
    t.push_back(oqany);
    Technique st = oq;
    st.name = "stencil";
    st.help = "stencil test with read-back of the covered region (thesis 4.3, conservative)";
    st.make_test = [](const std::string& arg, const TechniqueEnv&) -> std::unique_ptr<OcclusionTest> {
        no_arg("stencil", arg);
        return std::make_unique<StencilTest>();
    };
    t.push_back(st);
    add_occlusion_techniques(t);

    Technique f2b;
    f2b.name = "f2b";
    f2b.kind = Technique::Kind::Traversal;
    f2b.help = "front-to-back hierarchical traversal (thesis 4.5; the default with a test)";
    f2b.make_traversal = [](const std::string& arg, const TechniqueEnv&) -> std::unique_ptr<Traversal> {
        no_arg("f2b", arg);
        return make_front_to_back_traversal();
    };
    t.push_back(f2b);
    return t;
}

struct ParsedSpec {
    std::string stages;  // immediate stages, for make_pipeline
    const Technique* test = nullptr;
    std::string test_arg;
    std::vector<std::pair<const Technique*, std::string>> avoid;
    const Technique* traversal = nullptr;
    std::string traversal_arg;
};

const Technique* find_technique(const std::string& base) {
    for (const Technique& t : techniques())
        if (t.name == base) return &t;
    return nullptr;
}

std::string known_names() {
    std::string r;
    for (const Technique& t : techniques()) r += (r.empty() ? "" : ", ") + t.name;
    return r;
}

ParsedSpec parse_spec(const std::string& spec, bool render) {
    ParsedSpec p;
    if (spec.empty() || spec == "none") return p;
    std::vector<std::string> seen;
    size_t pos = 0;
    while (pos <= spec.size()) {
        size_t comma = spec.find(',', pos);
        if (comma == std::string::npos) comma = spec.size();
        const std::string item = spec.substr(pos, comma - pos);
        pos = comma + 1;
        const size_t colon = item.find(':');
        const std::string base = item.substr(0, colon);
        const std::string arg = colon == std::string::npos ? std::string() : item.substr(colon + 1);
        if (colon != std::string::npos && arg.empty())
            throw UsageError(fmt::format("--cull {}: '{}' has an empty ':' argument", spec, item));
        if (std::find(seen.begin(), seen.end(), base) != seen.end())
            throw UsageError(fmt::format("--cull {}: '{}' given twice", spec, base));
        seen.push_back(base);
        const Technique* t = find_technique(base);
        if (!t)
            throw UsageError(fmt::format("--cull {}: unknown technique '{}' (none, {})", spec, item, known_names()));
        if (t->needs_gl && !render)
            throw UsageError(fmt::format("--cull {}: '{}' needs rendering (drop --no-render)", spec, base));
        // Builds the part once to check its argument (factories touch no GL).
        const TechniqueEnv probe{};
        if (t->make_test) (void)t->make_test(arg, probe);
        if (t->make_avoidance) (void)t->make_avoidance(arg, probe);
        if (t->make_traversal) (void)t->make_traversal(arg, probe);
        switch (t->kind) {
            case Technique::Kind::Stage:
                p.stages += (p.stages.empty() ? "" : ",") + item;
                break;
            case Technique::Kind::Test:
                if (p.test)
                    throw UsageError(fmt::format("--cull {}: '{}' and '{}' are both occlusion tests; pick one", spec,
                                                 p.test->name, base));
                p.test = t;
                p.test_arg = arg;
                break;
            case Technique::Kind::Avoidance:
                p.avoid.emplace_back(t, arg);
                break;
            case Technique::Kind::Traversal:
                if (p.traversal)
                    throw UsageError(fmt::format("--cull {}: '{}' and '{}' are both traversals; pick one", spec,
                                                 p.traversal->name, base));
                p.traversal = t;
                p.traversal_arg = arg;
                break;
        }
    }
    if (p.traversal && p.traversal->forbids_test && (p.test || !p.avoid.empty()))
        throw UsageError(fmt::format("--cull {}: '{}' tests nothing; it combines only with vfc, backface, contribution",
                                     spec, p.traversal->name));
    if (!p.avoid.empty() && !p.test && !(p.traversal && p.traversal->needs_test))
        throw UsageError(fmt::format("--cull {}: '{}' avoids occlusion tests and needs one (oq, oqany, stencil, zread) "
                                     "or a querying traversal (odt)",
                                     spec, p.avoid.front().first->name));
    // Validates the immediate stages' arguments.
    (void)make_pipeline(p.stages.empty() ? "none" : p.stages);
    return p;
}

}  // namespace

const std::vector<Technique>& techniques() {
    static const std::vector<Technique> t = builtin_techniques();
    return t;
}

std::string cull_spec_help() {
    std::string h =
        "Culling: none or a comma list of techniques. Immediate stages (any combination, in the order "
        "given); at most one occlusion test (front-to-back traversal, thesis 4.5, unless a traversal is "
        "named); query-avoidance stages need a test or a querying traversal; at most one traversal; the "
        "oracle combines only with immediate stages.\n";
    for (const Technique& t : techniques()) {
        const char* kind = t.kind == Technique::Kind::Stage       ? "stage"
                           : t.kind == Technique::Kind::Test      ? "test"
                           : t.kind == Technique::Kind::Avoidance ? "avoidance"
                                                                  : "traversal";
        h += fmt::format("  {:<13} {:<10} {}\n", t.name, kind, t.help);
    }
    return h;
}

void validate_cull_spec(const std::string& spec, bool render) { (void)parse_spec(spec, render); }

bool cull_spec_conservative(const std::string& spec) {
    const ParsedSpec p = parse_spec(spec, true);
    if (!make_pipeline(p.stages.empty() ? "none" : p.stages).conservative()) return false;
    const TechniqueEnv env{};  // the factories build without GL (Technique's contract)
    const Technique* test = p.test;
    if (!test && p.traversal && p.traversal->needs_test) test = find_technique("oq");
    if (test && !test->make_test(p.test_arg, env)->conservative()) return false;
    for (const auto& [t, arg] : p.avoid)
        if (!t->make_avoidance(arg, env)->conservative()) return false;
    return true;
}

// --- FrameRunner ---------------------------------------------------------------------------

FrameRunner::FrameRunner(const Scene& s, SceneRenderer* renderer, const std::string& spec, bool gl_face_culling)
    : scene_(s), renderer_(renderer) {
    const ParsedSpec p = parse_spec(spec, renderer != nullptr);
    pipeline_ = make_pipeline(p.stages.empty() ? "none" : p.stages, gl_face_culling);
    const TechniqueEnv env{renderer, gl_face_culling};
    const Technique* test = p.test;
    std::string test_arg = p.test_arg;
    if (!test && p.traversal && p.traversal->needs_test) test = find_technique("oq");
    if (test) test_ = test->make_test(test_arg, env);
    for (const auto& [t, arg] : p.avoid) avoid_.push_back(t->make_avoidance(arg, env));
    if (p.traversal)
        traversal_ = p.traversal->make_traversal(p.traversal_arg, env);
    else if (test_)
        traversal_ = make_front_to_back_traversal();
    else
        traversal_ = make_preorder_traversal();

    // Normalized name: stages, then the traversal, the test and the avoidance stages.
    std::vector<std::string> parts = pipeline_.stage_names();
    if (p.traversal) parts.push_back(traversal_->name());
    if (test_ && p.test) parts.push_back(test_->name());
    for (const auto& a : avoid_) parts.push_back(a->name());
    name_.clear();
    for (const auto& x : parts) name_ += (name_.empty() ? "" : ",") + x;
    if (name_.empty()) name_ = "none";

    pipeline_.prepare(s);
    traversal_->prepare(s);
    if (test_) test_->prepare(s);
    for (auto& a : avoid_) a->prepare(s);

    // Per node: the largest distance of a geometry descendant's world origin from the node's
    // box (max norm), for inflate_query_box. A parent's box holds its children's, so the
    // child's bound is also a bound for the parent. One reverse pass.
    const size_t n = s.node_count();
    origin_spread_.assign(n, 0.0);
    for (size_t k = n; k-- > 0;) {
        origin_spread_[k] = std::max(origin_spread_[k], own_origin_spread(uint32_t(k)));
        if (s.parent[k] >= 0)
            origin_spread_[size_t(s.parent[k])] = std::max(origin_spread_[size_t(s.parent[k])], origin_spread_[k]);
    }
    frame_.renderer_ = renderer_;
    frame_.pipeline_ = &pipeline_;
    frame_.test_ = test_.get();
    for (auto& a : avoid_) frame_.avoid_.push_back(a.get());
    frame_.origin_spread_ = &origin_spread_;
    frame_.boxes_.resize(n);
    frame_.box_stamp_.assign(n, 0);
    frame_.drawn_stamp_.assign(n, 0);
}

FrameRunner::~FrameRunner() = default;

double FrameRunner::own_origin_spread(uint32_t k) const {
    const Scene& s = scene_;
    if (s.kind[k] != NodeKind::Geometry || s.world_bounds[k].empty()) return 0.0;
    const glm::dvec3 t(s.world[k][3]);
    const Aabb& b = s.world_bounds[k];
    const glm::dvec3 out = glm::max(glm::max(b.min - t, t - b.max), glm::dvec3(0.0));
    return std::max({out.x, out.y, out.z});
}

void FrameRunner::scene_moved(std::span<const uint32_t> roots, std::span<const uint32_t> ancestors) {
    const Scene& s = scene_;
    // Moved subtrees from scratch (a spread may shrink), children folded into parents.
    for (const uint32_t r : roots) {
        const uint32_t end = r + s.subtree_size[r];
        for (uint32_t k = r; k < end; ++k) origin_spread_[k] = 0.0;
        for (uint32_t k = end; k-- > r;) {
            origin_spread_[k] = std::max(origin_spread_[k], own_origin_spread(k));
            if (k > r) {
                double& p = origin_spread_[size_t(s.parent[k])];
                p = std::max(p, origin_spread_[k]);
            }
        }
    }
    // Ancestors children first (descending ids), each from its own part and its children.
    for (const uint32_t a : ancestors) {
        double v = own_origin_spread(a);
        for (uint32_t c = a + 1, end = a + s.subtree_size[a]; c < end; c += s.subtree_size[c])
            v = std::max(v, origin_spread_[c]);
        origin_spread_[a] = v;
    }
    pipeline_.scene_moved(s, roots);
}

std::vector<std::string> FrameRunner::avoidance_names() const {
    std::vector<std::string> r;
    for (const auto& a : avoid_) r.push_back(a->name());
    return r;
}

std::string FrameRunner::traversal_name() const { return traversal_->name(); }
std::string FrameRunner::test_name() const { return test_ ? test_->name() : std::string(); }

bool FrameRunner::conservative() const {
    bool c = pipeline_.conservative() && (!test_ || test_->conservative());
    for (const auto& a : avoid_) c = c && a->conservative();
    return c;
}

FrameStats FrameRunner::run(const FrameContext& f) {
    FrameStats st;
    st.frame = f.frame;
    Frame& fr = frame_;
    fr.ctx_ = &f;
    fr.stats_ = &st;
    if (++fr.stamp_ == 0) {
        std::fill(fr.box_stamp_.begin(), fr.box_stamp_.end(), 0u);
        std::fill(fr.drawn_stamp_.begin(), fr.drawn_stamp_.end(), 0u);
        fr.stamp_ = 1;
    }
    fr.pending_.clear();
    fr.drawn_.clear();
    st.saved.assign(avoid_.size(), 0);
    const auto t0 = Clock::now();
    pipeline_.begin_frame(f, fr.root_, fr.counters_);
    if (renderer_) renderer_->begin_frame(f);
    if (test_) test_->begin_frame(fr);
    for (auto& a : avoid_) a->begin_frame(fr);
    traversal_->run(fr);
    fr.flush();
    if (renderer_) {
        const auto t1 = Clock::now();
        const DrawCounts dc = renderer_->end_frame(f);
        st.triangles += dc.triangles;
        st.draw_calls += dc.draw_calls;
        st.draw_ms += ms_since(t1);
        // end_frame issues nothing when no transparent primitive was deferred (an empty
        // list sets no state): the pass ran iff it drew.
        st.transparent_passes = dc.draw_calls > 0 ? 1 : 0;
        st.gl_queries = renderer_->queries_issued();
    }
    for (auto& a : avoid_) a->end_frame(fr);
    const double total = ms_since(t0);
    st.cull_ms = std::max(0.0, total - st.draw_ms - st.query_wait_ms - st.oracle_ms - st.finish_ms);
    st.nodes_visited = fr.counters_.nodes_visited;
    st.culled = fr.counters_.culled;
    fr.stats_ = nullptr;
    return st;
}

std::unique_ptr<Traversal> make_preorder_traversal() { return std::make_unique<PreorderTraversal>(); }
std::unique_ptr<Traversal> make_front_to_back_traversal() { return std::make_unique<FrontToBackTraversal>(); }

}  // namespace cad2sg::render
