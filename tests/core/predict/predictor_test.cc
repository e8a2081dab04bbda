// The predictors with known answers: rigid bodies moving exactly, hidden markers, bad input.
#include "core/predict/predictor.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>

#include "core/solver/solver.h"
#include "tests/support/alloc_counter.h"

namespace skel::predict {
namespace {

// One segment of four markers (or three), moving rigidly: turning about a tilted axis while
// translating on a curve.
MarkerSet Body(int markers) {
  MarkerSetSpec spec;
  spec.name = "body";
  MarkerSetSpec::SegmentSpec seg{"chest", {}};
  for (int i = 0; i < markers; ++i) seg.markers.push_back({i, ""});
  spec.segments.push_back(seg);
  return MarkerSet::Build(spec);
}

const Eigen::Vector3d kLocal[4] = {{80, 0, 0}, {0, 120, 0}, {-60, -40, 30}, {0, 0, 150}};

Eigen::Vector3d BodyMarker(int i, double t) {
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(1.5 * t, Eigen::Vector3d(0.3, 0.2, 1).normalized()).toRotationMatrix();
  const Eigen::Vector3d origin(1000 * std::sin(0.8 * t), 600 * t, 900 + 100 * std::sin(2 * t));
  return R * kLocal[i] + origin;
}

MarkerFrame BodyFrame(int markers, int f, double rate) {
  MarkerFrame frame;
  frame.frame = f;
  frame.time_s = f / rate;
  frame.markers.resize(static_cast<std::size_t>(markers));
  for (int i = 0; i < markers; ++i) {
    frame.markers[static_cast<std::size_t>(i)].p_WM = BodyMarker(i, frame.time_s);
    frame.markers[static_cast<std::size_t>(i)].measured = true;
  }
  return frame;
}

struct HideResult {
  double max_error = 0.0;
  MarkerState state = MarkerState::kUnknown;
};

// Runs `name` on the body; marker `hidden` is missing from frame `from` on.
HideResult HideOne(const std::string& name, int markers, int hidden, int from, int frames) {
  const MarkerSet body = Body(markers);
  auto p = MakePredictor(name, body);
  std::vector<MarkerEstimate> out(static_cast<std::size_t>(markers));
  HideResult run;
  for (int f = 0; f < frames; ++f) {
    MarkerFrame frame = BodyFrame(markers, f, 120.0);
    if (f >= from) frame.markers[static_cast<std::size_t>(hidden)].measured = false;
    p->Step(frame, out);
    if (f >= from) {
      run.max_error = std::max(
          run.max_error,
          (out[static_cast<std::size_t>(hidden)].p_WM - BodyMarker(hidden, f / 120.0)).norm());
      run.state = out[static_cast<std::size_t>(hidden)].state;
    }
  }
  return run;
}

TEST(Predictors, RigidTransferIsExactForARigidBody) {
  const HideResult rigid = HideOne("rigid", 4, 3, 200, 500);
  EXPECT_EQ(rigid.state, MarkerState::kRigid);
  EXPECT_LT(rigid.max_error, 1e-6);
  const HideResult ukf = HideOne("ukf", 4, 3, 200, 500);
  EXPECT_EQ(ukf.state, MarkerState::kRigid);
  EXPECT_LT(ukf.max_error, 1.0);  // fused with the filter's own prediction, still within 1 mm
  // Hold and constant velocity cannot follow a turning body for 2.5 s.
  EXPECT_GT(HideOne("hold", 4, 3, 200, 500).max_error, 100.0);
  EXPECT_GT(HideOne("cv", 4, 3, 200, 500).max_error, 100.0);
}

TEST(Predictors, DistanceConstraintsKeepAThreeMarkerBodyTogether) {
  const HideResult ukf = HideOne("ukf", 3, 2, 200, 320);
  EXPECT_EQ(ukf.state, MarkerState::kDistance);
  const HideResult cv = HideOne("cv", 3, 2, 200, 320);
  EXPECT_LT(ukf.max_error, 0.5 * cv.max_error);
  EXPECT_LT(ukf.max_error, 30.0);
}

TEST(Predictors, GatingRejectsA100mmSpike) {
  const MarkerSet body = Body(4);
  auto p = MakePredictor("ukf", body);
  std::vector<MarkerEstimate> out(4);
  for (int f = 0; f < 300; ++f) {
    MarkerFrame frame = BodyFrame(4, f, 120.0);
    if (f == 250) frame.markers[1].p_WM += Eigen::Vector3d(100, 0, 0);
    p->Step(frame, out);
    if (f == 250) {
      EXPECT_NE(out[1].state, MarkerState::kMeasured);
      EXPECT_LT((out[1].p_WM - BodyMarker(1, f / 120.0)).norm(), 5.0);
    }
  }
  EXPECT_EQ(p->counters().gated, 1);
  EXPECT_EQ(out[1].state, MarkerState::kMeasured);
}

TEST(Predictors, BadInputIsCountedAndDoesNotCorruptTheFilters) {
  const MarkerSet body = Body(4);
  for (auto name : PredictorNames()) {
    auto clean = MakePredictor(name, body);
    auto dirty = MakePredictor(name, body);
    std::vector<MarkerEstimate> a(4), b(4);
    for (int f = 0; f < 400; ++f) {
      MarkerFrame frame = BodyFrame(4, f, 120.0);
      MarkerFrame bad = frame;
      if (f % 50 == 10) {
        // The same information as "missing", dressed as garbage.
        frame.markers[2].measured = false;
        bad.markers[2].p_WM = Eigen::Vector3d(std::nan(""), 0, 0);
      }
      if (f % 50 == 20) {
        frame.markers[0].measured = false;
        bad.markers[0].p_WM = Eigen::Vector3d(1e12, 0, std::numeric_limits<double>::infinity());
      }
      clean->Step(frame, a);
      dirty->Step(bad, b);
      for (int m = 0; m < 4; ++m) {
        ASSERT_TRUE(b[static_cast<std::size_t>(m)].p_WM.allFinite()) << name;
        ASSERT_EQ(a[static_cast<std::size_t>(m)].p_WM, b[static_cast<std::size_t>(m)].p_WM)
            << name << f;
        ASSERT_EQ(a[static_cast<std::size_t>(m)].state, b[static_cast<std::size_t>(m)].state)
            << name;
      }
    }
    EXPECT_EQ(dirty->counters().invalid_samples, 16) << name;
    // A frame with a different marker count fuses nothing and is counted.
    MarkerFrame wrong = BodyFrame(3, 400, 120.0);
    dirty->Step(wrong, b);
    EXPECT_EQ(dirty->counters().rejected_frames, 1) << name;
    for (const auto& e : b) ASSERT_TRUE(e.p_WM.allFinite()) << name;
    // A frame time that goes backwards is replaced by the nominal interval.
    MarkerFrame back = BodyFrame(4, 401, 120.0);
    back.time_s = 0.0;
    dirty->Step(back, b);
    EXPECT_EQ(dirty->counters().bad_frame_times, 1) << name;
    EXPECT_LT((b[0].p_WM - BodyMarker(0, 401 / 120.0)).norm(), 1.0) << name;
  }
}

TEST(Predictors, RayConstraintMovesTheEstimateOntoTheRay) {
  const MarkerSet body = Body(1);  // no neighbours: only its own motion and the ray
  auto p = MakePredictor("ukf", body);
  std::vector<MarkerEstimate> out(1);
  const Eigen::Vector3d camera(3000, -2000, 2500);
  double perpendicular_before = 0.0;
  double perpendicular_after = 0.0;
  for (int f = 0; f < 260; ++f) {
    MarkerFrame frame = BodyFrame(1, f, 120.0);
    const Eigen::Vector3d truth = frame.markers[0].p_WM;
    if (f >= 200) {
      frame.markers[0].measured = false;
      frame.markers[0].has_ray = true;
      frame.markers[0].ray_p_WO = camera;
      frame.markers[0].ray_u_W = (truth - camera).normalized();
    }
    p->Step(frame, out);
    if (f >= 200) {
      const Eigen::Vector3d u = (truth - camera).normalized();
      const Eigen::Vector3d e = out[0].p_WM - truth;
      const double perpendicular = (e - e.dot(u) * u).norm();
      if (f == 200) perpendicular_before = perpendicular;
      perpendicular_after = perpendicular;
      EXPECT_EQ(out[0].state, MarkerState::kRay);
    }
  }
  // Without the ray the estimate drifts off by tens of mm in half a second; with it, it stays on.
  EXPECT_LT(perpendicular_after, 5.0);
  EXPECT_LT(perpendicular_before, 5.0);
}

TEST(Predictors, UnknownNameAndBadOptions) {
  EXPECT_THROW(MakePredictor("kalman", Body(3)), std::invalid_argument);
  PredictorOptions o;
  o.rate_hz = 0;
  EXPECT_THROW(MakePredictor("ukf", Body(3), o), std::invalid_argument);
}

TEST(Predictors, NoHeapAllocationPerFrame) {
  const MarkerSet body = Body(4);
  for (auto name : PredictorNames()) {
    SolverOptions options;
    options.predictor = std::string(name);
    Solver solver(body, options);
    std::vector<MarkerFrame> frames;
    for (int f = 0; f < 3000; ++f) {
      frames.push_back(BodyFrame(4, f, 120.0));
      // Gaps of every kind: one marker, two, all.
      if (f % 400 > 300) frames.back().markers[1].measured = false;
      if (f % 700 > 600) frames.back().markers[2].measured = false;
      if (f % 1000 > 950) {
        for (auto& m : frames.back().markers) m.measured = false;
      }
    }
    solver.Step(frames[0]);
    testing::AllocationCounter counter;
    for (std::size_t f = 1; f < frames.size(); ++f) solver.Step(frames[f]);
    EXPECT_EQ(counter.count(), 0U) << name;
  }
}

}  // namespace
}  // namespace skel::predict
