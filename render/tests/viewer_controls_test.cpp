// `cad2sg view`'s key and panel logic without a window (viewer_controls.h): toggling stages
// keeps the rest of the spec, the O key visits every test and traversal and comes back,
// invalid combinations are refused with the reason, and the panel shows the counters.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>

#include "cad2sg/render/frame_runner.h"
#include "cad2sg/render/viewer_controls.h"

using namespace cad2sg::render;
using ::testing::HasSubstr;

TEST(ViewerControls, SpecItemsRoundTrip) {
    EXPECT_TRUE(spec_items("none").empty());
    EXPECT_EQ(spec_items("vfc,oq:0,tc"), (std::vector<std::string>{"vfc", "oq:0", "tc"}));
    EXPECT_EQ(join_spec({}), "none");
    EXPECT_EQ(join_spec(spec_items("vfc,backface,odt")), "vfc,backface,odt");
    EXPECT_TRUE(spec_has("vfc,oq:4", "oq"));
    EXPECT_FALSE(spec_has("vfc,oqany", "oq"));
}

TEST(ViewerControls, TogglingAStageKeepsTheRestOfTheSpec) {
    // V off and on again: the occlusion test and its avoidance stage stay, vfc comes back
    // among the immediate stages (before the test, as the pipeline runs them).
    const std::string off = spec_after_key("vfc,backface,oq:0,tc", 'V', 4);
    EXPECT_EQ(off, "backface,oq:0,tc");
    EXPECT_EQ(spec_after_key(off, 'V', 4), "backface,vfc,oq:0,tc");
    EXPECT_EQ(spec_after_key("vfc", 'C', 8), "vfc,contribution:8");
    EXPECT_EQ(spec_after_key("vfc,contribution:8", 'C', 8), "vfc");
    EXPECT_EQ(spec_after_key("vfc", 'B', 4), "vfc,backface");
    EXPECT_EQ(spec_after_key("vfc", 'V', 4), "none");
    EXPECT_EQ(spec_after_key("vfc,oq", 'T', 4), "vfc,oq,tc");
    EXPECT_EQ(spec_after_key("vfc,oq", 'X', 4), "vfc,oq");  // not a key of the viewer
    // A second test replaces the first.
    EXPECT_EQ(toggle_technique("vfc,oq,tc", "stencil"), "vfc,tc,stencil");
}

TEST(ViewerControls, OcclusionKeyVisitsEveryTestAndTraversalThenNone) {
    const std::vector<std::string> choices = occlusion_choices();
    ASSERT_GE(choices.size(), 5u);
    EXPECT_EQ(choices.front(), "");
    std::set<std::string> expected;
    for (const Technique& t : techniques())
        if (t.kind == Technique::Kind::Test || t.kind == Technique::Kind::Traversal) expected.insert(t.name);
    std::set<std::string> seen;
    std::string spec = "vfc,backface";
    for (size_t i = 0; i + 1 < choices.size(); ++i) {
        spec = cycle_occlusion(spec);
        const std::string c = occlusion_choice(spec);
        seen.insert(c);
        EXPECT_TRUE(spec_has(spec, "vfc") && spec_has(spec, "backface")) << spec;
        std::string why;
        EXPECT_EQ(accept_spec("vfc", spec, why), spec) << why;  // every stop is a valid spec
    }
    EXPECT_EQ(seen, expected);
    EXPECT_EQ(cycle_occlusion(spec), "vfc,backface");  // and back to none
}

TEST(ViewerControls, AvoidanceStagesGoWhenNothingIsTested) {
    EXPECT_EQ(with_occlusion("vfc,oq,tc", "odt"), "vfc,odt,tc");  // odt queries: tc stays
    EXPECT_EQ(with_occlusion("vfc,oq,tc", "oracle"), "vfc,oracle");
    EXPECT_EQ(with_occlusion("vfc,oq,tc", ""), "vfc");
}

TEST(ViewerControls, InvalidCombinationIsRefusedWithTheReason) {
    std::string why;
    EXPECT_EQ(accept_spec("vfc", "vfc,tc", why), "vfc");  // tc needs a test
    EXPECT_THAT(why, HasSubstr("needs one"));
    EXPECT_EQ(accept_spec("vfc", "vfc,oq", why), "vfc,oq");
    EXPECT_TRUE(why.empty());
}

TEST(ViewerControls, PanelShowsFrameTimeAndCounters) {
    FrameStats st;
    st.parts_drawn = 42;
    st.triangles = 1234;
    st.draw_calls = 40;
    st.queries = 17;
    st.queries_occluded = 5;
    st.saved = {3, 4};
    st.nodes_updated = 12;
    const auto lines = panel_lines(st, 20.0, "vfc,oq:0,tc", true, false, 1.5);
    std::string all;
    for (const auto& l : lines) all += l + "\n";
    EXPECT_THAT(all, HasSubstr("20.00 ms  50.0 fps"));
    EXPECT_THAT(all, HasSubstr("cull vfc,oq:0,tc"));
    EXPECT_THAT(all, HasSubstr("parts drawn 42  triangles 1234"));
    EXPECT_THAT(all, HasSubstr("queries 17  occluded 5  saved 7"));
    EXPECT_THAT(all, HasSubstr("nodes updated 12"));
    EXPECT_THAT(all, HasSubstr("animation 1.50 s  paused"));
    EXPECT_EQ(panel_lines(st, 20.0, "vfc", false, true, 0.0).size(), lines.size() - 1);  // no animation line
}

TEST(ViewerControls, PlaybackClockAdvancesOnlyWhilePlaying) {
    PlaybackClock c;
    c.advance(0.5);
    EXPECT_DOUBLE_EQ(c.time_s, 0.5);
    c.toggle();
    c.advance(1.0);
    EXPECT_DOUBLE_EQ(c.time_s, 0.5);
    c.toggle();
    c.advance(-3.0);
    c.advance(std::numeric_limits<double>::quiet_NaN());
    EXPECT_DOUBLE_EQ(c.time_s, 0.5);
    c.advance(0.25);
    EXPECT_DOUBLE_EQ(c.time_s, 0.75);
}
