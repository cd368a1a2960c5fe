#include "cad2sg/render/cpu_avoidance.h"

#include <fmt/format.h>

#include <charconv>

#include "cad2sg/graph/errors.h"
#include "cad2sg/render/occupancy_map.h"
#include "cad2sg/render/software_depth_buffer.h"
#include "cad2sg/render/temporal_coherence.h"
#include "occlusion_techniques.h"

namespace cad2sg::render {
namespace {

class OccupancyMapAvoidance final : public QueryAvoidance {
public:
    [[nodiscard]] std::string name() const override { return "om"; }
    [[nodiscard]] bool conservative() const override { return true; }
    void begin_frame(Frame& fr) override {
        const FrameContext& f = fr.context();
        if (om_.width() != f.width || om_.height() != f.height) om_.resize(f.width, f.height);
        om_.clear();
    }
    Verdict pre_test(Frame& fr, uint32_t node) override {
        // The map must hold every part drawn so far (thesis 5.2: it is updated as geometry is
        // rendered): parts queued since the last test are drawn now, which sets their tiles.
        if (fr.has_pending()) fr.flush();
        return om_.touches_unset(fr.screen_box(node)) ? Verdict::Visible : Verdict::Unknown;
    }
    void on_drawn(Frame& fr, uint32_t part) override {
        if (!fr.is_transparent(part)) om_.set(fr.screen_box(part));  // transparent parts never occlude
    }

private:
    OccupancyMap om_;
};

class SoftwareDepthBufferAvoidance final : public QueryAvoidance {
public:
    explicit SoftwareDepthBufferAvoidance(int cell) : cell_(cell) {}
    [[nodiscard]] std::string name() const override { return cell_ == 8 ? "sdb" : "sdb:" + std::to_string(cell_); }
    [[nodiscard]] bool conservative() const override { return true; }
    void begin_frame(Frame& fr) override {
        const FrameContext& f = fr.context();
        if (sdb_.width() != f.width || sdb_.height() != f.height || sdb_.cell_size() != cell_)
            sdb_.resize(f.width, f.height, cell_);
        sdb_.clear();  // with the frame's depth clear: the invariant D <= s starts trivially
    }
    Verdict pre_test(Frame& fr, uint32_t node) override {
        if (fr.needs_no_test(node)) return Verdict::Unknown;
        return sdb_.occluded(fr.screen_box(node)) ? Verdict::Occluded : Verdict::Unknown;
    }
    void on_result(Frame& fr, uint32_t node, bool visible, bool tested) override {
        // Only a test's "occluded" bounds the depth buffer. The node's own box lies inside the
        // (inflated) box the test drew, which only strengthens the bound.
        if (!tested || visible) return;
        sdb_.insert_occluded(fr.scene().world_bounds[node], fr.context().clip_from_world);
    }

private:
    int cell_;
    SoftwareDepthBuffer sdb_;
};

class TemporalCoherenceAvoidance final : public QueryAvoidance {
public:
    explicit TemporalCoherenceAvoidance(bool aggressive) : tc_(aggressive) {}
    [[nodiscard]] std::string name() const override { return tc_.aggressive() ? "tc:aggressive" : "tc"; }
    [[nodiscard]] bool conservative() const override { return !tc_.aggressive(); }
    void prepare(const Scene& s) override { tc_.resize(s.node_count()); }
    void begin_frame(Frame& fr) override {
        if (!tc_.aggressive()) return;
        const FrameContext& f = fr.context();
        if (om_.width() != f.width || om_.height() != f.height) om_.resize(f.width, f.height);
        om_.clear();
    }
    Verdict pre_test(Frame& fr, uint32_t node) override {
        if (tc_.aggressive() && fr.has_pending()) fr.flush();  // the pre-test sees every part drawn
        const bool occupied = tc_.aggressive() && om_.all_set(fr.screen_box(node));
        switch (tc_.consult(node, fr.index(), occupied)) {
        case TemporalCoherence::Answer::Visible: return Verdict::Visible;
        case TemporalCoherence::Answer::Occluded: return Verdict::Occluded;
        default: return Verdict::Unknown;
        }
    }
    void on_result(Frame& fr, uint32_t node, bool visible, bool tested) override {
        if (tested) tc_.record(node, fr.index(), visible);  // thesis 5.4: query results are kept
    }
    void on_drawn(Frame& fr, uint32_t part) override {
        if (tc_.aggressive() && !fr.is_transparent(part)) om_.set(fr.screen_box(part));
    }

private:
    TemporalCoherence tc_;
    OccupancyMap om_;
};

}  // namespace

std::unique_ptr<QueryAvoidance> make_occupancy_map_avoidance() { return std::make_unique<OccupancyMapAvoidance>(); }
std::unique_ptr<QueryAvoidance> make_software_depth_buffer_avoidance(int cell_size) {
    return std::make_unique<SoftwareDepthBufferAvoidance>(cell_size);
}
std::unique_ptr<QueryAvoidance> make_temporal_coherence_avoidance(bool aggressive) {
    return std::make_unique<TemporalCoherenceAvoidance>(aggressive);
}

void add_cpu_avoidance_techniques(std::vector<Technique>& t) {
    Technique om;
    om.name = "om";
    om.kind = Technique::Kind::Avoidance;
    om.help = "occupancy map: boxes reaching undrawn tiles are visible without a test (thesis 5.2, conservative)";
    om.make_avoidance = [](const std::string& arg, const TechniqueEnv&) -> std::unique_ptr<QueryAvoidance> {
        if (!arg.empty()) throw UsageError(fmt::format("--cull: 'om' takes no ':' argument (got '{}')", arg));
        return make_occupancy_map_avoidance();
    };
    t.push_back(om);
    Technique sdb = om;
    sdb.name = "sdb";
    sdb.help = "sdb[:CELL] software depth buffer of boxes found occluded, CELL px cells (thesis 5.3, conservative, "
               "default 8)";
    sdb.make_avoidance = [](const std::string& arg, const TechniqueEnv&) -> std::unique_ptr<QueryAvoidance> {
        int cell = 8;
        if (!arg.empty()) {
            const auto r = std::from_chars(arg.data(), arg.data() + arg.size(), cell);
            if (r.ec != std::errc() || r.ptr != arg.data() + arg.size() || cell < 1 || cell > 256)
                throw UsageError(fmt::format("--cull: sdb:{}: the cell size must be an integer in [1, 256]", arg));
        }
        return make_software_depth_buffer_avoidance(cell);
    };
    t.push_back(sdb);
    Technique tc = om;
    tc.name = "tc";
    tc.help = "tc[:aggressive] temporal coherence: visible nodes skip 2-4 frames of tests; aggressive: occluded "
              "stay occluded 2 frames over occupied tiles (thesis 5.4; aggressive is not conservative)";
    tc.make_avoidance = [](const std::string& arg, const TechniqueEnv&) -> std::unique_ptr<QueryAvoidance> {
        if (!arg.empty() && arg != "aggressive")
            throw UsageError(fmt::format("--cull: tc:{}: the only argument is 'aggressive'", arg));
        return make_temporal_coherence_avoidance(arg == "aggressive");
    };
    t.push_back(tc);
}

}  // namespace cad2sg::render
