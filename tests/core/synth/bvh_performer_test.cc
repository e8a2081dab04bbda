// The BVH performer on a small full-body BVH written by the test (Y-up, centimetres, CMU-like
// layout, smooth motion in every rotation channel), so that it runs without ../shared.
#include "core/synth/bvh_performer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <string>

#include "tests/support/phasespace_suit.h"

namespace skel::synth {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

struct TestJoint {
  const char* name;
  int parent;
  Vector3d offset;  // cm
  const char* channels;
};

// Facing +Z, left +X, up +Y, like the CMU files.
const std::vector<TestJoint>& Skeleton() {
  static const std::vector<TestJoint> kJoints = {
      {"Hips", -1, {0, 0, 0}, "Xposition Yposition Zposition Zrotation Yrotation Xrotation"},
      {"Spine", 0, {0, 10, 0}, "Zrotation Yrotation Xrotation"},
      {"Chest", 1, {0, 10, 0}, "Zrotation Yrotation Xrotation"},
      {"Neck", 2, {0, 15, 0}, "Zrotation Yrotation Xrotation"},
      {"Head", 3, {0, 8, 0}, "Zrotation Yrotation Xrotation"},
      {"LClav", 2, {2, 12, 0}, "Zrotation Yrotation Xrotation"},
      {"LArm", 5, {15, 0, 0}, "Zrotation Xrotation Yrotation"},
      {"LFore", 6, {28, 0, 0}, "Zrotation Xrotation Yrotation"},
      {"LHand", 7, {25, 0, 0}, "Zrotation Xrotation Yrotation"},
      {"RClav", 2, {-2, 12, 0}, "Zrotation Yrotation Xrotation"},
      {"RArm", 9, {-15, 0, 0}, "Zrotation Xrotation Yrotation"},
      {"RFore", 10, {-28, 0, 0}, "Zrotation Xrotation Yrotation"},
      {"RHand", 11, {-25, 0, 0}, "Zrotation Xrotation Yrotation"},
      {"LUpLeg", 0, {9, -5, 0}, "Zrotation Yrotation Xrotation"},
      {"LLeg", 13, {0, -42, 0}, "Zrotation Yrotation Xrotation"},
      {"LFoot", 14, {0, -41, 0}, "Zrotation Yrotation Xrotation"},
      {"LToe", 15, {0, -5, 12}, ""},
      {"RUpLeg", 0, {-9, -5, 0}, "Zrotation Yrotation Xrotation"},
      {"RLeg", 17, {0, -42, 0}, "Zrotation Yrotation Xrotation"},
      {"RFoot", 18, {0, -41, 0}, "Zrotation Yrotation Xrotation"},
      {"RToe", 19, {0, -5, 12}, ""},
  };
  return kJoints;
}

Vector3d EndSite(const std::string& name) {
  if (name == "Head") return {0, 15, 0};
  if (name == "LHand") return {10, 0, 0};
  if (name == "RHand") return {-10, 0, 0};
  if (name == "LToe" || name == "RToe") return {0, 0, 5};
  return {0, 0, 0};
}

int ChannelCount(const char* channels) {
  int n = 0;
  for (const char* c = channels; *c != '\0'; ++c) n += *c == 'n' && c[1] == ' ' ? 1 : 0;
  return *channels == '\0' ? 0 : n + 1;
}

// `frames` frames at `rate`; smooth motion in every channel; frame 0 a synthetic T-pose (all
// rotations zero, root position as frame 1) when asked.
std::string MakeBvh(int frames, double rate, bool tpose = false) {
  std::string text = "HIERARCHY\n";
  const auto& joints = Skeleton();
  std::vector<int> depth_close;
  std::function<void(int, int)> write = [&](int j, int depth) {
    const TestJoint& t = joints[static_cast<std::size_t>(j)];
    const std::string pad(static_cast<std::size_t>(2 * depth), ' ');
    text += pad + (t.parent < 0 ? "ROOT " : "JOINT ") + t.name + "\n" + pad + "{\n";
    char line[128];
    std::snprintf(line, sizeof line, "%s  OFFSET %g %g %g\n", pad.c_str(), t.offset.x(),
                  t.offset.y(), t.offset.z());
    text += line;
    text += pad + "  CHANNELS " + std::to_string(ChannelCount(t.channels)) +
            (*t.channels != '\0' ? " " : "") + t.channels + "\n";
    bool child = false;
    for (std::size_t k = 0; k < joints.size(); ++k) {
      if (joints[k].parent == j) {
        write(static_cast<int>(k), depth + 1);
        child = true;
      }
    }
    if (!child) {
      const Vector3d e = EndSite(t.name);
      std::snprintf(line, sizeof line, "%s  End Site\n%s  {\n%s    OFFSET %g %g %g\n%s  }\n",
                    pad.c_str(), pad.c_str(), pad.c_str(), e.x(), e.y(), e.z(), pad.c_str());
      text += line;
    }
    text += pad + "}\n";
  };
  write(0, 0);
  text += "MOTION\nFrames: " + std::to_string(frames) + "\nFrame Time: ";
  char number[64];
  std::snprintf(number, sizeof number, "%.9f\n", 1.0 / rate);
  text += number;
  for (int f = 0; f < frames; ++f) {
    const double t = f / rate;
    int channel = 0;
    for (const TestJoint& j : joints) {
      for (int c = 0; c < ChannelCount(j.channels); ++c, ++channel) {
        double v = 0.0;
        const double phase = 0.7 * channel;
        const double freq = 0.3 + 0.05 * (channel % 11);
        if (j.parent < 0 && c < 3) {
          const double base[3] = {10.0, 95.0, -20.0};
          v = base[c] + (c == 1 ? 3.0 : 40.0) * std::sin(2 * std::numbers::pi * 0.2 * t + phase);
          if (tpose && f == 0) {
            v = base[c] +
                (c == 1 ? 3.0 : 40.0) * std::sin(2 * std::numbers::pi * 0.2 * (1.0 / rate) + phase);
          }
        } else if (!(tpose && f == 0)) {
          v = (j.parent < 0 ? 60.0 : 25.0) * std::sin(2 * std::numbers::pi * freq * t + phase);
        }
        std::snprintf(number, sizeof number, "%s%.5f", channel == 0 ? "" : " ", v);
        text += number;
      }
    }
    text += "\n";
  }
  return text;
}

BvhMapping TestMapping() {
  BvhMapping m;
  m.name = "test";
  m.mm_per_unit = 10.0;
  m.up_axis = 'y';
  m.segment_bone = {"Head",  "Chest",  "Hips", "RArm",  "RFore",  "RHand", "LArm", "LFore",
                    "LHand", "RUpLeg", "RLeg", "RFoot", "LUpLeg", "LLeg",  "LFoot"};
  m.joint_centre = {"Neck",  "Spine",  "RArm", "RFore", "RHand",  "LArm", "LFore",
                    "LHand", "RUpLeg", "RLeg", "RFoot", "LUpLeg", "LLeg", "LFoot"};
  return m;
}

std::size_t Seg(std::string_view name) {
  for (std::size_t s = 0; s < kSegmentNames.size(); ++s) {
    if (kSegmentNames[s] == name) return s;
  }
  return kSegmentNames.size();
}
std::size_t Jnt(std::string_view name) {
  for (std::size_t j = 0; j < kStandardJoints.size(); ++j) {
    if (kStandardJoints[j].name == name) return j;
  }
  return kStandardJoints.size();
}

// File axes (x, y, z) in cm -> world (z, x, y) in mm.
Vector3d ToWorld(const Vector3d& p) { return 10.0 * Vector3d(p.z(), p.x(), p.y()); }

void ExpectRigidIdentity(const PerformerMotion& m, double tolerance_mm) {
  double worst = 0.0;
  for (int f = 0; f < m.frame_count; ++f) {
    for (std::size_t j = 0; j < kJointCount; ++j) {
      const std::size_t a = Seg(kStandardJoints[j].parent);
      const std::size_t b = Seg(kStandardJoints[j].child);
      const Vector3d from_a = m.R(f, a) * m.c_parent[j] + m.p(f, a);
      const Vector3d from_b = m.R(f, b) * m.c_child[j] + m.p(f, b);
      worst = std::max({worst, (from_a - from_b).norm(), (from_a - m.joint(f, j)).norm()});
    }
  }
  EXPECT_LT(worst, tolerance_mm);
}

TEST(BvhPerformer, RigidJointsAreExactBallJoints) {
  const Bvh bvh = ParseBvh(MakeBvh(240, 120.0), "test.bvh");
  const PerformerMotion m = MakePerformerMotion(bvh, TestMapping(), {});
  EXPECT_EQ(m.frame_count, 240);
  EXPECT_EQ(m.rate_hz, 120.0);
  EXPECT_EQ(m.skipped_frames, 0);
  ExpectRigidIdentity(m, 1e-9);
  // Segment orientations are the bones' full FK rotations, in the Z-up world.
  Matrix3d C;
  C << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  for (int f = 0; f < m.frame_count; f += 17) {
    const BvhPose pose = ForwardKinematics(bvh, f);
    for (std::size_t s = 0; s < kSegmentCount; ++s) {
      const Matrix3d R =
          C * pose.R_WJ[static_cast<std::size_t>(*bvh.FindJoint(TestMapping().segment_bone[s]))] *
          C.transpose();
      ASSERT_LT((m.R(f, s) - R).norm(), 1e-12);
    }
    // The pelvis sits at the root's position channels, converted.
    ASSERT_LT((m.p(f, Seg("pelvis")) - ToWorld(pose.p_WJ[0])).norm(), 1e-9);
  }
}

TEST(BvhPerformer, BoneLengthsAndRestCentresComeFromOffsets) {
  const Bvh bvh = ParseBvh(MakeBvh(60, 120.0), "test.bvh");
  for (const RestPose rest : {RestPose::kMean, RestPose::kZero}) {
    MotionOptions o;
    o.rest = rest;
    const PerformerMotion m = MakePerformerMotion(bvh, TestMapping(), o);
    EXPECT_NEAR(m.rest[Seg("l_upper_leg")].length_mm, 420.0, 1e-9);
    EXPECT_NEAR(m.rest[Seg("r_lower_leg")].length_mm, 410.0, 1e-9);
    EXPECT_NEAR(m.rest[Seg("l_upper_arm")].length_mm, 280.0, 1e-9);
    EXPECT_NEAR(m.rest[Seg("r_lower_arm")].length_mm, 250.0, 1e-9);
    // The toe has no channels: the foot reaches the toe's End Site, |(0, -5, 17)| cm.
    EXPECT_NEAR(m.rest[Seg("l_foot")].length_mm, 10.0 * std::hypot(5.0, 17.0), 1e-9);
    // The knee in the thigh's frame: the OFFSET (0, -42, 0) cm in world axes; zero in the shank's.
    EXPECT_LT((m.c_parent[Jnt("l_knee")] - Vector3d(0, 0, -420)).norm(), 1e-9);
    EXPECT_LT(m.c_child[Jnt("l_knee")].norm(), 1e-9);
    EXPECT_LT((m.c_parent[Jnt("r_hip")] - Vector3d(0, -90, -50)).norm(), 1e-9);
    ExpectRigidIdentity(m, 1e-9);
  }
  MotionOptions zero;
  zero.rest = RestPose::kZero;
  const PerformerMotion z = MakePerformerMotion(bvh, TestMapping(), zero);
  // The root joint (Spine) in the chest's frame, in the zero pose: minus Chest's OFFSET.
  EXPECT_LT((z.c_child[Jnt("root")] - Vector3d(0, 0, -100)).norm(), 1e-9);
  EXPECT_LT((z.c_parent[Jnt("l_shoulder")] - Vector3d(0, 170, 120)).norm(), 1e-9);
}

TEST(BvhPerformer, BvhJointModelUsesTheFilesOwnPositions) {
  const Bvh bvh = ParseBvh(MakeBvh(120, 120.0), "test.bvh");
  MotionOptions o;
  o.joint_model = JointModel::kBvh;
  const PerformerMotion m = MakePerformerMotion(bvh, TestMapping(), o);
  const BvhMapping map = TestMapping();
  double drift = 0.0;
  for (int f = 0; f < m.frame_count; ++f) {
    const BvhPose pose = ForwardKinematics(bvh, f);
    for (std::size_t j = 0; j < kJointCount; ++j) {
      const Vector3d fk =
          ToWorld(pose.p_WJ[static_cast<std::size_t>(*bvh.FindJoint(map.joint_centre[j]))]);
      ASSERT_LT((m.joint(f, j) - fk).norm(), 1e-9);
    }
    for (std::size_t s = 0; s < kSegmentCount; ++s) {
      const Vector3d fk =
          ToWorld(pose.p_WJ[static_cast<std::size_t>(*bvh.FindJoint(map.segment_bone[s]))]);
      ASSERT_LT((m.p(f, s) - fk).norm(), 1e-9);
    }
    // The shoulder is not fixed in the chest's frame: the clavicle moves it.
    const std::size_t chest = Seg("chest");
    const std::size_t ls = Jnt("l_shoulder");
    drift = std::max(
        drift,
        (m.R(f, chest).transpose() * (m.joint(f, ls) - m.p(f, chest)) - m.c_parent[ls]).norm());
  }
  EXPECT_GT(drift, 10.0);
}

TEST(BvhPerformer, ResamplesBySlerpAndLinearInterpolation) {
  const Bvh bvh = ParseBvh(MakeBvh(121, 120.0), "test.bvh");
  const PerformerMotion base = MakePerformerMotion(bvh, TestMapping(), {});
  MotionOptions o;
  o.fps = 240.0;
  const PerformerMotion m = MakePerformerMotion(bvh, TestMapping(), o);
  ASSERT_EQ(m.frame_count, 241);
  EXPECT_EQ(m.rate_hz, 240.0);
  ExpectRigidIdentity(m, 1e-9);
  const std::size_t pelvis = Seg("pelvis");
  const std::size_t hand = Seg("l_hand");
  for (int k = 0; k + 1 < base.frame_count; k += 10) {
    EXPECT_LT((m.R(2 * k, hand) - base.R(k, hand)).norm(), 1e-12);
    EXPECT_LT((m.p(2 * k, pelvis) - base.p(k, pelvis)).norm(), 1e-9);
    EXPECT_LT((m.p(2 * k + 1, pelvis) - 0.5 * (base.p(k, pelvis) + base.p(k + 1, pelvis))).norm(),
              1e-9);
    // Halfway in rotation: equal angles to both neighbours, on the geodesic between them.
    const double a = Eigen::AngleAxisd(base.R(k, hand).transpose() * m.R(2 * k + 1, hand)).angle();
    const double b =
        Eigen::AngleAxisd(m.R(2 * k + 1, hand).transpose() * base.R(k + 1, hand)).angle();
    const double whole =
        Eigen::AngleAxisd(base.R(k, hand).transpose() * base.R(k + 1, hand)).angle();
    EXPECT_NEAR(a, b, 1e-9);
    EXPECT_NEAR(a + b, whole, 1e-9);
  }
  o.fps = 50.0;
  const PerformerMotion slow = MakePerformerMotion(bvh, TestMapping(), o);
  EXPECT_EQ(slow.frame_count, 51);  // 1 s of motion at 50 Hz, both ends included
  ExpectRigidIdentity(slow, 1e-9);
}

TEST(BvhPerformer, WindowAndTPose) {
  const Bvh plain = ParseBvh(MakeBvh(241, 120.0), "plain.bvh");
  EXPECT_FALSE(IsSyntheticTPose(plain));
  MotionOptions window;
  window.start_s = 0.5;
  window.seconds = 1.0;
  const PerformerMotion w = MakePerformerMotion(plain, TestMapping(), window);
  EXPECT_EQ(w.frame_count, 120);
  EXPECT_LT((w.p(0, Seg("pelvis")) - ToWorld(ForwardKinematics(plain, 60).p_WJ[0])).norm(), 1e-9);

  const Bvh tpose = ParseBvh(MakeBvh(241, 120.0, true), "tpose.bvh");
  EXPECT_TRUE(IsSyntheticTPose(tpose));
  const PerformerMotion t = MakePerformerMotion(tpose, TestMapping(), {});
  EXPECT_EQ(t.skipped_frames, 1);
  EXPECT_TRUE(t.skipped_tpose);
  EXPECT_EQ(t.frame_count, 240);
  EXPECT_LT((t.p(0, Seg("pelvis")) - ToWorld(ForwardKinematics(tpose, 1).p_WJ[0])).norm(), 1e-9);
  BvhMapping keep = TestMapping();
  keep.skip_frames = 0;
  EXPECT_EQ(MakePerformerMotion(tpose, keep, {}).frame_count, 241);

  MotionOptions late;
  late.start_s = 5.0;
  EXPECT_THROW(MakePerformerMotion(plain, TestMapping(), late), std::invalid_argument);
}

TEST(BvhPerformer, MappingErrorsNameTheEntry) {
  const Bvh bvh = ParseBvh(MakeBvh(10, 120.0), "test.bvh");
  EXPECT_FALSE(DetectBvhMapping(bvh).has_value());
  BvhMapping m = TestMapping();
  m.segment_bone[Seg("pelvis")] = "Nope";
  try {
    MakePerformerMotion(bvh, m, {});
    ADD_FAILURE();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "test.bvh: mapping test: segment pelvis: no BVH joint 'Nope'");
  }
  m = TestMapping();
  m.joint_centre[Jnt("l_knee")] = "Knee";
  EXPECT_THROW(CheckBvhMapping(m, bvh), std::runtime_error);
  m = TestMapping();
  m.up_axis = 'w';
  EXPECT_THROW(CheckBvhMapping(m, bvh), std::runtime_error);
  EXPECT_TRUE(FindBuiltInBvhMapping("cmu-max").has_value());
  EXPECT_EQ(BuiltInBvhMappings().size(), 4U);
}

