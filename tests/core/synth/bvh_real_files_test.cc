// The BVH reader and performer against the real BVH files of ../shared/data/bvh, with the
// figures of that folder's SOURCES.md. Skips with a message when the folder is absent.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/synth/bvh.h"
#include "core/synth/bvh_performer.h"
#include "tests/support/phasespace_suit.h"

namespace skel::synth {
namespace {

const std::filesystem::path kBvh = std::filesystem::path(SKEL_SHARED_DATA_DIR) / "bvh";
constexpr double kCmu = 25.4 / 0.45;  // mm per CMU unit

struct Facts {
  const char* file;
  int frames;
  double rate;
  int joints;
  int end_sites;
  const char* family;
  int skipped;
  // Left / right, mm: hip-knee, knee-ankle, shoulder-elbow, elbow-wrist.
  double thigh[2], shank[2], upper_arm[2], forearm[2];
};

void PrintTo(const Facts& f, std::ostream* os) { *os << f.file; }

std::size_t Seg(std::string_view name) {
  for (std::size_t s = 0; s < kSegmentNames.size(); ++s) {
    if (kSegmentNames[s] == name) return s;
  }
  return kSegmentNames.size();
}

class RealBvh : public ::testing::TestWithParam<Facts> {};

TEST_P(RealBvh, MatchesSources) {
  const Facts& f = GetParam();
  const auto path = kBvh / f.file;
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent (../shared not here)";
  const Bvh bvh = ReadBvh(path.string());
  EXPECT_EQ(bvh.frame_count, f.frames);
  EXPECT_EQ(static_cast<int>(bvh.joints.size()), f.joints);
  int end_sites = 0;
  for (const BvhJoint& j : bvh.joints) end_sites += static_cast<int>(j.end_sites.size());
  EXPECT_EQ(end_sites, f.end_sites);
  EXPECT_NEAR(1.0 / bvh.frame_time_s, f.rate, 1e-3);

  const auto mapping = DetectBvhMapping(bvh);
  ASSERT_TRUE(mapping.has_value());
  EXPECT_EQ(mapping->name, f.family);
  EXPECT_NO_THROW(CheckBvhMapping(*mapping, bvh));  // all 15 segments and 14 joints map
  EXPECT_EQ(IsSyntheticTPose(bvh), f.skipped == 1);

  const PerformerMotion m = MakePerformerMotion(bvh, *mapping, {});
  EXPECT_EQ(m.bvh_rate_hz, f.rate);
  EXPECT_EQ(m.rate_hz, f.rate);
  EXPECT_EQ(m.skipped_frames, f.skipped);
  EXPECT_EQ(m.frame_count, f.frames - f.skipped);
  const char* sides[2] = {"l_", "r_"};
  for (int s = 0; s < 2; ++s) {
    const std::string side = sides[s];
    EXPECT_NEAR(m.rest[Seg(side + "upper_leg")].length_mm, f.thigh[s], 0.02) << side;
    EXPECT_NEAR(m.rest[Seg(side + "lower_leg")].length_mm, f.shank[s], 0.02) << side;
    EXPECT_NEAR(m.rest[Seg(side + "upper_arm")].length_mm, f.upper_arm[s], 0.02) << side;
    EXPECT_NEAR(m.rest[Seg(side + "lower_arm")].length_mm, f.forearm[s], 0.02) << side;
  }

  // Standing at the start, head above the pelvis, ankles below the knees, toes forward.
  const std::size_t pelvis = Seg("pelvis");
  const std::size_t head = Seg("head");
  EXPECT_GT(m.p(0, pelvis).z(), 850.0);
  EXPECT_LT(m.p(0, pelvis).z(), 1050.0);
  int head_up = 0;
  int ankles_down = 0;
  double toes_forward = 0.0;
  double worst = 0.0;
  for (int n = 0; n < m.frame_count; ++n) {
    head_up += m.p(n, head).z() > m.p(n, pelvis).z() ? 1 : 0;
    ankles_down +=
        m.joint(n, 10).z() < m.joint(n, 9).z() && m.joint(n, 13).z() < m.joint(n, 12).z() ? 1 : 0;
    const Eigen::Vector3d forward = m.R(n, pelvis) * m.rest[pelvis].R_SA.col(0);
    for (const char* foot : {"l_foot", "r_foot"}) {
      const std::size_t s = Seg(foot);
      toes_forward +=
          forward.dot((m.R(n, s) * (m.rest[s].p_distal - m.rest[s].p_proximal)).normalized()) /
          (2.0 * m.frame_count);
    }
    for (std::size_t j = 0; j < kJointCount; ++j) {
      const std::size_t a = Seg(kStandardJoints[j].parent);
      const std::size_t b = Seg(kStandardJoints[j].child);
      const Eigen::Vector3d from_a = m.R(n, a) * m.c_parent[j] + m.p(n, a);
      const Eigen::Vector3d from_b = m.R(n, b) * m.c_child[j] + m.p(n, b);
      worst = std::max({worst, (from_a - from_b).norm(), (from_a - m.joint(n, j)).norm()});
    }
  }
  EXPECT_GE(head_up, 0.99 * m.frame_count);
  EXPECT_GE(ankles_down, 0.9 * m.frame_count);
  EXPECT_GT(toes_forward, 0.2);  // negative if left and right were swapped
  EXPECT_LT(worst, 1e-9);        // exact ball joints, every frame

  // The PhaseSpace suit rides rigidly: constant distances within each segment.
  const MarkerSet suit = testing::PhaseSpaceSuit();
  const auto att = AttachMarkers(suit, m, 1);
  RenderOptions quiet;
  quiet.noise_mm = quiet.skin_mm = 0.0;
  const SynthRecording rec = RenderMarkers(m, suit, att, quiet);
  double change = 0.0;
  for (std::size_t a = 0; a < 47; ++a) {
    for (std::size_t b = a + 1; b < 47; ++b) {
      if (att[static_cast<std::size_t>(rec.marker_of_point[a])].segment !=
          att[static_cast<std::size_t>(rec.marker_of_point[b])].segment) {
        continue;
      }
      const double d0 = (rec.truth[a] - rec.truth[b]).norm();
      for (int n = 1; n < m.frame_count; n += 3) {
        const std::size_t base = static_cast<std::size_t>(n) * 47;
        change =
            std::max(change, std::abs((rec.truth[base + a] - rec.truth[base + b]).norm() - d0));
      }
    }
  }
  EXPECT_LT(change, 1e-9);
}

INSTANTIATE_TEST_SUITE_P(SharedBvh, RealBvh,
                         ::testing::Values(Facts{"cmu_13_29.bvh",
                                                 4593,
                                                 120,
                                                 31,
                                                 7,
                                                 "cmu-mb-2010",
                                                 1,
                                                 {7.6116 * kCmu, 7.4215 * kCmu},
                                                 {8.1239 * kCmu, 8.2089 * kCmu},
                                                 {5.4019 * kCmu, 6.1067 * kCmu},
                                                 {3.6856 * kCmu, 3.6305 * kCmu}},
                                           Facts{"cmu_01_01.bvh",
                                                 2752,
                                                 120,
                                                 31,
                                                 7,
                                                 "cmu-mb-2008",
                                                 1,
                                                 {7.1578 * kCmu, 7.4339 * kCmu},
                                                 {7.4914 * kCmu, 7.5091 * kCmu},
                                                 {4.9830 * kCmu, 5.2419 * kCmu},
                                                 {3.4836 * kCmu, 3.4442 * kCmu}},
                                           Facts{"cmu_131_01_maxfriendly.bvh",
                                                 994,
                                                 120,
                                                 31,
                                                 7,
                                                 "cmu-max",
                                                 0,
                                                 {7.2899 * kCmu, 7.2089 * kCmu},
                                                 {6.9227 * kCmu, 6.9718 * kCmu},
                                                 {4.2511 * kCmu, 4.4607 * kCmu},
                                                 {3.2759 * kCmu, 3.4442 * kCmu}},
                                           Facts{"bandai1_kick_normal_001.bvh",
                                                 358,
                                                 30,
                                                 22,
                                                 5,
                                                 "bandai-namco",
                                                 0,
                                                 {390.811, 390.811},
                                                 {409.854, 409.854},
                                                 {243.286, 243.289},
                                                 {222.916, 222.915}},
                                           Facts{"bandai1_punch_normal_002.bvh",
                                                 284,
                                                 30,
                                                 22,
                                                 5,
                                                 "bandai-namco",
                                                 0,
                                                 {390.811, 390.811},
                                                 {409.854, 409.854},
                                                 {243.286, 243.289},
                                                 {222.916, 222.915}},
                                           Facts{"bandai1_dance-short_normal_001.bvh",
                                                 1901,
                                                 30,
                                                 22,
                                                 5,
                                                 "bandai-namco",
                                                 0,
                                                 {390.811, 390.811},
                                                 {409.854, 409.854},
                                                 {243.286, 243.289},
                                                 {222.916, 222.915}},
                                           Facts{"bandai1_slash_normal_001.bvh",
                                                 402,
                                                 30,
                                                 22,
                                                 5,
                                                 "bandai-namco",
                                                 0,
                                                 {390.811, 390.811},
                                                 {409.854, 409.854},
                                                 {243.286, 243.289},
                                                 {222.916, 222.915}}));

}  // namespace
}  // namespace skel::synth
