// Each sample at a small scale is generated, imported with cad2sg's importer and read back with
// OpenCASCADE's own XDE reader, and checked against its design: part and unique-part counts,
// depth, bounds, names and colors; the same seed gives the same bytes, another seed other bytes.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cad2sg/graph/errors.h"
#include "cad2sg/importers/importer.h"
#include "cad2sg/samples/samples.h"

namespace fs = std::filesystem;
using namespace cad2sg;

namespace {

fs::path temp_dir() {
    static const fs::path dir = [] {
        fs::path d = fs::temp_directory_path() / ("cad2sg-samples-tests-" + std::to_string(::getpid()));
        fs::create_directories(d);
        return d;
    }();
    return dir;
}

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

struct Case {
    const char* name;
    double scale;
};
// Small scales: every sample's character at a few hundred to a few thousand parts.
const Case kCases[] = {{"picker", 0.02}, {"boombox", 0.1}, {"f1", 0.1},        {"f1anim", 0.1},
                       {"city", 0.05},   {"bigcity", 0.02}, {"hardcases", 0.1}, {"gearbox", 1.0}};

class SampleTest : public ::testing::TestWithParam<Case> {};

}  // namespace

TEST(SamplesCatalogue, ListsEverySampleWithADefaultScale) {
    const auto& all = samples::catalogue();
    ASSERT_EQ(all.size(), 8u);
    for (const auto& s : all) {
        EXPECT_GT(s.default_scale, 0.0) << s.name;
        EXPECT_LE(s.default_scale, 1.0) << s.name;
        EXPECT_FALSE(s.description.empty()) << s.name;
        EXPECT_FALSE(s.depth_complexity.has_value()) << s.name << ": only the renderer may fill this";
        // The default-scale rule: at most ~1 M triangles drawn (linear estimate from scale 1).
        EXPECT_LE(s.default_scale * s.triangles_at_scale_1, 1.2e6) << s.name;
    }
}

TEST(SamplesCatalogue, ThesisSizesAtScaleOne) {
    EXPECT_EQ(samples::designed_counts("picker", 1.0).parts, 13270u);
    EXPECT_EQ(samples::designed_counts("boombox", 1.0).parts, 530u);
    EXPECT_EQ(samples::designed_counts("f1", 1.0).parts, 306u);
    EXPECT_EQ(samples::designed_counts("city", 1.0).parts, 1900u);
    EXPECT_EQ(samples::designed_counts("bigcity", 1.0).parts, 30385u);
    EXPECT_EQ(samples::designed_counts("f1anim", 1.0).parts, 3u * 306u + 3u);
    const auto hc = samples::designed_counts("hardcases", 1.0);
    EXPECT_GE(hc.parts, 1200u);  // 1,000 shared bolts + 200 chain markers + the rest
    EXPECT_EQ(hc.depth, 201u);   // the chain is 200 deep under the top assembly
}

TEST(SamplesCatalogue, ScaleMultipliesPartCounts) {
    for (const char* n : {"picker", "boombox", "city", "hardcases"}) {
        const auto small = samples::designed_counts(n, 0.25), big = samples::designed_counts(n, 1.0);
        EXPECT_LT(small.parts, big.parts) << n;
        EXPECT_GT(samples::designed_counts(n, 2.0).parts, big.parts) << n;
    }
}

