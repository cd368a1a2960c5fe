#include <epoxy/gl.h>
// (epoxy first: it must precede any other GL header)
#include <fmt/format.h>

#include <algorithm>
#include <chrono>

#include "cad2sg/render/errors.h"
#include "cad2sg/render/frame_runner.h"
#include "cad2sg/render/oracle.h"
#include "cad2sg/render/renderer.h"
#include "occlusion_techniques.h"

namespace cad2sg::render {

VisibilityOracle::VisibilityOracle(SceneRenderer& r, int width, int height)
    : renderer_(r), width_(width), height_(height) {
    if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
        throw RenderError(fmt::format("oracle id target {}x{} is out of range", width, height));
    glCreateFramebuffers(1, &fbo_);
    glCreateRenderbuffers(1, &ids_);
    glCreateRenderbuffers(1, &depth_);
    glNamedRenderbufferStorage(ids_, GL_R32UI, width, height);
    glNamedRenderbufferStorage(depth_, GL_DEPTH32F_STENCIL8, width,
                               height);  // as Framebuffer's default
    glNamedFramebufferRenderbuffer(fbo_, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, ids_);
    glNamedFramebufferRenderbuffer(fbo_, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, depth_);
    const GLenum st = glCheckNamedFramebufferStatus(fbo_, GL_FRAMEBUFFER);
    if (st != GL_FRAMEBUFFER_COMPLETE) {
        glDeleteFramebuffers(1, &fbo_);
        glDeleteRenderbuffers(1, &ids_);
        glDeleteRenderbuffers(1, &depth_);
        throw RenderError(
            fmt::format("oracle id target {}x{} incomplete (status 0x{:x})", width, height, st));
    }
}

VisibilityOracle::~VisibilityOracle() {
    glDeleteFramebuffers(1, &fbo_);
    glDeleteRenderbuffers(1, &ids_);
    glDeleteRenderbuffers(1, &depth_);
}

void VisibilityOracle::id_pass(const FrameContext& f, std::span<const uint32_t> candidates,
                               const std::function<void()>& while_bound) {
    if (f.width != width_ || f.height != height_)
        throw RenderError(fmt::format("oracle frame {}x{} does not match its target {}x{}", f.width,
                                      f.height, width_, height_));
    GLint prev_draw = 0, prev_read = 0, vp[4];
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &prev_draw);
    glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &prev_read);
    glGetIntegerv(GL_VIEWPORT, vp);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    const GLuint zero[4] = {0, 0, 0, 0};
    glClearNamedFramebufferuiv(fbo_, GL_COLOR, 0, zero);
    glDepthMask(GL_TRUE);
    // The far plane's depth in the renderer's convention (camera.h): 0 under reverse-Z.
    glClearNamedFramebufferfi(fbo_, GL_DEPTH_STENCIL, 0, renderer_.depth_reversed() ? 0.0f : 1.0f,
                              0);
    (void)renderer_.draw_ids(f, candidates);
    queried_.clear();
    tickets_.clear();
    while_bound();
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, GLuint(prev_draw));
    glBindFramebuffer(GL_READ_FRAMEBUFFER, GLuint(prev_read));
    glViewport(vp[0], vp[1], vp[2], vp[3]);
}

void VisibilityOracle::new_stamp() {
    const size_t n = renderer_.scene().node_count();
    if (seen_stamp_.size() != n) seen_stamp_.assign(n, 0);
    if (++stamp_ == 0) {
        std::fill(seen_stamp_.begin(), seen_stamp_.end(), 0u);
        stamp_ = 1;
    }
}

void VisibilityOracle::compute(const FrameContext& f, std::span<const uint32_t> candidates,
                               std::vector<uint32_t>& visible) {
    id_pass(f, candidates, [&] {
        // Transparent parts: visible when a fragment passes the opaque depth (they never write
        // depth, so they cannot hide each other).
        for (uint32_t p : candidates)
            if (renderer_.has_transparency(p)) {
                queried_.push_back(p);
                tickets_.push_back(renderer_.query_part(f, p));
            }
        pixels_.resize(size_t(width_) * size_t(height_));
        glPixelStorei(GL_PACK_ALIGNMENT, 4);
        glReadPixels(0, 0, width_, height_, GL_RED_INTEGER, GL_UNSIGNED_INT, pixels_.data());
    });
    new_stamp();
    const size_t n = seen_stamp_.size();
    for (uint32_t id : pixels_)
        if (id != 0 && id - 1 < n) seen_stamp_[id - 1] = stamp_;
    for (size_t k = 0; k < queried_.size(); ++k)
        if (renderer_.query_result(tickets_[k]) > 0) seen_stamp_[queried_[k]] = stamp_;
    for (uint32_t p : candidates)
        if (seen_stamp_[p] == stamp_) visible.push_back(p);
}

