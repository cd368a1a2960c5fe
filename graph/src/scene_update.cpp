#include "cad2sg/graph/scene_update.h"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>

namespace cad2sg {

DirtyPathUpdater::DirtyPathUpdater(Scene& scene)
    : s_(scene), is_dirty_(scene.node_count(), 0), is_marked_(scene.node_count(), 0) {}

void DirtyPathUpdater::mark_dirty(uint32_t i) {
    if (i >= s_.node_count())
        throw std::out_of_range(fmt::format("node {} out of range ({} nodes)", i, s_.node_count()));
    if (is_dirty_[i]) return;
    is_dirty_[i] = 1;
    dirty_.push_back(i);
}

void DirtyPathUpdater::set_local(uint32_t i, const glm::dmat4& local) {
    mark_dirty(i);
    s_.local[i] = local;
}

UpdateCounts DirtyPathUpdater::update() {
    UpdateCounts c;
    roots_.clear();
    ancestors_.clear();
    if (dirty_.empty()) return c;
    // 1. Dirty subtrees in pre-order; a root inside the last recomputed range is covered.
    std::sort(dirty_.begin(), dirty_.end());
    uint32_t covered_end = 0;
    for (const uint32_t r : dirty_) {
        is_dirty_[r] = 0;
        if (r < covered_end) continue;
        s_.refit_subtree(r);
        roots_.push_back(r);
        covered_end = r + s_.subtree_size[r];
        c.subtree_nodes += s_.subtree_size[r];
        // Ancestors, each listed once: stop at the first one already listed (its own
        // ancestors were listed with it).
        for (int32_t a = s_.parent[r]; a >= 0 && !is_marked_[static_cast<size_t>(a)];
             a = s_.parent[static_cast<size_t>(a)]) {
            is_marked_[static_cast<size_t>(a)] = 1;
            ancestors_.push_back(static_cast<uint32_t>(a));
        }
    }
    dirty_.clear();
    // 2. Children before parents: a child's id is greater than its parent's (pre-order).
    std::sort(ancestors_.begin(), ancestors_.end(), std::greater<>());
    for (const uint32_t a : ancestors_) {
        s_.refit_from_children(a);
        is_marked_[a] = 0;
    }
    c.ancestors = ancestors_.size();
    return c;
}

}  // namespace cad2sg