TEST(SamplesErrors, UnknownNameIsAUsageErrorNamingTheKnownSamples) {
    try {
        (void)samples::designed_counts("tractor", 1.0);
        FAIL() << "no error";
    } catch (const UsageError& e) {
        EXPECT_NE(std::string(e.what()).find("unknown sample 'tractor'"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("picker"), std::string::npos) << e.what();
    }
}

TEST(SamplesErrors, NonPositiveScaleIsAUsageError) {
    EXPECT_THROW((void)samples::designed_counts("f1", 0.0), UsageError);
    EXPECT_THROW((void)samples::designed_counts("f1", -1.0), UsageError);
    EXPECT_THROW((void)samples::designed_counts("f1", std::nan("")), UsageError);
    EXPECT_THROW(samples::generate("f1", 0.0, 1, temp_dir() / "bad.step"), UsageError);
    EXPECT_FALSE(fs::exists(temp_dir() / "bad.step"));
}

TEST(SamplesErrors, UnwritablePathIsAnOutputErrorAndLeavesNothing) {
    const fs::path out = temp_dir() / "no-such-dir" / "x.step";
    EXPECT_THROW(samples::generate("gearbox", 1.0, 1, out), OutputError);
    EXPECT_FALSE(fs::exists(out));
    EXPECT_FALSE(fs::exists(out.parent_path()));
}

TEST_P(SampleTest, ImportsAsDesigned) {
    const Case c = GetParam();
    const fs::path out = temp_dir() / (std::string(c.name) + ".step");
    const auto res = samples::generate(c.name, c.scale, 7, out);
    ASSERT_TRUE(fs::exists(out));
    EXPECT_EQ(res.step_bytes, fs::file_size(out));
    const auto& want = res.counts;
    EXPECT_GT(want.parts, 0u);

    // OpenCASCADE's own reader sees the designed structure.
    const auto back = samples::inspect_step(out);
    EXPECT_EQ(back.parts, want.parts);
    EXPECT_EQ(back.unique_parts, want.unique_parts);
    EXPECT_EQ(back.depth, want.depth);
    EXPECT_GE(back.named, want.unique_parts + want.assemblies);
    // Colors come back on the part labels or on their solids' sub-shape labels.
    EXPECT_GT(back.colored_parts, 0u);
    EXPECT_LE(back.colored_parts, want.unique_parts);
    EXPECT_TRUE(want.bounds.contains(back.bounds, 1e-6)) << c.name;

    // cad2sg's importer: one geometry node per part instance, one mesh per part product, the
    // root node above the top assembly.
    ImportOptions opt;
    ImportReport rep;
    const Scene s = import_file(out, opt, rep);
    const SceneStats st = compute_stats(s);
    EXPECT_EQ(st.parts, want.parts);
    EXPECT_EQ(st.meshes, want.unique_parts);
    EXPECT_EQ(st.max_depth, want.depth + 1);
    EXPECT_GT(st.triangles, 0u);
    EXPECT_TRUE(s.validate().empty());
    // The tessellation lies inside the conservative designed box and spans most of it.
    EXPECT_TRUE(want.bounds.contains(st.bounds, 1e-6)) << c.name;
    EXPECT_GT(st.bounds.diagonal(), 0.9 * want.bounds.diagonal()) << c.name;
}

TEST_P(SampleTest, SameSeedSameBytesOtherSeedOtherBytes) {
    const Case c = GetParam();
    const fs::path a = temp_dir() / (std::string(c.name) + "-a.step");
    const fs::path b = temp_dir() / (std::string(c.name) + "-b.step");
    const fs::path o = temp_dir() / (std::string(c.name) + "-o.step");
    samples::generate(c.name, c.scale, 42, a);
    samples::generate(c.name, c.scale, 42, b);
    samples::generate(c.name, c.scale, 43, o);
    const std::string sa = slurp(a);
    // Compared as booleans: gtest would print megabytes of diff.
    EXPECT_TRUE(sa == slurp(b)) << c.name << ": same seed must give the same bytes";
    EXPECT_TRUE(sa != slurp(o)) << c.name << ": another seed must give another file";
    EXPECT_EQ(sa.find(temp_dir().string()), std::string::npos) << "the temporary path leaked into the file";
}

INSTANTIATE_TEST_SUITE_P(All, SampleTest, ::testing::ValuesIn(kCases),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(SamplesGearbox, RegeneratingGivesTheCommittedFile) {
    const fs::path committed = fs::path(CAD2SG_SOURCE_DIR) / "samples/data/gearbox.step";
    ASSERT_TRUE(fs::exists(committed));
    const fs::path out = temp_dir() / "gearbox-regen.step";
    samples::generate("gearbox", 1.0, 1, out);
    EXPECT_TRUE(slurp(out) == slurp(committed))
        << "samples/data/gearbox.step is stale: regenerate it with "
           "`cad2sg samples gearbox -o samples/data/gearbox.step`";
    EXPECT_LT(fs::file_size(committed), 500u * 1024u);
}

TEST(SamplesF1Anim, WritesPerFrameTransformsOfTheThreeCars) {
    const fs::path out = temp_dir() / "anim.step";
    const auto res = samples::generate("f1anim", 0.1, 1, out);
    ASSERT_EQ(res.files.size(), 2u);
    EXPECT_EQ(res.files[1], temp_dir() / "anim.anim.json");
    const auto j = nlohmann::json::parse(slurp(res.files[1]));
    EXPECT_EQ(j["unit"], "m");
    ASSERT_EQ(j["tracks"].size(), 3u);
    const size_t frames = j["frames"];
    EXPECT_GE(frames, 100u);
    for (const auto& t : j["tracks"]) {
        EXPECT_EQ(t["path"].get<std::string>(), "f1anim/" + t["name"].get<std::string>());
        ASSERT_EQ(t["matrices"].size(), frames);
        for (const auto& m : t["matrices"]) ASSERT_EQ(m.size(), 16u);
    }
    // The cars move: frame 0 and frame N/2 differ in translation.
    const auto& m = j["tracks"][0]["matrices"];
    EXPECT_NE(m[0][12].get<double>(), m[frames / 2][12].get<double>());
    // ... nose first: a car's nose is at its local x = 0 and its rear wing at x ~ 5 m, so
    // the local -x axis (column 0 negated; column-major) points the way the car moves.
    for (const auto& t : j["tracks"]) {
        const auto& mt = t["matrices"];
        for (size_t f = 0; f + 1 < frames; ++f) {
            const double mx = mt[f + 1][12].get<double>() - mt[f][12].get<double>();
            const double my = mt[f + 1][13].get<double>() - mt[f][13].get<double>();
            const double nx = -mt[f][0].get<double>(), ny = -mt[f][1].get<double>();
            ASSERT_GT(mx * nx + my * ny, 0.0) << t["name"] << " frame " << f;
        }
    }
}

TEST(SamplesHardcases, SpansTwelveOrdersOfMagnitude) {
    const fs::path out = temp_dir() / "hard.step";
    samples::generate("hardcases", 0.1, 1, out);
    ImportOptions opt;
    ImportReport rep;
    const Scene s = import_file(out, opt, rep);
    const SceneStats st = compute_stats(s);
    EXPECT_GT(st.bounds.max.x, 1e6);  // the far pair at 1e6 m
    // The 1e-5 m cube is kept as its own mesh with triangles.
    bool tiny = false;
    for (const auto& m : s.meshes)
        if (m.triangle_count() > 0 && m.bounds.diagonal() < 1e-4 && m.bounds.diagonal() > 1e-6) tiny = true;
    EXPECT_TRUE(tiny);
}

// --detail (issue 12 section 3): heavier geometry, same structure.
TEST(SamplesDetail, LevelOneIsTheSampleAsDesigned) {
    const fs::path committed = fs::path(CAD2SG_SOURCE_DIR) / "samples/data/gearbox.step";
    const fs::path out = temp_dir() / "gearbox-detail1.step";
    samples::generate("gearbox", 1.0, 1, out, {}, 1);
    EXPECT_TRUE(slurp(out) == slurp(committed));
}

TEST(SamplesDetail, OutOfRangeLevelIsAUsageError) {
    EXPECT_THROW(samples::check_detail(0), UsageError);
    EXPECT_THROW(samples::check_detail(samples::kMaxDetail + 1), UsageError);
    EXPECT_NO_THROW(samples::check_detail(samples::kMaxDetail));
    EXPECT_THROW((void)samples::estimate_triangles("gearbox", 1.0, 1, -3), UsageError);
    EXPECT_THROW(samples::generate("gearbox", 1.0, 1, temp_dir() / "bad-detail.step", {}, 0), UsageError);
    EXPECT_FALSE(fs::exists(temp_dir() / "bad-detail.step"));
}

TEST(SamplesDetail, MultipliesTrianglesAndKeepsTheParts) {
    for (const Case c : {Case{"city", 0.05}, Case{"picker", 0.02}}) {
        const uint64_t t1 = samples::estimate_triangles(c.name, c.scale, 1);
        const uint64_t t4 = samples::estimate_triangles(c.name, c.scale, 1, 4);
        const double ratio = double(t4) / double(t1);
        EXPECT_GT(ratio, 2.5) << c.name << ": " << t1 << " -> " << t4;
        EXPECT_LT(ratio, 5.5) << c.name << ": " << t1 << " -> " << t4;
    }
}

TEST(SamplesDetail, DetailedFileImportsWithTheSamePartsAndIsDeterministic) {
    const fs::path a = temp_dir() / "gearbox-d3-a.step", b = temp_dir() / "gearbox-d3-b.step";
    const auto res = samples::generate("gearbox", 1.0, 1, a, {}, 3);
    samples::generate("gearbox", 1.0, 1, b, {}, 3);
    EXPECT_TRUE(slurp(a) == slurp(b)) << "same detail, same bytes";
    const auto plain = samples::designed_counts("gearbox", 1.0, 1);
    EXPECT_EQ(res.counts.parts, plain.parts);
    EXPECT_EQ(res.counts.unique_parts, plain.unique_parts);
    ImportOptions opt;
    ImportReport rep;
    const Scene s = import_file(a, opt, rep);
    const SceneStats st = compute_stats(s);
    EXPECT_EQ(st.parts, plain.parts);
    EXPECT_EQ(st.meshes, plain.unique_parts);
    EXPECT_TRUE(s.validate().empty());
    EXPECT_GT(double(st.triangles), 2.0 * double(samples::find_sample("gearbox").triangles_at_scale_1));
    EXPECT_TRUE(res.counts.bounds.contains(st.bounds, 1e-6));
}
