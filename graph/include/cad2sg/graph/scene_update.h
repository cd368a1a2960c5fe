#pragma once
/// Per-frame world updates of a moving scene that touch only what moved: the dirty path.
///
/// A moved node gets its new local matrix through `set_local`, which marks it dirty. Once per
/// frame `update()` then
///   1. recomputes the world matrices and bounds of every dirty subtree, pre-order (a dirty
///      node inside another dirty subtree is covered by the outer one and costs nothing more);
///   2. refits the bounds of every ancestor of a dirty subtree exactly once, children before
///      parents (reverse pre-order of the marked ancestors), each from its direct children.
/// Nothing else is touched, so a static scene pays nothing per frame (0 nodes updated), and a
/// spatial hierarchy built over moving parts (octree, BVH: groups whose bounds are the union of
/// their children) is refitted, not rebuilt. Iterative; no recursion on the graph's depth.
///
/// Cost of one update: the dirty subtrees' sizes, plus for each marked ancestor its number of
/// direct children (a flat root over 30,000 parts pays 30,000 when any part moves).
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "cad2sg/graph/scene.h"

namespace cad2sg {

/// What one update() did.
struct UpdateCounts {
    uint64_t subtree_nodes = 0;  ///< nodes recomputed inside dirty subtrees
    uint64_t ancestors = 0;      ///< ancestors refitted
    [[nodiscard]] uint64_t total() const { return subtree_nodes + ancestors; }
};

class DirtyPathUpdater {
public:
    /// `scene` must outlive the updater and its world data must be current (Scene::update_world).
    explicit DirtyPathUpdater(Scene& scene);

    /// Sets node `i`'s local matrix and marks it dirty. Throws std::out_of_range for a bad id.
    void set_local(uint32_t i, const glm::dmat4& local);
    /// Marks node `i` dirty after its `local` was changed directly.
    void mark_dirty(uint32_t i);
    [[nodiscard]] bool dirty() const { return !dirty_.empty(); }

    /// Brings world matrices and bounds up to date (see the header comment); returns what it
    /// recomputed. Nothing marked: returns zeros and touches nothing.
    UpdateCounts update();

    /// The roots of the subtrees the last update() recomputed (ascending, none inside
    /// another) and the ancestors it refitted (descending ids: children before parents).
    /// Caches of world data (inverse matrices, spreads) refresh exactly these.
    [[nodiscard]] const std::vector<uint32_t>& last_roots() const { return roots_; }
    [[nodiscard]] const std::vector<uint32_t>& last_ancestors() const { return ancestors_; }

private:
    Scene& s_;
    std::vector<uint32_t> dirty_;      ///< marked roots, in marking order (may repeat)
    std::vector<uint8_t> is_dirty_;    ///< per node, to drop repeats
    std::vector<uint8_t> is_marked_;   ///< per node: ancestor already listed this frame
    std::vector<uint32_t> roots_;      ///< of the last update
    std::vector<uint32_t> ancestors_;  ///< of the last update
};

}  // namespace cad2sg
