// BVH mapping files (daemon/config/bvh_mapping_loader.h): a full mapping, a built-in base with
// overrides, and one-line errors.
#include "daemon/config/bvh_mapping_loader.h"

#include <gtest/gtest.h>

#include <string>

namespace skel::config {
namespace {

std::string FullMapping() {
  std::string text = "name = \"rig\"\nmm_per_unit = 10\nup = \"z\"\nskip_frames = 2\n[segments]\n";
  for (const auto s : kSegmentNames) text += std::string(s) + " = \"B_" + std::string(s) + "\"\n";
  text += "[joints]\n";
  for (const auto& j : kStandardJoints) {
    text += std::string(j.name) + " = \"J_" + std::string(j.name) + "\"\n";
  }
  return text;
}

TEST(BvhMappingLoader, ReadsAFullMapping) {
  const synth::BvhMapping m = ParseBvhMapping(FullMapping(), "rig.toml");
  EXPECT_EQ(m.name, "rig");
  EXPECT_DOUBLE_EQ(m.mm_per_unit, 10.0);
  EXPECT_EQ(m.up_axis, 'z');
  EXPECT_EQ(m.skip_frames, 2);
  EXPECT_EQ(m.segment_bone[2], "B_pelvis");
  EXPECT_EQ(m.joint_centre[13], "J_l_ankle");
}

TEST(BvhMappingLoader, BaseWithOverrides) {
  const synth::BvhMapping m = ParseBvhMapping(
      "name = \"mine\"\nbase = \"cmu-mb-2010\"\nmm_per_unit = 25.4\n[joints]\nroot = "
      "\"LowerBack\"\n",
      "mine.toml");
  EXPECT_EQ(m.name, "mine");
  EXPECT_DOUBLE_EQ(m.mm_per_unit, 25.4);
  EXPECT_EQ(m.up_axis, 'y');
  EXPECT_EQ(m.joint_centre[1], "LowerBack");
  EXPECT_EQ(m.joint_centre[0], "Neck1");
  EXPECT_EQ(m.segment_bone[1], "Spine1");
  EXPECT_EQ(m.skip_frames, -1);
}

void ExpectError(const std::string& text, const std::string& message) {
  try {
    ParseBvhMapping(text, "m.toml");
    ADD_FAILURE() << text;
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()), message);
  }
}

TEST(BvhMappingLoader, ErrorsNameTheKey) {
  ExpectError("name = \"x\"\nup = \"y\"\n", "m.toml: mm_per_unit: missing");
  ExpectError("name = \"x\"\nbase = \"vicon\"\n",
              "m.toml: base: unknown built-in mapping 'vicon' (expected one of cmu-mb-2010 "
              "cmu-mb-2008 cmu-max bandai-namco)");
  ExpectError("name = \"x\"\nbase = \"cmu-max\"\nup = \"w\"\n",
              "m.toml: up: must be \"x\", \"y\" or \"z\"");
  ExpectError("name = \"x\"\nbase = \"cmu-max\"\nmm_per_unit = -1\n",
              "m.toml: mm_per_unit: must be positive");
  ExpectError("name = \"x\"\nbase = \"cmu-max\"\n[segments]\nspine = \"Chest\"\n",
              "m.toml: segments.spine: unknown name (expected one of head chest pelvis "
              "r_upper_arm r_lower_arm r_hand l_upper_arm l_lower_arm l_hand r_upper_leg "
              "r_lower_leg r_foot l_upper_leg l_lower_leg l_foot)");
  ExpectError("name = \"x\"\nbase = \"cmu-max\"\n[joints]\nneck = 3\n",
              "m.toml: joints.neck: must be a string, not integer");
  ExpectError("name = \"x\"\nbase = \"cmu-max\"\ncolour = 1\n",
              "m.toml: colour: unknown key (expected name, base, mm_per_unit, up, skip_frames, "
              "segments, joints)");
  std::string partial = FullMapping();
  partial.erase(partial.find("l_foot = "), std::string("l_foot = \"B_l_foot\"\n").size());
  ExpectError(partial, "m.toml: segments.l_foot: missing");
  try {
    ParseBvhMapping("name = \n", "m.toml");
    ADD_FAILURE();
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("m.toml:1:8: ", 0), 0U) << e.what();
  }
  EXPECT_THROW(LoadBvhMapping("/nonexistent/m.toml"), ConfigError);
}

}  // namespace
}  // namespace skel::config