// Pairwise distances of each segment's markers over all frames (truth, mm).
double WorstDistanceChange(const SynthRecording& rec, const std::vector<MarkerAttachment>& att) {
  const auto points = static_cast<std::size_t>(rec.measured.point_count());
  double worst = 0.0;
  for (std::size_t a = 0; a < points; ++a) {
    for (std::size_t b = a + 1; b < points; ++b) {
      const auto ma = static_cast<std::size_t>(rec.marker_of_point[a]);
      const auto mb = static_cast<std::size_t>(rec.marker_of_point[b]);
      if (att[ma].segment != att[mb].segment) continue;
      const double d0 = (rec.truth[a] - rec.truth[b]).norm();
      for (int f = 1; f < rec.measured.frame_count; ++f) {
        const std::size_t base = static_cast<std::size_t>(f) * points;
        worst = std::max(worst, std::abs((rec.truth[base + a] - rec.truth[base + b]).norm() - d0));
        const float* p = rec.measured.position(f, static_cast<int>(a));
        const float* q = rec.measured.position(f, static_cast<int>(b));
        const double measured = std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]);
        EXPECT_NEAR(measured, d0, 2e-3);
      }
    }
  }
  return worst;
}

TEST(BvhPerformer, MarkersAreRigidOnTheirSegmentsWithoutNoise) {
  const Bvh bvh = ParseBvh(MakeBvh(240, 120.0), "test.bvh");
  const PerformerMotion m = MakePerformerMotion(bvh, TestMapping(), {});
  const MarkerSet suit = testing::PhaseSpaceSuit();
  const auto att = AttachMarkers(suit, m, 7);
  ASSERT_EQ(att.size(), 47U);
  RenderOptions quiet;
  quiet.noise_mm = 0.0;
  quiet.skin_mm = 0.0;
  const SynthRecording rec = RenderMarkers(m, suit, att, quiet);
  ASSERT_EQ(rec.measured.point_count(), 47);
  EXPECT_EQ(rec.measured.labels[46], "46");
  EXPECT_EQ(rec.measured.frame_count, 240);
  EXPECT_EQ(rec.measured.rate_hz, 120.0);
  EXPECT_LT(WorstDistanceChange(rec, att), 1e-9);
  // Well spread: at least 60 mm apart on the big segments, 35 mm on the hands.
  for (std::size_t s = 0; s < kSegmentCount; ++s) {
    std::vector<Vector3d> on;
    for (const auto& a : att) {
      if (a.segment == s) on.push_back(a.p_SM);
    }
    ASSERT_EQ(on.size(), suit.segments()[s].markers.size());
    const bool hand = kSegmentNames[s].ends_with("hand");
    for (std::size_t i = 0; i < on.size(); ++i) {
      for (std::size_t k = i + 1; k < on.size(); ++k) {
        EXPECT_GT((on[i] - on[k]).norm(), hand ? 35.0 : 60.0) << kSegmentNames[s];
      }
    }
    // Non-collinear: the triangle of the first three has a real area.
    EXPECT_GT((on[1] - on[0]).cross(on[2] - on[0]).norm(), 1000.0) << kSegmentNames[s];
  }
  // Head above chest above pelvis above feet, in the first frame.
  auto height = [&](std::size_t s) {
    double z = 0;
    int n = 0;
    for (std::size_t p = 0; p < 47; ++p) {
      if (att[static_cast<std::size_t>(rec.marker_of_point[p])].segment == s) {
        z += rec.truth[p].z();
        ++n;
      }
    }
    return z / n;
  };
  EXPECT_GT(height(Seg("head")), height(Seg("chest")));
  EXPECT_GT(height(Seg("chest")), height(Seg("pelvis")));
  EXPECT_GT(height(Seg("pelvis")), height(Seg("l_lower_leg")));
  EXPECT_GT(height(Seg("l_lower_leg")), height(Seg("l_foot")));
}

