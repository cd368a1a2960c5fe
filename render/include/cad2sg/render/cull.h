#pragma once
/// The culling stack: composable stages run by a traversal over the Scene's flat pre-order
/// arrays (DESIGN.md section 2: every technique is a switch, any combination works).
///
/// A stage answers, per visited node, "may this subtree be skipped?" and hands a 32-bit word
/// of state down to the node's children (view-frustum culling hands down its plane mask).
/// Stages run in the pipeline's order; the first that culls a node ends its visit and the
/// traversal skips the subtree (i += subtree_size). Geometry nodes that pass every stage are
/// the frame's visible parts.
///
/// Where later techniques slot in: an occlusion-query stage is one more CullStage placed last
/// (it sees only nodes that every cheaper stage kept) and may call `FrameContext::flush` to
/// draw the parts found visible so far before it issues its query; the occupancy map and the
/// software depth buffer are stages in front of it that answer from screen boxes
/// (screen_box.h); temporal coherence keeps per-node state inside its stage across frames;
/// the occlusion-driven traversal (thesis 6.3) replaces PreorderTraversal with a
/// front-to-back priority-queue traversal that calls the same stages.
#include <glm/glm.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "cad2sg/graph/scene.h"
#include "cad2sg/render/camera.h"
#include "cad2sg/render/frustum.h"

namespace cad2sg::render {

/// A query box in a node's own frame: `local` carried into the world by the affine `world`
/// (a node's own box under its world matrix: tighter than its world AABB when the node is
/// rotated, the "tight bounds" of Mattausch et al. 2008). An axis-aligned box is
/// {box, identity}.
struct OrientedBox {
    Aabb local;
    glm::dmat4 world{1.0};
};


/// What every stage sees of the frame being culled.
struct FrameContext {
    const Scene* scene = nullptr;
    Camera camera;                 ///< with its clip planes set
    glm::dmat4 view{1.0};          ///< world -> eye
    glm::dmat4 projection{1.0};
    glm::dmat4 clip_from_world{1.0};
    Frustum frustum;
    int width = 1;
    int height = 1;
    int frame = 0;
    /// Draws the parts collected so far (in the traversal's order) and clears the list; set by
    /// the renderer when drawing is interleaved with culling, empty otherwise.
    std::function<void()> flush;

    /// Builds the matrices and the frustum of `camera` (clip planes must be set).
    static FrameContext make(const Scene& s, const Camera& camera, int width, int height);
};

class CullStage {
public:
    virtual ~CullStage() = default;
    /// Short name as used on the command line ("vfc", "backface", "contribution:4").
    [[nodiscard]] virtual std::string name() const = 0;
    /// Conservative stages never change the image; aggressive ones may (their error is measured).
    [[nodiscard]] virtual bool conservative() const = 0;
    /// Load-time preparation for `s` (e.g. normal cones); called once before any frame, and
    /// again when the scene changes.
    virtual void prepare(const Scene& s) { (void)s; }
    virtual void begin_frame(const FrameContext& f) { (void)f; }
    /// Nodes moved (a moving scene): the subtrees of `roots` have new world matrices and
    /// bounds. A stage that caches world data per node refreshes it there. Called between
    /// frames; never on a static scene.
    virtual void scene_moved(const Scene& s, std::span<const uint32_t> roots) {
        (void)s;
        (void)roots;
    }
    /// The state word the root node inherits.
    [[nodiscard]] virtual uint32_t root_state() const { return 0; }
    /// Visits node `i`, whose parent handed down `inherited`. Returns false to cull the
    /// subtree; otherwise sets `handed_down` for i's children.
    virtual bool visit(const FrameContext& f, uint32_t i, uint32_t inherited,
                       uint32_t& handed_down) = 0;
};

/// Per-frame counters of a traversal.
struct CullCounters {
    uint64_t nodes_visited = 0;
    std::vector<uint64_t> culled;  ///< per stage
};

/// A pipeline of stages plus the pre-order traversal that runs them.
class CullPipeline {
public:
    static constexpr size_t kMaxStages = 8;

    void add(std::unique_ptr<CullStage> stage);
    [[nodiscard]] size_t size() const { return stages_.size(); }
    [[nodiscard]] CullStage& stage(size_t i) { return *stages_[i]; }
    [[nodiscard]] const CullStage& stage(size_t i) const { return *stages_[i]; }
    [[nodiscard]] std::vector<std::string> stage_names() const;
    /// "none" or the stage names joined by ",".
    [[nodiscard]] std::string name() const;
    [[nodiscard]] bool conservative() const;

    void prepare(const Scene& s);
    /// Forwards CullStage::scene_moved to every stage.
    void scene_moved(const Scene& s, std::span<const uint32_t> roots);
    /// For traversals that visit nodes in their own order (frame_runner.h): calls every
    /// stage's begin_frame, sets `counters` up, and writes the root's state words (size()).
    void begin_frame(const FrameContext& f, uint32_t* root_states, CullCounters& counters);
    /// Runs the stages on node `i` whose parent handed down `inherited` (size() words).
    /// Returns false when a stage culls it (counted in counters.culled); else fills
    /// `handed_down` for i's children.
    bool visit(const FrameContext& f, uint32_t i, const uint32_t* inherited, uint32_t* handed_down,
               CullCounters& counters);
    /// Pre-order traversal of `f.scene`: appends the ids of visible Geometry nodes (in pre-order)
    /// to `visible`, and counts visited and culled nodes. Iterative; O(visited nodes).
    void cull(const FrameContext& f, std::vector<uint32_t>& visible, CullCounters& counters);

private:
    std::vector<std::unique_ptr<CullStage>> stages_;
    struct StackEntry {
        uint32_t end;
        uint32_t state[kMaxStages];
    };
    std::vector<StackEntry> stack_;
};

/// Hierarchical view-frustum culling on world AABBs with plane masks. Conservative.
[[nodiscard]] std::unique_ptr<CullStage> make_frustum_stage();
/// Skips parts whose every triangle GL face culling would discard (normal cones in each
/// mesh's frame; the eye is mapped there with the node's inverse world matrix). Parts with a
/// double-sided material, or when GL face culling is off, are never skipped. Conservative.
[[nodiscard]] std::unique_ptr<CullStage> make_backface_stage(bool gl_face_culling = true);
/// Skips nodes whose screen box (screen_box.h) touches fewer than `min_pixels` pixels.
/// Aggressive: small parts that would have drawn a few pixels disappear.
[[nodiscard]] std::unique_ptr<CullStage> make_contribution_stage(int min_pixels);

/// Parses "none" or a comma list of "vfc", "backface", "contribution[:N]" (N default 4) into
/// a pipeline, in the order given. Throws UsageError for an unknown or repeated stage.
[[nodiscard]] CullPipeline make_pipeline(const std::string& spec, bool gl_face_culling = true);

}  // namespace cad2sg::render
