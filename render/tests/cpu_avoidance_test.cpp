// The --cull names of the chapter 5 avoidance stages (om, sdb[:CELL], tc[:aggressive]):
// accepted combinations, usage errors, conservativeness flags. Their pixel identity is tested
// in frame_runner_test.cpp (RunnerGl).
#include <gtest/gtest.h>

#include "cad2sg/graph/errors.h"
#include "cad2sg/render/cpu_avoidance.h"
#include "cad2sg/render/frame_runner.h"

using namespace cad2sg;
using namespace cad2sg::render;

TEST(CpuAvoidanceSpec, AcceptsTheStagesInFrontOfATest) {
    EXPECT_NO_THROW(validate_cull_spec("vfc,oq,om"));
    EXPECT_NO_THROW(validate_cull_spec("vfc,oq,om,sdb"));
    EXPECT_NO_THROW(validate_cull_spec("vfc,oqany,sdb:4,tc"));
    EXPECT_NO_THROW(validate_cull_spec("vfc,stencil,om,sdb,tc:aggressive"));
}

TEST(CpuAvoidanceSpec, RejectsBadArgumentsAndStagesWithoutATest) {
    EXPECT_THROW(validate_cull_spec("vfc,om"), UsageError);  // nothing to avoid
    EXPECT_THROW(validate_cull_spec("vfc,oq,om:2"), UsageError);
    EXPECT_THROW(validate_cull_spec("vfc,oq,sdb:0"), UsageError);
    EXPECT_THROW(validate_cull_spec("vfc,oq,sdb:x"), UsageError);
    EXPECT_THROW(validate_cull_spec("vfc,oq,tc:sometimes"), UsageError);
    EXPECT_THROW(validate_cull_spec("vfc,oq,tc,tc:aggressive"), UsageError);  // given twice
}

TEST(CpuAvoidanceSpec, OnlyAggressiveTemporalCoherenceIsNotConservative) {
    EXPECT_TRUE(make_occupancy_map_avoidance()->conservative());
    EXPECT_TRUE(make_software_depth_buffer_avoidance(8)->conservative());
    EXPECT_TRUE(make_temporal_coherence_avoidance(false)->conservative());
    EXPECT_FALSE(make_temporal_coherence_avoidance(true)->conservative());
    EXPECT_EQ(make_software_depth_buffer_avoidance(8)->name(), "sdb");
    EXPECT_EQ(make_software_depth_buffer_avoidance(4)->name(), "sdb:4");
    EXPECT_EQ(make_temporal_coherence_avoidance(true)->name(), "tc:aggressive");
}

TEST(CpuAvoidanceSpec, HelpNamesEveryStage) {
    const std::string h = cull_spec_help();
    for (const char* n : {"om", "sdb", "tc"}) EXPECT_NE(h.find(std::string("  ") + n + " "), std::string::npos) << n;
}
