#include "core/pose/segment_pose.h"

#include <gtest/gtest.h>

#include <random>

#include "tests/support/alloc_counter.h"

namespace skel::pose {
namespace {

const Eigen::Vector3d kLocal[4] = {{90, 10, 0}, {-20, 110, 15}, {-50, -60, 25}, {5, 0, 140}};

Eigen::Matrix3d Rotation(double t) {
  return Eigen::AngleAxisd(1.3 * t, Eigen::Vector3d(0.2, -0.4, 1).normalized()).toRotationMatrix() *
         Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
}
Eigen::Vector3d Origin(double t) { return {500 * std::sin(t), 300 * t, 1000 + 50 * std::cos(2 * t)}; }

std::vector<MarkerEstimate> Frame(double t, std::mt19937* rng = nullptr, double noise = 0.0) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<MarkerEstimate> out(4);
  for (int k = 0; k < 4; ++k) {
    out[static_cast<std::size_t>(k)].p_WM = Rotation(t) * kLocal[k] + Origin(t);
    if (rng != nullptr) out[static_cast<std::size_t>(k)].p_WM += noise * Eigen::Vector3d(n(*rng), n(*rng), n(*rng));
    out[static_cast<std::size_t>(k)].state = MarkerState::kMeasured;
  }
  return out;
}

const int kMarkers[4] = {0, 1, 2, 3};

TEST(SegmentTracker, InitialisesAfterThreeCompleteFramesOnly) {
  SegmentTracker tracker(kMarkers);
  auto f = Frame(0.0);
  f[2].state = MarkerState::kRigid;  // incomplete: does not count
  EXPECT_EQ(tracker.Update(f).state, SegmentState::kWaiting);
  EXPECT_EQ(tracker.Update(Frame(0.01)).state, SegmentState::kWaiting);
  EXPECT_EQ(tracker.Update(Frame(0.02)).state, SegmentState::kWaiting);
  EXPECT_EQ(tracker.complete_frames(), 2);
  f = Frame(0.03);
  f[0].state = MarkerState::kUnknown;  // breaks the run
  EXPECT_EQ(tracker.Update(f).state, SegmentState::kWaiting);
  EXPECT_EQ(tracker.complete_frames(), 0);
  for (int i = 0; i < 2; ++i) EXPECT_EQ(tracker.Update(Frame(0.04 + 0.01 * i)).state, SegmentState::kWaiting);
  EXPECT_EQ(tracker.Update(Frame(0.06)).state, SegmentState::kTracked);
  EXPECT_TRUE(tracker.initialized());
}

TEST(SegmentTracker, FollowsARigidBodyExactly) {
  SegmentTracker tracker(kMarkers);
  Eigen::Matrix3d R_first;
  for (int f = 0; f < 600; ++f) {
    const double t = f / 120.0;
    const SegmentPose& pose = tracker.Update(Frame(t));
    if (f < 2) continue;
    if (f == 2) {
      R_first = pose.R_WS;
    }
    // R_WS(t) R_WS(t0)^-1 is the body's rotation between the two times.
    const Eigen::Matrix3d relative = pose.R_WS * R_first.transpose();
    const Eigen::Matrix3d truth = Rotation(t) * Rotation(2 / 120.0).transpose();
    ASSERT_LT((relative - truth).norm(), 1e-9) << f;
    ASSERT_LT(pose.residual_mm, 1e-6);
    // The origin of S is the marker centroid.
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    for (const auto& l : kLocal) centroid += (Rotation(t) * l + Origin(t)) / 4.0;
    ASSERT_LT((pose.p_WS - centroid).norm(), 1e-6) << f;
    ASSERT_EQ(pose.measured, 4);
  }
}

TEST(SegmentTracker, NoiseShowsInTheResidualAndPredictedMarkersWeighLess) {
  std::mt19937 rng(4);
  SegmentTracker tracker(kMarkers);
  for (int f = 0; f < 200; ++f) tracker.Update(Frame(f / 120.0, &rng, 1.0));
  EXPECT_GT(tracker.pose().residual_mm, 0.3);
  EXPECT_LT(tracker.pose().residual_mm, 2.5);
  // A 40 mm error on a predicted marker moves the pose less than the same error measured.
  auto measured = Frame(2.0);
  auto predicted = measured;
  measured[3].p_WM += Eigen::Vector3d(40, 0, 0);
  predicted[3].p_WM += Eigen::Vector3d(40, 0, 0);
  predicted[3].state = MarkerState::kDistance;
  SegmentTracker a(kMarkers), b(kMarkers);
  for (int f = 0; f < 10; ++f) {
    a.Update(Frame(2.0));
    b.Update(Frame(2.0));
  }
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& l : kLocal) centroid += (Rotation(2.0) * l + Origin(2.0)) / 4.0;
  const double shift_measured = (a.Update(measured).p_WS - centroid).norm();
  const SegmentPose& pb = b.Update(predicted);
  const double shift_predicted = (pb.p_WS - centroid).norm();
  EXPECT_LT(shift_predicted, 0.5 * shift_measured);
  EXPECT_EQ(pb.measured, 3);
  EXPECT_EQ(pb.state, SegmentState::kTracked);
}

