// The occlusion planner of `skel synth --occlude`: counts and percentages, lengths, lead-in,
// error messages.
#include "core/synth/occlusion.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "tests/support/phasespace_suit.h"

namespace skel::synth {
namespace {

TEST(OcclusionSpec, ParsesCountsAndPercentages) {
  const OcclusionSpec spec =
      ParseOcclusionSpec("single:0.1-0.5:20, segment:0.5-2:30%,pair:1:12.5%");
  ASSERT_EQ(spec.entries.size(), 3U);
  EXPECT_EQ(spec.entries[0].kind, eval::GapKind::kSingle);
  EXPECT_EQ(spec.entries[0].count, 20);
  EXPECT_LT(spec.entries[0].fraction, 0.0);
  EXPECT_EQ(spec.entries[1].kind, eval::GapKind::kSegment);
  EXPECT_DOUBLE_EQ(spec.entries[1].min_s, 0.5);
  EXPECT_DOUBLE_EQ(spec.entries[1].max_s, 2.0);
  EXPECT_DOUBLE_EQ(spec.entries[1].fraction, 0.3);
  EXPECT_DOUBLE_EQ(spec.entries[2].min_s, 1.0);
  EXPECT_DOUBLE_EQ(spec.entries[2].max_s, 1.0);
  EXPECT_DOUBLE_EQ(spec.entries[2].fraction, 0.125);
  EXPECT_TRUE(ParseOcclusionSpec("  ").entries.empty());
}

void ExpectParseError(const char* text, const std::string& message) {
  try {
    ParseOcclusionSpec(text);
    ADD_FAILURE() << text;
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), message);
  }
}

TEST(OcclusionSpec, ErrorsNameTheEntry) {
  ExpectParseError("single:0.1-0.5:20,pair:1-2:120%",
                   "gap spec entry 2 'pair:1-2:120%': percentage 120 must be in (0, 100]");
  ExpectParseError("single:0.1-0.5:20,pair:1-2:x%",
                   "gap spec entry 2 'pair:1-2:x%': percentage 'x%' is not a number");
  ExpectParseError("single:0.1-0.5:20,blob:1-2:30%",
                   "gap spec entry 2 'blob:1-2:30%': unknown kind 'blob' (expected single, pair "
                   "or segment)");
  ExpectParseError("pair:2-1:3",
                   "gap spec entry 1 'pair:2-1:3': minimum length 2 s is greater than maximum 1 s");
  ExpectParseError("single:1:0%",
                   "gap spec entry 1 'single:1:0%': percentage 0 must be in (0, 100]");
}

TEST(Occlusion, CountsLengthsAndLeadIn) {
  const MarkerSet suit = testing::PhaseSpaceSuit();
  const OcclusionSpec spec = ParseOcclusionSpec("single:0.1-0.5:30,pair:0.5-1:20,segment:1-2:10");
  const auto gaps = PlanOcclusion(suit, 6000, 120.0, spec, 9);
  ASSERT_EQ(gaps.size(), 60U);
  for (const OcclusionGap& g : gaps) {
    EXPECT_GE(g.start_frame, 120);
    EXPECT_LE(g.end_frame(), 6000);
    const auto& entry = spec.entries[static_cast<std::size_t>(g.entry)];
    EXPECT_EQ(g.kind, entry.kind);
    EXPECT_GE(g.length_frames, entry.min_s * 120 - 1e-9);
    EXPECT_LT(g.length_frames, entry.max_s * 120);
    EXPECT_TRUE(std::is_sorted(g.markers.begin(), g.markers.end()));
    switch (g.kind) {
      case eval::GapKind::kSingle:
        EXPECT_EQ(g.markers.size(), 1U);
        break;
      case eval::GapKind::kPair:
        EXPECT_EQ(g.markers.size(), 2U);
        break;
      case eval::GapKind::kSegment:
        EXPECT_EQ(g.markers, suit.segments()[static_cast<std::size_t>(g.segment)].markers);
        break;
    }
  }
  OcclusionOptions late;
  late.lead_in_s = 10.0;
  for (const OcclusionGap& g : PlanOcclusion(suit, 6000, 120.0, spec, 9, late)) {
    EXPECT_GE(g.start_frame, 1200);
  }
  // Same seed, same plan.
  const auto again = PlanOcclusion(suit, 6000, 120.0, spec, 9);
  for (std::size_t i = 0; i < gaps.size(); ++i) {
    EXPECT_EQ(gaps[i].start_frame, again[i].start_frame);
    EXPECT_EQ(gaps[i].markers, again[i].markers);
  }
}

TEST(Occlusion, PercentagesCoverTheirFraction) {
  const MarkerSet suit = testing::PhaseSpaceSuit();
  for (const char* text : {"segment:0.5-2:30%", "single:0.1-0.5:5%", "pair:2-4:70%",
                           "segment:0.5-2:30%,single:0.1-0.5:20%"}) {
    const OcclusionSpec spec = ParseOcclusionSpec(text);
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      const int frames = 3600;
      const auto gaps = PlanOcclusion(suit, frames, 120.0, spec, seed);
      for (std::size_t e = 0; e < spec.entries.size(); ++e) {
        std::vector<char> covered(frames, 0);
        for (const OcclusionGap& g : gaps) {
          if (g.entry != static_cast<int>(e)) continue;
          for (int f = g.start_frame; f < g.end_frame(); ++f)
            covered[static_cast<std::size_t>(f)] = 1;
        }
        const double fraction =
            static_cast<double>(std::count(covered.begin(), covered.end(), 1)) / frames;
        EXPECT_NEAR(fraction, spec.entries[e].fraction, 0.011) << text << " seed " << seed;
      }
    }
  }
}

TEST(Occlusion, ImpossibleRequestsThrow) {
  const MarkerSet suit = testing::PhaseSpaceSuit();
  // 95 % cannot be reached when the first second of 10 is lead-in.
  EXPECT_THROW(PlanOcclusion(suit, 1200, 120.0, ParseOcclusionSpec("single:0.5:95%"), 1),
               std::invalid_argument);
  // A 4 s gap does not fit in 3 s after the lead-in... of 3.5 s.
  EXPECT_THROW(PlanOcclusion(suit, 420, 120.0, ParseOcclusionSpec("single:4:1"), 1),
               std::invalid_argument);
  EXPECT_THROW(PlanOcclusion(suit, 1200, 0.0, ParseOcclusionSpec("single:1:1"), 1),
               std::invalid_argument);
  EXPECT_TRUE(PlanOcclusion(suit, 1200, 120.0, {}, 1).empty());
}

}  // namespace
}  // namespace skel::synth
