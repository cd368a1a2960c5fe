#include "cad2sg/importers/animation_json.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cad2sg/graph/errors.h"

namespace cad2sg {
namespace {

constexpr uintmax_t kMaxFileBytes = 256ull << 20;
constexpr size_t kMaxFrames = 1'000'000;

/// The node reached from the root by following `path`'s '/'-separated names through
/// children (first child of that name at each level); -1 if none.
int32_t resolve_path(const Scene& s, std::string_view path) {
    if (s.empty()) return -1;
    uint32_t node = 0;
    size_t pos = 0;
    while (pos <= path.size()) {
        size_t slash = path.find('/', pos);
        if (slash == std::string_view::npos) slash = path.size();
        const std::string_view part = path.substr(pos, slash - pos);
        pos = slash + 1;
        if (part.empty()) return -1;
        const uint32_t end = node + s.subtree_size[node];
        int32_t found = -1;
        for (uint32_t c = node + 1; c < end; c += s.subtree_size[c])
            if (s.name[c] == part) {
                found = int32_t(c);
                break;
            }
        if (found < 0) return -1;
        node = uint32_t(found);
    }
    return int32_t(node);
}

}  // namespace

Animation parse_animation_json(std::string_view text, const Scene& s, const std::string& name) {
    auto fail = [&](const std::string& what) { return InputError(name, what); };
    nlohmann::json j;
    try {
        j = nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& e) {
        throw fail(fmt::format("not valid JSON ({})", e.what()));
    }
    if (!j.is_object()) throw fail("expected a JSON object with 'fps' and 'tracks'");
    if (j.contains("unit") && j["unit"] != "m") throw fail("unit must be \"m\" (metres)");
    if (!j.contains("fps") || !j["fps"].is_number()) throw fail("'fps' is missing or not a number");
    const double fps = j["fps"].get<double>();
    if (!(fps > 0.0 && fps <= 1000.0)) throw fail(fmt::format("fps {} is not in (0, 1000]", fps));
    if (!j.contains("tracks") || !j["tracks"].is_array())
        throw fail("'tracks' is missing or not an array");
    const auto& tracks = j["tracks"];
    if (tracks.size() > s.node_count()) throw fail("more tracks than the scene has nodes");
    Animation a;
    a.name = std::filesystem::path(name).filename().string();
    a.fps = fps;
    for (size_t ti = 0; ti < tracks.size(); ++ti) {
        const auto& t = tracks[ti];
        const std::string where = fmt::format("track {}", ti);
        if (!t.is_object() || !t.contains("path") || !t["path"].is_string())
            throw fail(where + ": 'path' is missing or not a string");
        const std::string path = t["path"].get<std::string>();
        const int32_t node = resolve_path(s, path);
        if (node <= 0)
            throw fail(fmt::format("{}: path '{}' names no node of the scene", where, path));
        if (!t.contains("matrices") || !t["matrices"].is_array() || t["matrices"].empty())
            throw fail(fmt::format("{} ('{}'): 'matrices' is missing, empty or not an array", where,
                                   path));
        const auto& mats = t["matrices"];
        if (mats.size() > kMaxFrames)
            throw fail(fmt::format("{} ('{}'): over {} frames", where, path, kMaxFrames));
        if (j.contains("frames") && j["frames"].is_number_unsigned() &&
            j["frames"].get<size_t>() != mats.size())
            throw fail(fmt::format("{} ('{}'): {} matrices but 'frames' says {}", where, path,
                                   mats.size(), j["frames"].get<size_t>()));
        const glm::dmat4 parent_from_world = glm::inverse(s.world[size_t(s.parent[size_t(node)])]);
        NodeTrack tr;
        tr.node = uint32_t(node);
        if (!decompose_trs(s.local[size_t(node)], tr.translation, tr.rotation, tr.scale, 1e-6)) {
            tr.translation = glm::dvec3(s.local[size_t(node)][3]);
        }
        tr.translation_keys.times.reserve(mats.size());
        for (size_t f = 0; f < mats.size(); ++f) {
            const auto& m = mats[f];
            if (!m.is_array() || m.size() != 16)
                throw fail(fmt::format("{} ('{}') frame {}: expected 16 numbers", where, path, f));
            glm::dmat4 w;
            for (int k = 0; k < 16; ++k) {
                if (!m[size_t(k)].is_number())
                    throw fail(fmt::format("{} ('{}') frame {}: element {} is not a number", where,
                                           path, f, k));
                const double v = m[size_t(k)].get<double>();
                if (!std::isfinite(v))
                    throw fail(fmt::format("{} ('{}') frame {}: element {} is not finite", where,
                                           path, f, k));
                w[k / 4][k % 4] = v;
            }
            glm::dvec3 tt, ss;
            glm::dquat rr;
            if (!decompose_trs(parent_from_world * w, tt, rr, ss, 1e-6))
                throw fail(fmt::format("{} ('{}') frame {}: not a rotation, scale and translation",
                                       where, path, f));
            // Keep consecutive quaternions in one hemisphere so that slerp takes the short way.
            if (!tr.rotation_keys.values.empty()) {
                const glm::dvec4& p = tr.rotation_keys.values.back();
                if (p.x * rr.x + p.y * rr.y + p.z * rr.z + p.w * rr.w < 0.0) rr = -rr;
            }
            const double time = double(f) / fps;
            tr.translation_keys.times.push_back(time);
            tr.translation_keys.values.emplace_back(tt, 0.0);
            tr.rotation_keys.times.push_back(time);
            tr.rotation_keys.values.emplace_back(rr.x, rr.y, rr.z, rr.w);
            tr.scale_keys.times.push_back(time);
            tr.scale_keys.values.emplace_back(ss, 0.0);
        }
        a.tracks.push_back(std::move(tr));
    }
    if (!a.tracks.empty())
        a.loop_period = double(a.tracks.front().translation_keys.times.size()) / fps;
    if (const auto problems = a.validate(s); !problems.empty()) throw fail(problems.front());
    return a;
}

Animation load_animation_json(const std::filesystem::path& file, const Scene& s) {
    std::error_code ec;
    const auto st = std::filesystem::status(file, ec);
    if (ec || !std::filesystem::exists(st))
        throw InputError(file.string(), "animation file not found");
    if (!std::filesystem::is_regular_file(st))
        throw InputError(file.string(), "not a regular file");
    const uintmax_t size = std::filesystem::file_size(file, ec);
    if (ec) throw InputError(file.string(), "cannot read the animation file's size");
    if (size > kMaxFileBytes)
        throw InputError(file.string(),
                         fmt::format("animation file over {} MB", kMaxFileBytes >> 20));
    std::ifstream in(file, std::ios::binary);
    if (!in) throw InputError(file.string(), "cannot open the animation file");
    std::string text(size_t(size), '\0');
    in.read(text.data(), std::streamsize(size));
    if (!in) throw InputError(file.string(), "cannot read the animation file");
    return parse_animation_json(text, s, file.string());
}

std::filesystem::path sibling_animation_file(const std::filesystem::path& scene_file) {
    std::filesystem::path p = scene_file;
    p.replace_extension(".anim.json");
    std::error_code ec;
    if (p != scene_file && std::filesystem::is_regular_file(p, ec)) return p;
    return {};
}

}  // namespace cad2sg