TEST(BvhPerformer, SharedMarkerSitsAtTheJoint) {
  const Bvh bvh = ParseBvh(MakeBvh(60, 120.0), "test.bvh");
  const PerformerMotion m = MakePerformerMotion(bvh, TestMapping(), {});
  MarkerSetSpec spec;
  spec.name = "knee";
  spec.segments = {{"l_upper_leg", {{std::nullopt, "THI"}, {std::nullopt, "KNE"}}},
                   {"l_lower_leg", {{std::nullopt, "KNE"}, {std::nullopt, "SHN"}}}};
  spec.joints = {{"l_knee", "l_upper_leg", "l_lower_leg"}};
  const MarkerSet set = MarkerSet::Build(spec);
  const auto att = AttachMarkers(set, m, 1);
  RenderOptions quiet;
  quiet.noise_mm = quiet.skin_mm = 0.0;
  const SynthRecording rec = RenderMarkers(m, set, att, quiet);
  ASSERT_EQ(rec.measured.labels[1], "KNE");
  for (int f = 0; f < m.frame_count; ++f) {
    ASSERT_LT((rec.truth[static_cast<std::size_t>(f) * 3 + 1] - m.joint(f, Jnt("l_knee"))).norm(),
              1e-9);
  }
}

TEST(BvhPerformer, NoiseAndSkinHaveTheirStandardDeviations) {
  const Bvh bvh = ParseBvh(MakeBvh(1801, 120.0), "test.bvh");
  const PerformerMotion m = MakePerformerMotion(bvh, TestMapping(), {});
  const MarkerSet suit = testing::PhaseSpaceSuit();
  const auto att = AttachMarkers(suit, m, 3);
  auto deviation = [&](double noise, double skin, double* max_step) {
    RenderOptions o;
    o.noise_mm = noise;
    o.skin_mm = skin;
    o.seed = 11;
    const SynthRecording rec = RenderMarkers(m, suit, att, o);
    double sum = 0.0, sum2 = 0.0;
    long long n = 0;
    *max_step = 0.0;
    for (int f = 0; f < rec.measured.frame_count; ++f) {
      for (int p = 0; p < rec.measured.point_count(); ++p) {
        const std::size_t i = static_cast<std::size_t>(f) * 47 + static_cast<std::size_t>(p);
        for (int a = 0; a < 3; ++a) {
          const double e = rec.measured.position(f, p)[a] - rec.truth[i][a];
          sum += e;
          sum2 += e * e;
          ++n;
          if (f > 0) {
            const double prev = rec.measured.position(f - 1, p)[a] - rec.truth[i - 47][a];
            *max_step = std::max(*max_step, std::abs(e - prev));
          }
        }
      }
    }
    EXPECT_NEAR(sum / n, 0.0, 0.1 * std::max(noise, skin));
    return std::sqrt(sum2 / n);
  };
  double step = 0.0;
  EXPECT_NEAR(deviation(2.0, 0.0, &step), 2.0, 0.03);
  // Skin motion is slow: a few sinusoids below 1 Hz move a marker well under 1 mm per frame.
  EXPECT_NEAR(deviation(0.0, 3.0, &step), 3.0, 0.3);
  EXPECT_LT(step, 1.0);
  EXPECT_NEAR(deviation(2.0, 3.0, &step), std::sqrt(13.0), 0.4);
}

