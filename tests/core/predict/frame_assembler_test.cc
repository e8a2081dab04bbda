#include "core/frame_assembler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/predict/predictor.h"
#include "tests/support/alloc_counter.h"

namespace skel {
namespace {

MarkerSet Numeric() {
  MarkerSetSpec spec;
  spec.name = "ids";
  spec.segments = {{"head", {{10, ""}, {11, ""}, {12, ""}, {3, ""}}}};
  return MarkerSet::Build(spec);
}

TEST(FrameAssembler, MapsIdsAndCountsWhatItDrops) {
  FrameAssembler assembler(Numeric());
  EXPECT_EQ(assembler.MarkerOf(12), 2);
  EXPECT_EQ(assembler.MarkerOf(4), -1);
  EXPECT_EQ(assembler.MarkerOf(-7), -1);
  EXPECT_EQ(assembler.MarkerOf(1 << 30), -1);
  EXPECT_EQ(assembler.IdOf(3), 3);
  MarkerFrame out;
  const std::vector<TaggedMarker> in = {{12, {1, 2, 3}, true},
                                        {99, {9, 9, 9}, true},
                                        {10, {4, 5, 6}, true},
                                        {12, {7, 7, 7}, true},  // repeated: the first sample wins
                                        {3, {0, 0, 1}, false}};
  assembler.Assemble(5, 0.25, in, out);
  ASSERT_EQ(out.markers.size(), 4U);
  EXPECT_EQ(out.frame, 5);
  EXPECT_TRUE(out.markers[0].measured);
  EXPECT_EQ(out.markers[0].p_WM, Eigen::Vector3d(4, 5, 6));
  EXPECT_FALSE(out.markers[1].measured);  // absent
  EXPECT_EQ(out.markers[2].p_WM, Eigen::Vector3d(1, 2, 3));
  EXPECT_FALSE(out.markers[3].measured);  // sent, but cond <= 0
  EXPECT_EQ(assembler.counters().unknown_ids, 1);
  EXPECT_EQ(assembler.counters().duplicate_ids, 1);
  EXPECT_EQ(assembler.counters().count_mismatches, 1);
  // The next frame starts clean.
  assembler.Assemble(6, 0.26, std::vector<TaggedMarker>{{11, {1, 1, 1}, true}}, out);
  EXPECT_FALSE(out.markers[0].measured);
  EXPECT_TRUE(out.markers[1].measured);
  EXPECT_EQ(assembler.counters().count_mismatches, 2);
}

TEST(FrameAssembler, HostileFramesNeverCorruptThePredictor) {
  const MarkerSet set = Numeric();
  FrameAssembler assembler(set);
  auto predictor = predict::MakePredictor("ukf", set);
  std::vector<MarkerEstimate> est(4);
  MarkerFrame out;
  std::vector<TaggedMarker> in;
  in.reserve(64);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> id(-5, 20);
  std::uniform_real_distribution<double> coordinate(-1e7, 1e7);
  assembler.Assemble(0, 0.0, in, out);
  testing::AllocationCounter counter;
  for (int f = 1; f < 2000; ++f) {
    in.clear();
    const double t = f / 120.0;
    for (int k = 0; k < 4; ++k) {
      const int mid = assembler.IdOf(k);
      in.push_back(
          {mid, Eigen::Vector3d(100 * k + 200 * std::sin(t), 50 * std::cos(t), 1000), true});
    }
    // Garbage: unknown ids, repeats with absurd or NaN coordinates, a marker count that varies.
    for (int k = 0; k < f % 5; ++k) {
      const double v = k == 0 ? std::nan("") : coordinate(rng);
      in.push_back({id(rng), Eigen::Vector3d(v, v, v), true});
    }
    assembler.Assemble(f, t, in, out);
    predictor->Step(out, est);
    for (const auto& e : est) ASSERT_TRUE(e.p_WM.allFinite());
    for (int k = 0; k < 4; ++k) {
      ASSERT_LT(
          (est[static_cast<std::size_t>(k)].p_WM - in[static_cast<std::size_t>(k)].p_WM).norm(),
          1e-9);
    }
  }
  EXPECT_EQ(counter.count(), 0U);
  EXPECT_GT(assembler.counters().unknown_ids + assembler.counters().duplicate_ids, 1000);
}

}  // namespace
}  // namespace skel