void VisibilityOracle::compute_box_bound(Frame& fr, std::span<const uint32_t> candidates,
                                         std::vector<uint32_t>& visible) {
    const FrameContext& f = fr.context();
    id_pass(f, candidates, [&] {
        // The box bound: the query box (Frame::query_box, the inflated box every query-based
        // method draws) of every candidate AND of each of its ancestors, against the frame's
        // FINAL opaque depth. A box holds its part, and the query's "nearer or equal" test
        // with its polygon offset keeps the box's front at or in front of the part's own
        // depth, so a part's own surface never hides its box. Ancestors too: the offset
        // grows with a face's depth slope, so a small box can pass where the larger box of
        // its group does not (measured on the picker: 61 such parts in one view), and a
        // hierarchical walk culls those with their group.
        new_stamp();
        for (uint32_t p : candidates)
            for (int32_t k = int32_t(p); k >= 0 && seen_stamp_[size_t(k)] != stamp_;
                 k = renderer_.scene().parent[size_t(k)]) {
                seen_stamp_[size_t(k)] = stamp_;
                queried_.push_back(uint32_t(k));
            }
        std::sort(queried_.begin(), queried_.end());  // pre-order: a parent before its children
        for (uint32_t k : queried_) {
            if (fr.needs_no_test(k)) {
                tickets_.push_back(kNoTicket);
                continue;
            }
            const Aabb q = fr.query_box(k);
            OrientedBox ob;  // the box the query methods draw: oriented where that is tighter
            tickets_.push_back(
                fr.query_obb(k, q, ob)
                    ? renderer_.query_oriented_boxes(f, std::span<const OrientedBox>(&ob, 1), QueryKind::SamplesPassed)
                    : renderer_.query_boxes(f, std::span<const Aabb>(&q, 1), QueryKind::SamplesPassed));
        }
    });
    // pass = own box passes and the parent's did (queried_ is in pre-order, so a parent's
    // answer is known before its children's); a new stamp marks the passing nodes.
    new_stamp();
    const Scene& s = renderer_.scene();
    for (size_t k = 0; k < queried_.size(); ++k) {
        const uint32_t node = queried_[k];
        const int32_t parent = s.parent[node];
        if (parent >= 0 && seen_stamp_[size_t(parent)] != stamp_) continue;
        if (tickets_[k] == kNoTicket || renderer_.query_result(tickets_[k]) > 0)
            seen_stamp_[node] = stamp_;
    }
    for (uint32_t p : candidates)
        if (seen_stamp_[p] == stamp_) visible.push_back(p);
}

namespace {

/// `--cull oracle`: the frame's candidates (immediate stages, pre-order), the id pass
/// (timed as FrameStats::oracle_ms), then only the visible set is drawn. `oracle:box`: the
/// same, but the set is the parts whose query box passes against the final depth (the box
/// bound, see VisibilityOracle::compute_box_bound).
class OracleTraversal final : public Traversal {
  public:
    OracleTraversal(SceneRenderer* r, bool box_bound) : renderer_(r), box_bound_(box_bound) {}
    std::string name() const override { return box_bound_ ? "oracle:box" : "oracle"; }
    void run(Frame& fr) override {
        const Scene& s = fr.scene();
        const FrameContext& f = fr.context();
        candidates_.clear();
        collect_candidates(fr, candidates_);
        const auto t0 = std::chrono::steady_clock::now();
        if (!oracle_ || oracle_w_ != f.width || oracle_h_ != f.height) {
            oracle_ = std::make_unique<VisibilityOracle>(*renderer_, f.width, f.height);
            oracle_w_ = f.width;
            oracle_h_ = f.height;
        }
        visible_.clear();
        if (box_bound_)
            oracle_->compute_box_bound(fr, candidates_, visible_);
        else
            oracle_->compute(f, candidates_, visible_);
        fr.stats().oracle_ms +=
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count();
        (void)s;
        for (uint32_t p : visible_) fr.draw(p);
    }

  private:
    SceneRenderer* renderer_;
    bool box_bound_;
    std::unique_ptr<VisibilityOracle> oracle_;
    int oracle_w_ = 0, oracle_h_ = 0;
    std::vector<uint32_t> candidates_, visible_;
};

}  // namespace

void collect_candidates(Frame& fr, std::vector<uint32_t>& out) {
    const Scene& s = fr.scene();
    const uint32_t n = uint32_t(s.node_count());
    if (n == 0) return;
    struct Entry {
        uint32_t end;
        uint32_t state[CullPipeline::kMaxStages];
    };
    std::vector<Entry> stack;
    Entry root{n, {}};
    fr.root_states(root.state);
    stack.push_back(root);
    uint32_t i = 0;
    while (i < n) {
        while (stack.back().end <= i) stack.pop_back();
        Entry e;
        if (!fr.cull_stages(i, stack.back().state, e.state)) {
            i += s.subtree_size[i];
            continue;
        }
        if (s.kind[i] == NodeKind::Geometry && s.mesh[i] >= 0) out.push_back(i);
        if (s.subtree_size[i] > 1) {
            e.end = i + s.subtree_size[i];
            stack.push_back(e);
        }
        ++i;
    }
}

void add_oracle_technique(std::vector<Technique>& t) {
    Technique o;
    o.name = "oracle";
    o.kind = Technique::Kind::Traversal;
    o.needs_gl = true;
    o.forbids_test = true;
    o.help =
        "exact visible set by an id pass (timed apart), then only that drawn: the lower bound; "
        "oracle:box = the parts whose query box passes against the final depth: the bound of box "
        "tests";
    o.make_traversal = [](const std::string& arg,
                          const TechniqueEnv& env) -> std::unique_ptr<Traversal> {
        if (!arg.empty() && arg != "box")
            throw UsageError("--cull: 'oracle' takes no argument but ':box'");
        return std::make_unique<OracleTraversal>(env.renderer, arg == "box");
    };
    t.push_back(std::move(o));
}

}  // namespace cad2sg::render