TEST(BvhPerformer, PercentageOcclusionHitsItsFraction) {
  const Bvh bvh = ParseBvh(MakeBvh(2401, 120.0), "test.bvh");
  const PerformerMotion m = MakePerformerMotion(bvh, TestMapping(), {});
  const MarkerSet suit = testing::PhaseSpaceSuit();
  const auto att = AttachMarkers(suit, m, 1);
  for (const char* spec : {"segment:0.5-2:30%", "single:0.1-0.5:10%", "pair:1-2:50%"}) {
    RenderOptions o;
    o.occlusion = ParseOcclusionSpec(spec);
    const SynthRecording rec = RenderMarkers(m, suit, att, o);
    const double wanted =
        std::stod(std::string(spec).substr(std::string(spec).rfind(':') + 1)) / 100.0;
    EXPECT_NEAR(rec.occluded_frame_fraction, wanted, 0.02) << spec;
    int frames_with_gaps = 0;
    for (int f = 0; f < rec.measured.frame_count; ++f) {
      bool any = false;
      for (int p = 0; p < 47; ++p) {
        if (rec.measured.missing(f, p)) {
          any = true;
          const float* xyz = rec.measured.position(f, p);
          ASSERT_TRUE(xyz[0] == 0.0F && xyz[1] == 0.0F && xyz[2] == 0.0F);
          ASSERT_GE(f, 120) << "gap before the lead-in";
        }
      }
      frames_with_gaps += any ? 1 : 0;
    }
    EXPECT_NEAR(static_cast<double>(frames_with_gaps) / rec.measured.frame_count,
                rec.occluded_frame_fraction, 1e-12);
  }
}

