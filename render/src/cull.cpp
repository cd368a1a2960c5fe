#include "cad2sg/render/cull.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>

#include "cad2sg/graph/errors.h"
#include "cad2sg/render/normal_cone.h"
#include "cad2sg/render/screen_box.h"

namespace cad2sg::render {

FrameContext FrameContext::make(const Scene& s, const Camera& camera, int width, int height) {
    FrameContext f;
    f.scene = &s;
    f.camera = camera;
    f.width = width;
    f.height = height;
    f.view = view_matrix(camera);
    f.projection = projection_matrix(camera, double(width) / double(std::max(height, 1)));
    f.clip_from_world = f.projection * f.view;
    f.frustum = Frustum(f.clip_from_world);
    return f;
}

void CullPipeline::add(std::unique_ptr<CullStage> stage) {
    if (stages_.size() >= kMaxStages)
        throw UsageError(fmt::format("at most {} culling stages can be combined", kMaxStages));
    stages_.push_back(std::move(stage));
}

std::vector<std::string> CullPipeline::stage_names() const {
    std::vector<std::string> n;
    for (const auto& s : stages_) n.push_back(s->name());
    return n;
}

std::string CullPipeline::name() const {
    if (stages_.empty()) return "none";
    std::string r;
    for (const auto& s : stages_) {
        if (!r.empty()) r += ',';
        r += s->name();
    }
    return r;
}

bool CullPipeline::conservative() const {
    return std::all_of(stages_.begin(), stages_.end(), [](const auto& s) { return s->conservative(); });
}

void CullPipeline::prepare(const Scene& s) {
    for (auto& st : stages_) st->prepare(s);
}

void CullPipeline::begin_frame(const FrameContext& f, uint32_t* root_states, CullCounters& counters) {
    counters.culled.assign(stages_.size(), 0);
    counters.nodes_visited = 0;
    for (size_t k = 0; k < stages_.size(); ++k) {
        stages_[k]->begin_frame(f);
        root_states[k] = stages_[k]->root_state();
    }
}

bool CullPipeline::visit(const FrameContext& f, uint32_t i, const uint32_t* inherited, uint32_t* handed_down,
                         CullCounters& counters) {
    ++counters.nodes_visited;
    for (size_t k = 0; k < stages_.size(); ++k) {
        if (!stages_[k]->visit(f, i, inherited[k], handed_down[k])) {
            ++counters.culled[k];
            return false;
        }
    }
    return true;
}

void CullPipeline::cull(const FrameContext& f, std::vector<uint32_t>& visible, CullCounters& counters) {
    const Scene& s = *f.scene;
    const size_t ns = stages_.size();
    counters.culled.assign(ns, 0);
    counters.nodes_visited = 0;
    for (auto& st : stages_) st->begin_frame(f);
    const uint32_t n = static_cast<uint32_t>(s.node_count());
    if (n == 0) return;
    CullStage* stages[kMaxStages];
    for (size_t k = 0; k < ns; ++k) stages[k] = stages_[k].get();

    // Stack of open subtrees: [.., end) with the states their children inherit.
    stack_.clear();
    StackEntry root{n, {}};
    for (size_t k = 0; k < ns; ++k) root.state[k] = stages[k]->root_state();
    stack_.push_back(root);
    const uint32_t* subtree = s.subtree_size.data();
    const NodeKind* kind = s.kind.data();
    uint64_t visited = 0;
    uint32_t i = 0;
    while (i < n) {
        while (stack_.back().end <= i) stack_.pop_back();
        const StackEntry& top = stack_.back();
        uint32_t out[kMaxStages];
        ++visited;
        bool keep = true;
        for (size_t k = 0; k < ns; ++k) {
            if (!stages[k]->visit(f, i, top.state[k], out[k])) {
                ++counters.culled[k];
                keep = false;
                break;
            }
        }
        if (!keep) {
            i += subtree[i];
            continue;
        }
        if (kind[i] == NodeKind::Geometry && s.mesh[i] >= 0) visible.push_back(i);
        if (subtree[i] > 1) {
            StackEntry e;
            e.end = i + subtree[i];
            for (size_t k = 0; k < ns; ++k) e.state[k] = out[k];
            stack_.push_back(e);
        }
        ++i;
    }
    counters.nodes_visited = visited;
}

namespace {

class FrustumStage final : public CullStage {
public:
    std::string name() const override { return "vfc"; }
    bool conservative() const override { return true; }
    uint32_t root_state() const override { return Frustum::kAllPlanes; }
    bool visit(const FrameContext& f, uint32_t i, uint32_t mask, uint32_t& out) override {
        if (mask == 0) {  // a parent is inside every plane
            out = 0;
            return true;
        }
        if (!f.frustum.test(f.scene->world_bounds[i], mask)) return false;
        out = mask;
        return true;
    }
};

class BackfaceStage final : public CullStage {
public:
    explicit BackfaceStage(bool gl_face_culling) : gl_face_culling_(gl_face_culling) {}
    std::string name() const override { return "backface"; }
    bool conservative() const override { return true; }

