// The BVH reader and its forward kinematics against small files with answers worked out by hand,
// and malformed files that must give one-line errors naming the line.
#include "core/synth/bvh.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <numbers>
#include <string>

namespace skel::synth {
namespace {

using Eigen::Vector3d;

// Root: position channels and ZYX rotation. Mid: XYZ order. Tip: six channels in Bandai's layout
// (position channels that replace the OFFSET 99 99 99, then ZXY rotation).
constexpr const char* kThreeJoints =
    "HIERARCHY\n"
    "ROOT Root\n"
    "{\n"
    "  OFFSET 0 0 0\n"
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation\n"
    "  JOINT Mid\n"
    "  {\n"
    "    OFFSET 0 0 10\n"
    "    CHANNELS 3 Xrotation Yrotation Zrotation\n"
    "    JOINT Tip\n"
    "    {\n"
    "      OFFSET 99 99 99\n"
    "      CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "      End Site\n"
    "      {\n"
    "        OFFSET 0 0 1\n"
    "      }\n"
    "    }\n"
    "  }\n"
    "}\n"
    "MOTION\n"
    "Frames: 2\n"
    "Frame Time: .0083333\n"
    "1 2 3 90 0 0 90 90 0 0 0 5 0 0 90\n"
    "0 0 0 0 0 0 0 0 0 0 0 5 0 0 0\n";

std::string Replace(std::string text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos;
       at = text.find(from, at + to.size())) {
    text.replace(at, from.size(), to);
  }
  return text;
}

void ExpectNear(const Vector3d& a, const Vector3d& b, double tolerance = 1e-12) {
  EXPECT_LT((a - b).norm(), tolerance) << a.transpose() << " vs " << b.transpose();
}

TEST(Bvh, ParsesHierarchyAndMotion) {
  const Bvh bvh = ParseBvh(kThreeJoints, "three.bvh");
  ASSERT_EQ(bvh.joints.size(), 3U);
  EXPECT_EQ(bvh.joints[0].name, "Root");
  EXPECT_EQ(bvh.joints[1].parent, 0);
  EXPECT_EQ(bvh.joints[2].parent, 1);
  EXPECT_EQ(bvh.joints[2].first_channel, 9);
  ASSERT_EQ(bvh.joints[2].end_sites.size(), 1U);
  ExpectNear(bvh.joints[2].end_sites[0], Vector3d(0, 0, 1));
  ExpectNear(bvh.joints[2].offset, Vector3d(99, 99, 99));
  EXPECT_EQ(bvh.channel_count, 15);
  EXPECT_EQ(bvh.frame_count, 2);
  EXPECT_DOUBLE_EQ(bvh.frame_time_s, 0.0083333);
  EXPECT_EQ(bvh.joints[1].channels[0], BvhChannel::kXrotation);
  EXPECT_EQ(bvh.FindJoint("Tip"), 2);
  EXPECT_FALSE(bvh.FindJoint("tip").has_value());
  EXPECT_EQ(bvh.Children(0), std::vector<int>{1});
}

TEST(Bvh, ForwardKinematicsByHand) {
  const Bvh bvh = ParseBvh(kThreeJoints, "three.bvh");
  const BvhPose pose = ForwardKinematics(bvh, 0);
  // Root at its position channels, R = Rz(90).
  ExpectNear(pose.p_WJ[0], Vector3d(1, 2, 3));
  // Mid = root + Rz(90) (0, 0, 10).
  ExpectNear(pose.p_WJ[1], Vector3d(1, 2, 13));
  // Tip: its channels (0, 0, 5) replace the offset; Rz(90) Rx(90) Ry(90) (0, 0, 5) = (0, 5, 0).
  // (ZYX order for Mid would give (5, 0, 0) here instead.)
  ExpectNear(pose.p_WJ[2], Vector3d(1, 7, 13));
  // End Site: Tip's R = R_Mid Ry(90); R (0, 0, 1) = Rz(90) Rx(90) Ry(90) (1, 0, 0) = (-1, 0, 0).
  ExpectNear(pose.p_WJ[2] + pose.R_WJ[2] * bvh.joints[2].end_sites[0], Vector3d(0, 7, 13));
  const Eigen::Matrix3d expected = (Eigen::AngleAxisd(std::numbers::pi / 2, Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(std::numbers::pi / 2, Vector3d::UnitX()) *
                                    Eigen::AngleAxisd(std::numbers::pi / 2, Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(std::numbers::pi / 2, Vector3d::UnitY()))
                                       .toRotationMatrix();
  EXPECT_LT((pose.R_WJ[2] - expected).norm(), 1e-12);

  // Frame 1: all rotations zero, so only the root position and Tip's channels matter.
  const BvhPose rest = ForwardKinematics(bvh, 1, 10.0);
  ExpectNear(rest.p_WJ[1], Vector3d(0, 0, 100));
  ExpectNear(rest.p_WJ[2], Vector3d(0, 0, 150));
  EXPECT_THROW(ForwardKinematics(bvh, 2), std::out_of_range);
}

TEST(Bvh, ZeroPoseUsesOffsets) {
  const Bvh bvh = ParseBvh(kThreeJoints, "three.bvh");
  const BvhPose zero = ZeroPose(bvh, 2.0);
  ExpectNear(zero.p_WJ[1], Vector3d(0, 0, 20));
  ExpectNear(zero.p_WJ[2], Vector3d(198, 198, 218));
  EXPECT_TRUE(zero.R_WJ[2].isIdentity());
}

TEST(Bvh, ChannelOrdersComposeAsListed) {
  // One rotating joint over a child at (0, 0, 1), values X = 90, Y = 90 (Z = 0) in three orders.
  auto tip = [](const std::string& channels, const std::string& values) {
    const std::string text = "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 3 " + channels +
                             "\nJOINT B\n{\nOFFSET 0 0 1\nCHANNELS 0\nEnd Site\n{\nOFFSET 0 0 "
                             "0\n}\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.01\n" +
                             values + "\n";
    return ForwardKinematics(ParseBvh(text, "order.bvh"), 0).p_WJ[1];
  };
  // XYZ: Rx(90) Ry(90) z = Rx(90) x = x.
  ExpectNear(tip("Xrotation Yrotation Zrotation", "90 90 0"), Vector3d(1, 0, 0));
  // ZYX: Ry(90) Rx(90) z = Ry(90) (-y) = -y.
  ExpectNear(tip("Zrotation Yrotation Xrotation", "0 90 90"), Vector3d(0, -1, 0));
  // ZXY: Rz(90) Rx(0) Ry(90) z = Rz(90) x = y.
  ExpectNear(tip("Zrotation Xrotation Yrotation", "90 0 90"), Vector3d(0, 1, 0));
}

TEST(Bvh, PartialPositionChannelsReplaceOnlyTheirAxes) {
  const char* text =
      "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 0\nJOINT B\n{\nOFFSET 1 2 3\n"
      "CHANNELS 1 Yposition\nEnd Site\n{\nOFFSET 0 0 0\n}\n}\n}\nMOTION\nFrames: 1\n"
      "Frame Time: 0.01\n7\n";
  ExpectNear(ForwardKinematics(ParseBvh(text, "p.bvh"), 0).p_WJ[1], Vector3d(1, 7, 3));
}

TEST(Bvh, AcceptsCrlfTabsAndByteOrderMark) {
  std::string text = Replace(kThreeJoints, "\n", "\r\n");
  text = Replace(text, "Frames: ", "Frames:\t");
  text = Replace(text, "Frame Time: ", "Frame Time:\t");
  text = Replace(text, "  ", "\t");
  text = "\xEF\xBB\xBF" + text;
  const Bvh bvh = ParseBvh(text, "crlf.bvh");
  EXPECT_EQ(bvh.frame_count, 2);
  ExpectNear(ForwardKinematics(bvh, 0).p_WJ[2], Vector3d(1, 7, 13));
  // Braces on the keyword's line, a glued frame count, a name with a space, trailing blank lines.
  const char* compact =
      "HIERARCHY\nROOT My Root {\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\nEnd Site {\nOFFSET 1 0 "
      "0\n}\n}\nMOTION\nFrames:1\nFrame Time:0.5\n90\n\n\n";
  const Bvh c = ParseBvh(compact, "compact.bvh");
  EXPECT_EQ(c.joints[0].name, "My Root");
  EXPECT_EQ(c.frame_count, 1);
  EXPECT_DOUBLE_EQ(c.frame_time_s, 0.5);
}

// Every malformed file gives exactly one line: "SOURCE:LINE: problem".
void ExpectError(const std::string& text, int line, const std::string& fragment) {
  try {
    ParseBvh(text, "bad.bvh");
    ADD_FAILURE() << "no error for: " << fragment;
  } catch (const BvhError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    EXPECT_EQ(message.rfind("bad.bvh:" + std::to_string(line) + ": ", 0), 0U) << message;
    EXPECT_NE(message.find(fragment), std::string::npos) << message;
  }
}

TEST(Bvh, MalformedFilesGiveOneLineErrors) {
  const std::string good = kThreeJoints;
  // Line numbers of kThreeJoints: 24 and 25 are the frames, 22 "Frames: 2".
  ExpectError(Replace(good, "0 0 0 0 0 0 0 0 0 0 0 5 0 0 0\n", ""), 25,
              "motion ends after 1 of the 2 frames");
  ExpectError(Replace(good, "0 0 0 0 0 0 0 0 0 0 0 5 0 0 0\n", "0 0 0 0 0 0 0 0 0 0 0 5 0 0\n"), 25,
              "frame 2 has 14 values, expected 15");
  ExpectError(good + "1 2 3 4 5 6 7 8 9 10 11 12 13 14 15\n", 26, "more frame lines than");
  ExpectError(Replace(good, "Frames: 2", "Frames: 3"), 26, "motion ends after 2 of the 3 frames");
  ExpectError(Replace(good, "1 2 3 90", "1 2 x3 90"), 24, "bad number 'x3'");
  ExpectError(Replace(good, "1 2 3 90", "1 2 nan 90"), 24, "bad number 'nan'");
  ExpectError(Replace(good, "OFFSET 0 0 10", "OFFSET 0 0.1.2 10"), 8, "bad number '0.1.2'");
  ExpectError(Replace(good, "OFFSET 0 0 10", "OFFSET 0 0"), 9, "bad number 'CHANNELS'");
  // A missing '}' makes MOTION appear inside the root.
  ExpectError(Replace(good, "      }\n    }\n  }\n}\n", "      }\n    }\n  }\n"), 20,
              "unexpected 'MOTION' in joint 'Root' (missing '}')");
  ExpectError(Replace(good, "JOINT Tip\n    {\n", "JOINT Tip\n"), 11,
              "expected '{' after joint 'Tip', found 'OFFSET'");
  ExpectError(Replace(good, "Xrotation Yrotation Zrotation", "Xrotation Wrotation Zrotation"), 9,
              "unknown channel 'Wrotation'");
  ExpectError(Replace(good, "CHANNELS 3 Xrotation Yrotation Zrotation",
                      "CHANNELS 3 Xrotation Xrotation Zrotation"),
              9, "channel Xrotation twice");
  ExpectError(Replace(good, "CHANNELS 3 Xrotation", "CHANNELS 7 Xrotation"), 9,
              "bad channel count '7'");
  ExpectError(Replace(good, "    OFFSET 0 0 10\n", ""), 18, "joint 'Mid' has no OFFSET");
  ExpectError(Replace(good, "Frame Time: .0083333", "Frame Time: -1"), 23, "bad frame time");
  ExpectError(Replace(good, "Frame Time: .0083333", "Frame Tim: 1"), 23, "expected 'Frame Time:'");
  ExpectError(Replace(good, "Frames: 2", "Frames: two"), 22, "bad frame count 'two'");
  ExpectError(Replace(good, "HIERARCHY", "HIERARCHIE"), 1, "expected HIERARCHY");
  ExpectError("", 1, "empty file");
  ExpectError(good.substr(0, good.find("MOTION")), 21, "expected MOTION");
  ExpectError(good.substr(0, good.find("    JOINT Tip")), 10, "unexpected end of file in joint");
  ExpectError(Replace(good, "MOTION", "ROOT Other\n{\nOFFSET 0 0 0\n}\nMOTION"), 21,
              "a second ROOT");
  ExpectError(Replace(good, "JOINT Tip", "JOINT Mid"), 10, "duplicate joint name 'Mid'");
}

TEST(Bvh, EveryTruncationIsAnErrorOrAFile) {
  const std::string good = kThreeJoints;
  for (std::size_t n = 0; n < good.size(); ++n) {
    try {
      const Bvh bvh = ParseBvh(good.substr(0, n), "cut.bvh");
      // Only a cut inside the last line's final value can still parse.
      EXPECT_GE(n, good.size() - 3) << n;
      EXPECT_EQ(bvh.frame_count, 2);
    } catch (const BvhError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("cut.bvh:", 0), 0U);
    }
  }
}

TEST(Bvh, ReadBvhNamesTheFile) {
  try {
    ReadBvh("/nonexistent/dir/x.bvh");
    ADD_FAILURE();
  } catch (const BvhError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/dir/x.bvh: cannot open");
  }
}

}  // namespace
}  // namespace skel::synth