TEST(BvhPerformer, SameSeedSameRecording) {
  const Bvh bvh = ParseBvh(MakeBvh(300, 120.0), "test.bvh");
  const PerformerMotion m = MakePerformerMotion(bvh, TestMapping(), {});
  const MarkerSet suit = testing::PhaseSpaceSuit();
  RenderOptions o;
  o.occlusion = ParseOcclusionSpec("single:0.1-0.5:5,segment:0.5-1:20%");
  o.seed = 5;
  const auto a = RenderMarkers(m, suit, AttachMarkers(suit, m, 5), o);
  const auto b = RenderMarkers(m, suit, AttachMarkers(suit, m, 5), o);
  EXPECT_EQ(a.measured.xyz, b.measured.xyz);
  EXPECT_EQ(a.measured.residual, b.measured.residual);
  o.seed = 6;
  const auto c = RenderMarkers(m, suit, AttachMarkers(suit, m, 6), o);
  EXPECT_NE(a.measured.xyz, c.measured.xyz);
  // Changing the occlusion leaves the noise of the visible samples alone.
  o.seed = 5;
  o.occlusion = {};
  const auto d = RenderMarkers(m, suit, AttachMarkers(suit, m, 5), o);
  for (std::size_t i = 0; i < a.measured.residual.size(); ++i) {
    if (a.measured.residual[i] >= 0.0F) {
      ASSERT_EQ(a.measured.xyz[3 * i], d.measured.xyz[3 * i]);
    }
  }
}

}  // namespace
}  // namespace skel::synth
