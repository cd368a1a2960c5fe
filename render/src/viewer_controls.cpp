#include "cad2sg/render/viewer_controls.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "cad2sg/graph/errors.h"
#include "cad2sg/render/frame_runner.h"

namespace cad2sg::render {
namespace {

std::string base_of(const std::string& item) { return item.substr(0, item.find(':')); }

const Technique* technique(const std::string& name) {
    for (const Technique& t : techniques())
        if (t.name == name) return &t;
    return nullptr;
}

bool is_kind(const std::string& item, Technique::Kind k) {
    const Technique* t = technique(base_of(item));
    return t && t->kind == k;
}

}  // namespace

std::vector<std::string> spec_items(const std::string& spec) {
    std::vector<std::string> out;
    if (spec.empty() || spec == "none") return out;
    size_t pos = 0;
    while (pos <= spec.size()) {
        size_t comma = spec.find(',', pos);
        if (comma == std::string::npos) comma = spec.size();
        if (comma > pos) out.push_back(spec.substr(pos, comma - pos));
        pos = comma + 1;
    }
    return out;
}

std::string join_spec(const std::vector<std::string>& items) {
    if (items.empty()) return "none";
    std::string s;
    for (const auto& i : items) s += (s.empty() ? "" : ",") + i;
    return s;
}

bool spec_has(const std::string& spec, const std::string& name) {
    const auto items = spec_items(spec);
    return std::any_of(items.begin(), items.end(), [&](const std::string& i) { return base_of(i) == name; });
}

std::string toggle_technique(const std::string& spec, const std::string& name, const std::string& item) {
    std::vector<std::string> items = spec_items(spec);
    const auto it = std::find_if(items.begin(), items.end(), [&](const std::string& i) { return base_of(i) == name; });
    if (it != items.end()) {
        items.erase(it);
        return join_spec(items);
    }
    const std::string add = item.empty() ? name : item;
    const Technique* t = technique(name);
    if (t && (t->kind == Technique::Kind::Test || t->kind == Technique::Kind::Traversal)) {
        const Technique::Kind k = t->kind;
        std::erase_if(items, [&](const std::string& i) { return is_kind(i, k); });
    }
    if (t && t->kind == Technique::Kind::Stage) {
        // After the last immediate stage.
        auto pos = items.begin();
        for (auto i = items.begin(); i != items.end(); ++i)
            if (is_kind(*i, Technique::Kind::Stage)) pos = i + 1;
        items.insert(pos, add);
    } else {
        items.push_back(add);
    }
    return join_spec(items);
}

std::vector<std::string> occlusion_choices() {
    std::vector<std::string> out{""};
    for (const Technique& t : techniques())
        if (t.kind == Technique::Kind::Test) out.push_back(t.name);
    for (const Technique& t : techniques())
        if (t.kind == Technique::Kind::Traversal) out.push_back(t.name);
    return out;
}

std::string occlusion_choice(const std::string& spec) {
    const auto items = spec_items(spec);
    for (const auto& i : items)
        if (is_kind(i, Technique::Kind::Test)) return base_of(i);
    for (const auto& i : items)
        if (is_kind(i, Technique::Kind::Traversal)) return base_of(i);
    return "";
}

std::string with_occlusion(const std::string& spec, const std::string& choice) {
    std::vector<std::string> items = spec_items(spec);
    std::erase_if(items, [](const std::string& i) {
        return is_kind(i, Technique::Kind::Test) || is_kind(i, Technique::Kind::Traversal);
    });
    const Technique* t = choice.empty() ? nullptr : technique(choice);
    const bool tests = t && (t->kind == Technique::Kind::Test || (t->kind == Technique::Kind::Traversal && t->needs_test));
    if (!tests) std::erase_if(items, [](const std::string& i) { return is_kind(i, Technique::Kind::Avoidance); });
    if (t) {
        // The test or traversal goes before the avoidance stages (as `--cull vfc,oq,tc` reads).
        auto pos = std::find_if(items.begin(), items.end(),
                                [](const std::string& i) { return is_kind(i, Technique::Kind::Avoidance); });
        items.insert(pos, choice);
    }
    return join_spec(items);
}

std::string cycle_occlusion(const std::string& spec) {
    const auto choices = occlusion_choices();
    const auto it = std::find(choices.begin(), choices.end(), occlusion_choice(spec));
    const size_t next = it == choices.end() ? 0 : size_t(it - choices.begin() + 1) % choices.size();
    return with_occlusion(spec, choices[next]);
}

std::string accept_spec(const std::string& current, const std::string& next, std::string& why) {
    try {
        validate_cull_spec(next, true);
    } catch (const UsageError& e) {
        why = e.what();
        return current;
    }
    why.clear();
    return next;
}

std::string spec_after_key(const std::string& spec, char key, int contribution_pixels) {
    switch (key) {
        case 'V': return toggle_technique(spec, "vfc");
        case 'B': return toggle_technique(spec, "backface");
        case 'C': return toggle_technique(spec, "contribution", fmt::format("contribution:{}", contribution_pixels));
        case 'O': return cycle_occlusion(spec);
        case 'T': return toggle_technique(spec, "tc");
        default: return spec;
    }
}

std::vector<std::string> panel_lines(const FrameStats& st, double frame_ms, const std::string& spec, bool animated,
                                     bool playing, double anim_time_s) {
    std::vector<std::string> out;
    out.push_back(fmt::format("{:.2f} ms  {:.1f} fps", frame_ms, frame_ms > 0.0 ? 1000.0 / frame_ms : 0.0));
    out.push_back("cull " + spec);
    out.push_back(fmt::format("parts drawn {}  triangles {}  draw calls {}", st.parts_drawn, st.triangles,
                              st.draw_calls));
    const uint64_t saved = std::accumulate(st.saved.begin(), st.saved.end(), uint64_t(0));
    out.push_back(fmt::format("queries {}  occluded {}  saved {}", st.queries, st.queries_occluded, saved));
    out.push_back(fmt::format("nodes updated {}", st.nodes_updated));
    if (animated) out.push_back(fmt::format("animation {:.2f} s  {}", anim_time_s, playing ? "playing" : "paused"));
    return out;
}

void PlaybackClock::advance(double dt_s) {
    if (playing && std::isfinite(dt_s) && dt_s > 0.0) time_s += dt_s;
}

}  // namespace cad2sg::render