    void prepare(const Scene& s) override {
        std::vector<NormalCone> mesh_cones(s.meshes.size());
        std::vector<bool> mesh_single_sided(s.meshes.size(), true);
        for (size_t m = 0; m < s.meshes.size(); ++m) {
            mesh_cones[m] = compute_normal_cone(s.meshes[m]);
            for (const auto& p : s.meshes[m].primitives)
                if (p.material >= 0 && size_t(p.material) < s.materials.size() &&
                    s.materials[p.material].double_sided)
                    mesh_single_sided[m] = false;
        }
        slot_.assign(s.node_count(), -1);
        cones_.clear();
        eye_from_world_.clear();
        for (uint32_t i = 0; i < s.node_count(); ++i) {
            const int32_t m = s.mesh[i];
            if (s.kind[i] != NodeKind::Geometry || m < 0 || !mesh_cones[m].valid) continue;
            const int32_t ov = s.material_override[i];
            const bool single = ov >= 0 ? !(size_t(ov) < s.materials.size() && s.materials[ov].double_sided)
                                        : mesh_single_sided[m];
            if (!single) continue;
            slot_[i] = static_cast<int32_t>(cones_.size());
            cones_.push_back(mesh_cones[m]);
            eye_from_world_.push_back(glm::inverse(s.world[i]));
        }
    }
    bool visit(const FrameContext& f, uint32_t i, uint32_t, uint32_t& out) override {
        out = 0;
        if (!gl_face_culling_) return true;
        const int32_t k = slot_[i];
        if (k < 0) return true;
        const glm::dvec3 eye = glm::dvec3(eye_from_world_[k] * glm::dvec4(f.camera.eye, 1.0));
        return !cone_backfacing(cones_[k], eye);
    }

private:
    bool gl_face_culling_;
    std::vector<int32_t> slot_;
    std::vector<NormalCone> cones_;
    std::vector<glm::dmat4> eye_from_world_;
};

class ContributionStage final : public CullStage {
public:
    explicit ContributionStage(int min_pixels) : min_pixels_(min_pixels) {}
    std::string name() const override { return fmt::format("contribution:{}", min_pixels_); }
    bool conservative() const override { return false; }
    bool visit(const FrameContext& f, uint32_t i, uint32_t, uint32_t& out) override {
        out = 0;
        const ScreenBox b = project_box(f.scene->world_bounds[i], f.clip_from_world, f.width, f.height);
        return b.visible && b.pixel_count() >= min_pixels_;
    }

private:
    int min_pixels_;
};

}  // namespace

std::unique_ptr<CullStage> make_frustum_stage() { return std::make_unique<FrustumStage>(); }
std::unique_ptr<CullStage> make_backface_stage(bool gl_face_culling) {
    return std::make_unique<BackfaceStage>(gl_face_culling);
}
std::unique_ptr<CullStage> make_contribution_stage(int min_pixels) {
    return std::make_unique<ContributionStage>(min_pixels);
}

CullPipeline make_pipeline(const std::string& spec, bool gl_face_culling) {
    CullPipeline p;
    if (spec.empty() || spec == "none") return p;
    std::vector<std::string> seen;
    size_t pos = 0;
    while (pos <= spec.size()) {
        size_t comma = spec.find(',', pos);
        if (comma == std::string::npos) comma = spec.size();
        std::string item = spec.substr(pos, comma - pos);
        pos = comma + 1;
        std::string base = item.substr(0, item.find(':'));
        if (std::find(seen.begin(), seen.end(), base) != seen.end())
            throw UsageError(fmt::format("--cull {}: stage '{}' given twice", spec, base));
        seen.push_back(base);
        if (item == "vfc") {
            p.add(make_frustum_stage());
        } else if (item == "backface") {
            p.add(make_backface_stage(gl_face_culling));
        } else if (base == "contribution") {
            int n = 4;
            if (item.size() > base.size()) {
                const std::string num = item.substr(base.size() + 1);
                auto [ptr, ec] = std::from_chars(num.data(), num.data() + num.size(), n);
                if (ec != std::errc() || ptr != num.data() + num.size() || n < 1)
                    throw UsageError(fmt::format("--cull {}: '{}' needs a pixel count >= 1 (contribution:N)", spec, item));
            }
            p.add(make_contribution_stage(n));
        } else {
            throw UsageError(fmt::format("--cull {}: unknown stage '{}' (none, vfc, backface, contribution[:N])",
                                         spec, item));
        }
    }
    return p;
}

}  // namespace cad2sg::render
