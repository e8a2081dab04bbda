#include "core/synth/procedural_performer.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/phasespace_suit.h"

namespace skel::synth {
namespace {
MarkerSet Suit() { return testing::PhaseSpaceSuit(); }

double Distance(const io::PointRecording& r, int f, int a, int b) {
  const float* p = r.position(f, a);
  const float* q = r.position(f, b);
  return std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]);
}

TEST(ProceduralPerformer, MarkersMoveRigidlyWithTheirSegments) {
  ProceduralOptions options;
  options.noise_mm = 0.0;
  options.gaps = 0;
  const MarkerSet suit = Suit();
  const io::PointRecording rec = MakeProceduralPerformer(suit, options);
  ASSERT_EQ(rec.frame_count, 1200);
  ASSERT_EQ(rec.point_count(), 47);
  EXPECT_EQ(rec.labels[46], "46");  // numeric sets come out in id order
  const MarkerBinding bind = BindMarkers(suit, rec.labels);
  ASSERT_TRUE(bind.unbound.empty());
  for (const Segment& seg : suit.segments()) {
    std::vector<int> points;
    for (int m : seg.markers) points.push_back(bind.point_of_marker[static_cast<std::size_t>(m)]);
    for (std::size_t i = 0; i + 1 < points.size(); ++i) {
      const double d0 = Distance(rec, 0, points[i], points[i + 1]);
      EXPECT_GT(d0, 20.0) << seg.name;  // markers are apart from each other
      for (int f = 1; f < rec.frame_count; f += 7) {
        ASSERT_NEAR(Distance(rec, f, points[i], points[i + 1]), d0, 1e-2) << seg.name;
      }
    }
  }
  // The performer moves: the pelvis travels metres over ten seconds.
  EXPECT_GT(std::hypot(rec.position(1199, 8)[0] - rec.position(0, 8)[0],
                       rec.position(1199, 8)[1] - rec.position(0, 8)[1]),
            5000.0);
}

TEST(ProceduralPerformer, SeededNoiseAndGaps) {
  ProceduralOptions options;
  options.seed = 5;
  const MarkerSet suit = Suit();
  const io::PointRecording a = MakeProceduralPerformer(suit, options);
  const io::PointRecording b = MakeProceduralPerformer(suit, options);
  EXPECT_EQ(a.xyz, b.xyz);
  EXPECT_EQ(a.residual, b.residual);
  int missing = 0;
  for (int f = 0; f < a.frame_count; ++f) {
    for (int p = 0; p < a.point_count(); ++p) {
      if (a.missing(f, p)) {
        ++missing;
        EXPECT_GE(f, 120);  // never in the first second
      } else {
        for (int k = 0; k < 3; ++k) ASSERT_TRUE(std::isfinite(a.position(f, p)[k]));
      }
    }
  }
  EXPECT_GT(missing, 20 * 12);  // 20 gaps of at least 0.1 s
  options.seed = 6;
  EXPECT_NE(MakeProceduralPerformer(suit, options).xyz, a.xyz);
  options.fps = 0.0;
  EXPECT_THROW(MakeProceduralPerformer(suit, options), std::invalid_argument);
}

}  // namespace
}  // namespace skel::synth
