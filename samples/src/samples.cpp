// The sample catalogue and generate(): design -> STEP (+ animation JSON), atomically.
#include "cad2sg/samples/samples.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <fstream>

#include "cad2sg/graph/atomic_file.h"
#include "cad2sg/graph/errors.h"
#include "design.h"

namespace cad2sg::samples {
namespace {

using detail::Design;
using Maker = Design (*)(double, uint64_t);

struct Entry {
    SampleInfo info;
    Maker make;
};

// default_scale and triangles_at_scale_1 are measured by bench/samples_generate.sh (importer
// default deflection) and follow the rule in SampleInfo::default_scale; docs/samples.md has
// the table.
const std::vector<Entry>& entries() {
    static const std::vector<Entry> all = [] {
        std::vector<Entry> e;
        auto add = [&](const char* name, const char* desc, double def, uint64_t tris, Maker m) {
            SampleInfo i;
            i.name = name;
            i.description = desc;
            i.default_scale = def;
            i.triangles_at_scale_1 = tris;
            e.push_back({std::move(i), m});
        };
        add("picker", "cotton picker: closed chassis around rows of spindle drums, thousands of small parts inside",
            0.2, 5396472, detail::make_picker);
        add("boombox", "boom box: case with boards, resistors, capacitors, ICs and speakers inside",
            1.0, 126028, detail::make_boombox);
        add("f1", "Formula One car: body and chassis around engine, gearbox, suspension, driver",
            1.0, 80342, detail::make_f1);
        add("f1anim", "three F1 cars driving a figure eight around two obstacles (+ .anim.json)",
            1.0, 241502, detail::make_f1anim);
        add("city", "city: streets of buildings whose facades occlude the inner streets, cars in the streets",
            1.0, 199964, detail::make_city);
        add("bigcity", "the city tile replicated 4 x 4 (one product, 16 placements) on one ground",
            0.25, 3199244, detail::make_bigcity);
        add("hardcases", "edge cases: 1e6 m offsets beside 1e-5 m parts, mirrored instances, zero-thickness faces, "
            "a part shared 1,000 times, a 200-deep chain, coincident parts",
            1.0, 162996, detail::make_hardcases);
        add("gearbox", "small gearbox: housing, shafts, gears, bearings, shared bolts (samples/data/gearbox.step)",
            1.0, 60150, detail::make_gearbox);
        return e;
    }();
    return all;
}

const Entry& find_entry(std::string_view name) {
    for (const auto& e : entries())
        if (e.info.name == name) return e;
    std::string known;
    for (const auto& e : entries()) known += (known.empty() ? "" : ", ") + e.info.name;
    throw UsageError(fmt::format("unknown sample '{}' (known: {})", name, known));
}

void check_scale(double scale) {
    if (!std::isfinite(scale) || scale <= 0.0)
        throw UsageError(fmt::format("--scale must be a number > 0 (got {})", scale));
    if (scale > 64.0) throw UsageError(fmt::format("--scale {} is too large (at most 64)", scale));
}

Design build(std::string_view name, double scale, uint64_t seed, int detail = 1) {
    const Entry& e = find_entry(name);
    check_scale(scale);
    check_detail(detail);
    Design d = e.make(scale, seed);
    detail::add_detail(d, detail);
    return d;
}

nlohmann::json animation_json(const Design& d) {
    nlohmann::json j;
    j["unit"] = "m";
    j["fps"] = d.fps;
    const size_t frames = d.tracks.empty() ? 0 : d.tracks[0].frames.size();
    j["frames"] = frames;
    j["duration_s"] = frames / d.fps;
    j["matrix_layout"] = "column-major 4x4, node frame -> world, metres";
    const std::string top = d.assemblies[d.top()].name;
    nlohmann::json tracks = nlohmann::json::array();
    for (const auto& t : d.tracks) {
        nlohmann::json tj;
        tj["name"] = t.name;
        tj["path"] = top + "/" + t.name;
        nlohmann::json mats = nlohmann::json::array();
        for (const auto& m : t.frames) {
            nlohmann::json a = nlohmann::json::array();
            for (int c = 0; c < 4; ++c)
                for (int r = 0; r < 4; ++r) {
                    double v = m[c][r];
                    if (c == 3 && r < 3) v *= 0.001;  // mm -> m
                    // Rounded so that the text is the same wherever the last bit of sin/cos differs.
                    a.push_back(std::round(v * 1e9) / 1e9);
                }
            mats.push_back(std::move(a));
        }
        tj["matrices"] = std::move(mats);
        tracks.push_back(std::move(tj));
    }
    j["tracks"] = std::move(tracks);
    return j;
}

}  // namespace

const std::vector<SampleInfo>& catalogue() {
    static const std::vector<SampleInfo> all = [] {
        std::vector<SampleInfo> v;
        for (const auto& e : entries()) v.push_back(e.info);
        return v;
    }();
    return all;
}

const SampleInfo& find_sample(std::string_view name) { return find_entry(name).info; }

void check_detail(int detail) {
    if (detail < 1 || detail > kMaxDetail)
        throw UsageError(fmt::format("--detail must be an integer in [1, {}] (got {})", kMaxDetail, detail));
}

DesignedCounts designed_counts(std::string_view name, double scale, uint64_t seed) {
    return detail::count(build(name, scale, seed));
}

uint64_t estimate_triangles(std::string_view name, double scale, uint64_t seed, int detail) {
    return detail::estimate_design_triangles(build(name, scale, seed, detail));
}

GenerateResult generate(std::string_view name, double scale, uint64_t seed,
                        const std::filesystem::path& out, const ProgressFn& progress, int detail) {
    const auto t0 = std::chrono::steady_clock::now();
    if (out.empty()) throw UsageError("samples: no output path (-o OUT.step)");
    const Design d = build(name, scale, seed, detail);
    GenerateResult res;
    res.counts = detail::count(d);
    spdlog::debug("samples: {} scale {} seed {}: {} parts, {} unique, {} components", name, scale,
                  seed, res.counts.parts, res.counts.unique_parts, res.counts.components);

    AtomicFile step(out);
    detail::write_step(d, step.temp_path(), progress);
    detail::canonicalize_step_file(step.temp_path());
    std::error_code ec;
    res.step_bytes = std::filesystem::file_size(step.temp_path(), ec);
    if (ec) throw OutputError(out.string() + ": STEP file was not written");

    std::optional<AtomicFile> anim;
    if (!d.tracks.empty()) {
        std::filesystem::path ap = out;
        ap.replace_extension(".anim.json");
        anim.emplace(ap);
        std::ofstream f(anim->temp_path());
        f << animation_json(d).dump(1) << "\n";
        f.close();
        if (!f) throw OutputError(ap.string() + ": cannot write animation JSON");
    }
    // The STEP file first; if the side file then cannot be committed, the STEP file goes too:
    // on failure nothing is left (a pair is complete or absent).
    step.commit();
    if (anim) {
        try {
            anim->commit();
        } catch (...) {
            std::error_code rm;
            std::filesystem::remove(out, rm);
            throw;
        }
    }
    res.files.push_back(out);
    if (anim) res.files.push_back(anim->target());
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return res;
}

}  // namespace cad2sg::samples
