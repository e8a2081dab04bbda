#include "core/eval/offline_fill.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <stdexcept>

namespace skel::eval {
namespace {

using Eigen::Vector3d;
using Trajectory = std::function<Vector3d(int frame)>;

constexpr double kRate = 120.0;

// One point ("M") following `p` at every frame, all measured. Point 0 is a decoy that is never
// measured, so that point indices matter.
io::PointRecording Record(const Trajectory& p, int frames) {
  io::PointRecording rec;
  rec.rate_hz = kRate;
  rec.labels = {"DECOY", "M"};
  rec.Allocate(frames);
  for (int f = 0; f < frames; ++f) {
    const Vector3d x = p(f);
    float* xyz = rec.position(f, 1);
    for (int a = 0; a < 3; ++a) xyz[a] = static_cast<float>(x[a]);
    rec.residual[static_cast<std::size_t>(f) * 2 + 1] = 0.5F;
  }
  return rec;
}

void Hide(io::PointRecording* rec, int frame) {
  rec->residual[static_cast<std::size_t>(frame) * 2 + 1] = -1.0F;
}

// Largest error of a fill against the trajectory over the gap.
double MaxError(const FillResult& fill, const Trajectory& p, int start) {
  double worst = 0.0;
  for (std::size_t i = 0; i < fill.positions.size(); ++i) {
    worst = std::max(worst, (fill.positions[i] - p(start + static_cast<int>(i))).norm());
  }
  return worst;
}

// Every value is a small integer times a power of two, so the float recording holds it exactly.
const Trajectory kLine = [](int f) { return Vector3d(2.0 * f, 100.0 - 0.5 * f, 0.25 * f + 7.0); };

// Cubics whose values at frames 0..399 are integers below 2^24 over powers of two: exact floats.
const Trajectory kCubic = [](int f) {
  const double a = f - 200.0, b = f - 240.0, c = f - 180.0;
  return Vector3d(a * a * a / 2048.0, -b * b * b / 4096.0, c * c * c / 8192.0);
};

// A circle of radius 200 mm, one turn every 2 s, at 1 m height.
const Trajectory kCircle = [](int f) {
  const double phase = 2.0 * std::numbers::pi * f / (2.0 * kRate);
  return Vector3d(200.0 * std::cos(phase), 200.0 * std::sin(phase), 1000.0);
};

TEST(OfflineFill, MethodAndStatusNames) {
  EXPECT_EQ(ToString(FillMethod::kLinear), "linear");
  EXPECT_EQ(ToString(FillMethod::kCubicSpline), "spline");
  EXPECT_EQ(ToString(FillStatus::kHeldLast), "held_last");
}

TEST(OfflineFill, StraightLineIsReproducedExactlyByBoth) {
  io::PointRecording rec = Record(kLine, 300);
  // Missing samples around the gap: the linear fill skips them, the spline gets uneven knots.
  for (const int f : {95, 97, 99, 130, 133, 134}) Hide(&rec, f);
  const FillResult linear = FillLinear(rec, 1, 100, 30);
  const FillResult spline = FillCubicSpline(rec, 1, 100, 30);
  ASSERT_EQ(linear.positions.size(), 30U);
  ASSERT_EQ(spline.positions.size(), 30U);
  EXPECT_EQ(linear.status, FillStatus::kInterpolated);
  EXPECT_EQ(spline.status, FillStatus::kInterpolated);
  EXPECT_EQ(linear.knots_before, 1);
  EXPECT_EQ(spline.knots_before, 10);
  EXPECT_EQ(spline.knots_after, 10);
  EXPECT_LT(MaxError(linear, kLine, 100), 1e-9);
  EXPECT_LT(MaxError(spline, kLine, 100), 1e-9);
}

TEST(OfflineFill, CubicIsReproducedByTheSplineAndNotByLinear) {
  const io::PointRecording rec = Record(kCubic, 400);
  // Where the curve bends most near a gap (frames 280..303 and 100..159, 0.2 s and 0.5 s).
  for (const auto& [start, length] : {std::pair{280, 24}, std::pair{100, 60}}) {
    SCOPED_TRACE(start);
    const double spline = MaxError(FillCubicSpline(rec, 1, start, length), kCubic, start);
    const double linear = MaxError(FillLinear(rec, 1, start, length), kCubic, start);
    // The natural end condition (zero curvature at the outermost knots) is the only error; it
    // decays by about 2 - sqrt(3) = 0.27 per knot over the 10 knots to the gap.
    EXPECT_LT(spline, 1e-4);  // mm; measured 7e-6 and 2e-5
    EXPECT_GT(linear, 5.0);   // mm; measured 23 and 124
    // With 3 knots a side the end condition is felt: the error grows by orders of magnitude.
    const double short_support =
        MaxError(FillCubicSpline(rec, 1, start, length, {.support = 3}), kCubic, start);
    EXPECT_GT(short_support, 100.0 * spline);  // measured 0.07 and 0.17 mm
  }
}

TEST(OfflineFill, CircleSplineMuchBetterThanLinearOnShortGaps) {
  const io::PointRecording rec = Record(kCircle, 1200);
  const double radius = 200.0, omega = std::numbers::pi;  // mm, rad/s
  for (const int length : {12, 30, 60}) {                 // 0.1, 0.25 and 0.5 s
    SCOPED_TRACE(length);
    const int start = 500;
    const double spline = MaxError(FillCubicSpline(rec, 1, start, length), kCircle, start);
    const double linear = MaxError(FillLinear(rec, 1, start, length), kCircle, start);
    // h: the time between the known samples that bound the gap.
    const double h = (length + 1) / kRate;
    // Linear misses by the sagitta r (1 - cos(omega h / 2)) of the chord.
    EXPECT_NEAR(linear, radius * (1.0 - std::cos(omega * h / 2.0)), 0.05 * linear);
    // On the gap's interval the spline is the cubic through the two end values with (nearly,
    // see the cubic test) the true curvatures there, whose error is at most
    // 5 h^4 max|x| / 384 (two-point Lidstone interpolation), with |x| <= r omega^4.
    EXPECT_LT(spline, 5.0 * std::pow(h, 4) * radius * std::pow(omega, 4) / 384.0);
    // Linear error ~ h^2, spline error ~ h^4: at 0.5 s still more than ten times smaller.
    EXPECT_LT(spline, 0.1 * linear);
  }
}

TEST(OfflineFill, SplineUsesAtMostSupportSamplesPerSide) {
  io::PointRecording rec = Record(kCircle, 600);
  const int start = 300, length = 30;
  const FillResult reference = FillCubicSpline(rec, 1, start, length);  // support 10
  // Samples 11 frames before and after are outside the support: corrupting them changes nothing.
  io::PointRecording outside = rec;
  outside.position(start - 11, 1)[0] += 500.0F;
  outside.position(start + length + 10, 1)[1] -= 500.0F;
  const FillResult same = FillCubicSpline(outside, 1, start, length);
  for (int i = 0; i < length; ++i) {
    EXPECT_EQ(same.positions[i], reference.positions[i]) << i;
  }
  // The 10th sample before is inside.
  io::PointRecording inside = rec;
  inside.position(start - 10, 1)[0] += 500.0F;
  EXPECT_GT(
      (FillCubicSpline(inside, 1, start, length).positions[0] - reference.positions[0]).norm(),
      1e-3);
  // With a missing sample, the support reaches one frame further.
  Hide(&outside, start - 3);
  EXPECT_NE(FillCubicSpline(outside, 1, start, length).positions[0], reference.positions[0]);
}

TEST(OfflineFill, SplineWithSupportOneIsLinear) {
  const io::PointRecording rec = Record(kCircle, 600);
  const FillResult linear = FillLinear(rec, 1, 200, 40);
  const FillResult spline = FillCubicSpline(rec, 1, 200, 40, {.support = 1});
  for (int i = 0; i < 40; ++i) {
    EXPECT_LT((linear.positions[i] - spline.positions[i]).norm(), 1e-9) << i;
  }
}

TEST(OfflineFill, NeverReadsTheGapsOwnSamples) {
  io::PointRecording rec = Record(kCircle, 600);
  const FillResult clean = FillCubicSpline(rec, 1, 250, 20);
  for (int f = 250; f < 270; ++f) {
    rec.position(f, 1)[2] = 1e6F;  // measured, but inside the gap
  }
  const FillResult dirty = FillCubicSpline(rec, 1, 250, 20);
  for (int i = 0; i < 20; ++i) EXPECT_EQ(dirty.positions[i], clean.positions[i]) << i;
  EXPECT_LT(MaxError(FillLinear(rec, 1, 250, 20), kCircle, 250), 10.0);
}

TEST(OfflineFill, EdgesHoldTheNearestValueAndSaySo) {
  io::PointRecording rec = Record(kCircle, 300);
  for (int f = 290; f < 300; ++f) Hide(&rec, f);
  // Gap to the end, with the last 10 frames already missing: hold frame 279.
  for (const FillMethod method : {FillMethod::kLinear, FillMethod::kCubicSpline}) {
    SCOPED_TRACE(ToString(method));
    const FillResult end = FillOffline(method, rec, 1, 280, 15);
    EXPECT_EQ(end.status, FillStatus::kHeldLast);
    EXPECT_EQ(end.knots_after, 0);
    ASSERT_EQ(end.positions.size(), 15U);
    for (const Vector3d& p : end.positions) {
      EXPECT_LT((p - kCircle(279)).norm(), 1e-4);
    }
    const FillResult begin = FillOffline(method, rec, 1, 0, 10);
    EXPECT_EQ(begin.status, FillStatus::kHeldNext);
    EXPECT_EQ(begin.knots_before, 0);
    for (const Vector3d& p : begin.positions) EXPECT_LT((p - kCircle(10)).norm(), 1e-4);
    // The decoy point is never measured.
    const FillResult none = FillOffline(method, rec, 0, 100, 10);
    EXPECT_EQ(none.status, FillStatus::kNoData);
    ASSERT_EQ(none.positions.size(), 10U);
    for (const Vector3d& p : none.positions) EXPECT_EQ(p, Vector3d::Zero());
  }
}

TEST(OfflineFill, RejectsBadArguments) {
  const io::PointRecording rec = Record(kLine, 100);
  EXPECT_THROW(FillLinear(rec, 2, 10, 5), std::invalid_argument);
  EXPECT_THROW(FillLinear(rec, -1, 10, 5), std::invalid_argument);
  EXPECT_THROW(FillLinear(rec, 1, 10, 0), std::invalid_argument);
  EXPECT_THROW(FillLinear(rec, 1, -1, 5), std::invalid_argument);
  EXPECT_THROW(FillCubicSpline(rec, 1, 96, 5), std::invalid_argument);
  EXPECT_THROW(FillCubicSpline(rec, 1, 10, 5, {.support = 0}), std::invalid_argument);
  EXPECT_NO_THROW(FillCubicSpline(rec, 1, 95, 5));
}

}  // namespace
}  // namespace skel::eval
