// Joint errors against a truth and bone-length statistics, on tracks built by hand.
#include "core/eval/joint_stats.h"

#include <gtest/gtest.h>

#include <cmath>

namespace skel::eval {
namespace {

// Joints "root" and "r_hip"; the truth moves r_hip on a circle of 100 mm around root.
io::JointTrack Truth(int frames) {
  io::JointTrack t;
  t.joints = {"root", "r_hip"};
  for (int f = 0; f < frames; ++f) {
    t.frame.push_back(100 + f);
    t.time_s.push_back(f * 0.5);
    const double a = 0.1 * f;
    t.rows.push_back(
        {{Eigen::Vector3d(0, 0, 1000), JointState::kVisible},
         {Eigen::Vector3d(100 * std::cos(a), 100 * std::sin(a), 1000), JointState::kVisible}});
  }
  return t;
}

TEST(JointStats, ErrorsCountFromTheStartTimeAndUninitialisedFramesApart) {
  const io::JointTrack truth = Truth(10);  // t = 0, 0.5, ..., 4.5 s
  io::JointTrack solved = truth;
  for (std::size_t i = 0; i < solved.rows.size(); ++i) {
    solved.rows[i][0].p_WJ.x() += 3.0;  // root off by 3 mm everywhere
    solved.rows[i][1].p_WJ.z() += i < 5 ? 40.0 : 4.0;
    if (i < 2) solved.rows[i][1].state = JointState::kUninitialised;
  }
  const std::vector<double> after = {0.0, 2.5};
  const JointErrorTable table = CompareJoints(solved, truth, after);
  ASSERT_EQ(table.rows.size(), 2U);
  EXPECT_EQ(table.matched_frames, 10);
  EXPECT_NEAR(table.rows[0].rmse_mm[0], 3.0, 1e-9);
  EXPECT_EQ(table.rows[0].compared[0], 10);
  // r_hip: frames 2-4 at 40 mm and 5-9 at 4 mm from t = 0; frames 2 and 3 uninitialised.
  EXPECT_EQ(table.rows[1].uninitialised[0], 2);
  EXPECT_EQ(table.rows[1].compared[0], 8);
  EXPECT_NEAR(table.rows[1].rmse_mm[0], std::sqrt((3 * 1600.0 + 5 * 16.0) / 8), 1e-9);
  // From 2.5 s (frame 5) on: 4 mm only.
  EXPECT_NEAR(table.rows[1].rmse_mm[1], 4.0, 1e-9);
  EXPECT_EQ(table.rows[1].uninitialised[1], 0);
  EXPECT_NEAR(table.rows[1].max_mm[1], 4.0, 1e-9);
  EXPECT_NEAR(table.median_rmse_mm[1], 3.5, 1e-9);
  EXPECT_NEAR(table.worst_rmse_mm[1], 4.0, 1e-9);
}

TEST(JointStats, AJointNeverInitialisedIsTheWorst) {
  const io::JointTrack truth = Truth(4);
  io::JointTrack solved = truth;
  for (auto& row : solved.rows) row[1].state = JointState::kUninitialised;
  const std::vector<double> after = {0.0};
  const JointErrorTable table = CompareJoints(solved, truth, after);
  EXPECT_TRUE(std::isnan(table.rows[1].rmse_mm[0]));
  EXPECT_TRUE(std::isinf(table.worst_rmse_mm[0]));
}

TEST(JointStats, RowsMatchByFrameNumber) {
  const io::JointTrack truth = Truth(6);
  io::JointTrack solved;
  solved.joints = {"r_hip"};
  // Frames 103 and 104 only, in reverse order, with an unknown frame 999.
  for (int f : {104, 999, 103}) {
    solved.frame.push_back(f);
    solved.time_s.push_back(0);
    const std::size_t i = f == 999 ? 0 : static_cast<std::size_t>(f - 100);
    solved.rows.push_back({truth.rows[i][1]});
  }
  const std::vector<double> after = {0.0};
  const JointErrorTable table = CompareJoints(solved, truth, after);
  EXPECT_EQ(table.matched_frames, 2);
  EXPECT_NEAR(table.rows[0].rmse_mm[0], 0.0, 1e-12);
  EXPECT_EQ(table.rows.size(), 1U);
}

TEST(JointStats, TracksWithNothingInCommonAreRejected) {
  const io::JointTrack truth = Truth(3);
  io::JointTrack other = truth;
  other.joints = {"neck", "l_hip"};
  const std::vector<double> after = {0.0};
  EXPECT_THROW(CompareJoints(other, truth, after), std::invalid_argument);
  io::JointTrack shifted = truth;
  for (auto& f : shifted.frame) f += 1000;
  EXPECT_THROW(CompareJoints(shifted, truth, after), std::invalid_argument);
  const std::vector<double> negative = {-1.0};
  EXPECT_THROW(CompareJoints(truth, truth, negative), std::invalid_argument);
}

TEST(JointStats, BoneLengthsOverFramesWithBothJointsAfterConvergence) {
  io::JointTrack t = Truth(8);
  // r_hip uninitialised in frames 0-1; its distance to root alternates 100 and 110 mm after.
  for (std::size_t i = 0; i < t.rows.size(); ++i) {
    if (i < 2) t.rows[i][1].state = JointState::kUninitialised;
    if (i % 2 == 1) {
      const Eigen::Vector3d d = t.rows[i][1].p_WJ - t.rows[i][0].p_WJ;
      t.rows[i][1].p_WJ = t.rows[i][0].p_WJ + 1.1 * d;
    }
  }
  const std::vector<BoneLength> all = BoneLengths(t, 0.0);
  ASSERT_EQ(all.size(), 1U);  // only root-r_hip has both joints in the track
  EXPECT_EQ(all[0].from, "root");
  EXPECT_EQ(all[0].to, "r_hip");
  EXPECT_EQ(all[0].frames, 6);
  EXPECT_NEAR(all[0].first_s, 1.0, 1e-12);
  EXPECT_NEAR(all[0].mean_mm, 105.0, 1e-9);
  EXPECT_NEAR(all[0].sd_mm, std::sqrt(6 * 25.0 / 5), 1e-9);
  EXPECT_NEAR(all[0].min_mm, 100.0, 1e-9);
  EXPECT_NEAR(all[0].max_mm, 110.0, 1e-9);
  // From 1 s after convergence (t >= 2 s: frames 4-7).
  const std::vector<BoneLength> later = BoneLengths(t, 1.0);
  EXPECT_EQ(later[0].frames, 4);
}

}  // namespace
}  // namespace skel::eval
