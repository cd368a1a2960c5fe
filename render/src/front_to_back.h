#pragma once
/// The front-to-back priority queue shared by the occlusion traversals (f2b, odt, CHC++,
/// Hi-Z's phase 2): nodes ordered by the distance from the eye to the nearest point of their
/// world box (thesis 4.5 and 6.3), each carrying the immediate stages' state words handed
/// down by its parent. Internal to render/.
#include <algorithm>
#include <cstdint>
#include <vector>

#include "cad2sg/render/cull.h"
#include "cad2sg/render/frame_runner.h"

namespace cad2sg::render {

struct TraversalEntry {
    double dist = 0.0;  ///< Frame::nearest_distance of `node`
    uint32_t node = 0;
    bool staged = false;  ///< odt: the immediate stages ran; `state` holds the handed-down words
    uint32_t state[CullPipeline::kMaxStages]{};  ///< inherited (or handed down once staged)

    /// Order of the queue: the nearer first, ties by node id (a deterministic order).
    [[nodiscard]] static bool farther(const TraversalEntry& a, const TraversalEntry& b) {
        return a.dist != b.dist ? a.dist > b.dist : a.node > b.node;
    }
    /// The root of `fr`'s scene with the root's state words.
    [[nodiscard]] static TraversalEntry root(const Frame& fr) {
        TraversalEntry r;
        r.node = 0;
        r.dist = fr.nearest_distance(0);
        fr.root_states(r.state);
        return r;
    }
};

/// Sorts `v` nearest first (TraversalEntry::farther's order).
inline void sort_front_to_back(std::vector<TraversalEntry>& v) {
    std::sort(v.begin(), v.end(), [](const TraversalEntry& a, const TraversalEntry& b) {
        return TraversalEntry::farther(b, a);
    });
}

/// A binary heap of TraversalEntry, nearest on top. Its storage is kept between frames.
class FrontToBackQueue {
  public:
    void clear() { heap_.clear(); }
    [[nodiscard]] bool empty() const { return heap_.empty(); }
    [[nodiscard]] size_t size() const { return heap_.size(); }
    void push(const TraversalEntry& e) {
        heap_.push_back(e);
        std::push_heap(heap_.begin(), heap_.end(), TraversalEntry::farther);
    }
    /// Removes and returns the nearest entry; the queue must not be empty.
    TraversalEntry pop() {
        std::pop_heap(heap_.begin(), heap_.end(), TraversalEntry::farther);
        TraversalEntry e = heap_.back();
        heap_.pop_back();
        return e;
    }

  private:
    std::vector<TraversalEntry> heap_;
};

}  // namespace cad2sg::render