TEST(SegmentTracker, UnposedWithTooFewPointsAndResetStartsAgain) {
  SegmentTracker tracker(kMarkers);
  for (int f = 0; f < 10; ++f) tracker.Update(Frame(f / 120.0));
  auto f = Frame(0.1);
  f[0].state = f[1].state = MarkerState::kUnknown;
  EXPECT_EQ(tracker.Update(f).state, SegmentState::kUnposed);
  f = Frame(0.1);
  f[0].state = f[1].state = f[2].state = MarkerState::kRigid;
  EXPECT_EQ(tracker.Update(f).state, SegmentState::kPredicted);
  tracker.Reset();
  EXPECT_FALSE(tracker.initialized());
  EXPECT_EQ(tracker.Update(Frame(0.2)).state, SegmentState::kWaiting);
}

TEST(SegmentTracker, TwoMarkersNeedAThirdPoint) {
  const int two[2] = {0, 1};
  SegmentTracker tracker(two);
  for (int f = 0; f < 5; ++f) EXPECT_NE(tracker.Update(Frame(f / 120.0)).state, SegmentState::kTracked);
  EXPECT_TRUE(tracker.initialized());
  // A third point known in S and W (here: marker 2 of the rigid body) poses it.
  const double t = 5 / 120.0;
  const Eigen::Vector3d c_W0 = (Frame(2 / 120.0)[0].p_WM + Frame(2 / 120.0)[1].p_WM) / 2.0;
  const Eigen::Vector3d p_S = Frame(2 / 120.0)[2].p_WM - c_W0;  // S = world axes at frame 2
  // At frame 2 the reference was taken; later the body moved rigidly.
  const Eigen::Matrix3d R = Rotation(t) * Rotation(2 / 120.0).transpose();
  tracker.SetExtraPoint(p_S, Frame(t)[2].p_WM, 1.0);
  const SegmentPose& pose = tracker.Update(Frame(t));
  ASSERT_EQ(pose.state, SegmentState::kTracked);
  EXPECT_LT((pose.R_WS - R).norm(), 1e-6);
}

TEST(SegmentTracker, NoAllocationPerFrame) {
  SegmentTracker tracker(kMarkers);
  std::vector<std::vector<MarkerEstimate>> frames;
  for (int f = 0; f < 2000; ++f) frames.push_back(Frame(f / 120.0));
  tracker.Update(frames[0]);
  testing::AllocationCounter counter;
  for (const auto& f : frames) tracker.Update(f);
  EXPECT_EQ(counter.count(), 0U);
}

}  // namespace
}  // namespace skel::pose
