// The marker-set loader: the shipped files, and one-line errors naming file, key and problem.
#include "daemon/config/markerset_loader.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>

namespace skel::config {
namespace {

const std::string kDir = std::string(SKEL_CONFIG_DIR) + "/markersets/";

std::string Error(const std::string& toml) {
  try {
    ParseMarkerSet(toml, "test.toml");
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("test.toml:", 0), 0U) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    return what;
  }
  return "";
}

void ExpectStandardSkeleton(const MarkerSet& set) {
  ASSERT_EQ(set.segments().size(), kSegmentNames.size());
  for (std::size_t s = 0; s < kSegmentNames.size(); ++s) {
    EXPECT_TRUE(set.FindSegment(kSegmentNames[s])) << kSegmentNames[s];
  }
  ASSERT_EQ(set.joints().size(), kStandardJoints.size());
  for (std::size_t j = 0; j < kStandardJoints.size(); ++j) {
    const Joint& joint = set.joints()[j];
    EXPECT_EQ(joint.name, kStandardJoints[j].name);  // in the report's order J1..J14
    EXPECT_EQ(set.segments()[static_cast<std::size_t>(joint.parent)].name,
              kStandardJoints[j].parent);
    EXPECT_EQ(set.segments()[static_cast<std::size_t>(joint.child)].name, kStandardJoints[j].child);
  }
  EXPECT_EQ(set.segments()[static_cast<std::size_t>(*set.RootSegment())].name, "pelvis");
}

TEST(ShippedMarkerSets, PhaseSpace47IsTheReportsSuit) {
  const MarkerSet set = LoadMarkerSet(kDir + "phasespace-47.toml");
  EXPECT_EQ(set.name(), "phasespace-47");
  ExpectStandardSkeleton(set);
  ASSERT_EQ(set.markers().size(), 47U);
  // DESIGN section 4's table.
  const std::vector<std::pair<const char*, std::vector<int>>> table = {
      {"head", {0, 1, 2, 3}},        {"chest", {4, 5, 6, 7}},       {"pelvis", {8, 9, 46}},
      {"r_upper_arm", {10, 11, 12}}, {"r_lower_arm", {13, 14, 15}}, {"r_hand", {16, 17, 18}},
      {"l_upper_arm", {19, 20, 21}}, {"l_lower_arm", {22, 23, 24}}, {"l_hand", {25, 26, 27}},
      {"r_upper_leg", {28, 29, 30}}, {"r_lower_leg", {31, 32, 33}}, {"r_foot", {34, 35, 36}},
      {"l_upper_leg", {37, 38, 39}}, {"l_lower_leg", {40, 41, 42}}, {"l_foot", {43, 44, 45}}};
  for (const auto& [segment, ids] : table) {
    const Segment& seg = set.segments()[static_cast<std::size_t>(*set.FindSegment(segment))];
    std::vector<int> got;
    for (int m : seg.markers) got.push_back(*set.markers()[static_cast<std::size_t>(m)].id);
    EXPECT_EQ(got, ids) << segment;
  }
}

TEST(ShippedMarkerSets, Cmu41BindsEveryMarkerOfTheRealRecordings) {
  const MarkerSet set = LoadMarkerSet(kDir + "cmu-41.toml");
  EXPECT_EQ(set.name(), "cmu-41");
  ExpectStandardSkeleton(set);
  EXPECT_EQ(set.markers().size(), 41U);
  EXPECT_EQ(
      set.segments()[static_cast<std::size_t>(*set.FindSegment("r_upper_leg"))].markers.size(), 2U);
  // Label orders of 85_12 and of HDM05 (with the three unlabelled duplicates first), from
  // ../shared/data/mocap/SOURCES.md.
  const std::string cmu =
      "LFWT RFWT LBWT RBWT LTHI LKNE LSHN LANK LHEE LMT5 LTOE RTHI RKNE RSHN RANK RHEE RMT5 RTOE "
      "CLAV STRN C7 T10 RBAC LFHD RFHD LBHD RBHD LSHO LUPA LELB LFRM LWRA LWRB LFIN RSHO RUPA "
      "RELB RFRM RWRA RWRB RFIN";
  const std::string hdm =
      "*0 *1 *2 LFHD RFHD LBHD RBHD C7 T10 CLAV STRN RBAC LSHO LUPA LELB LFRM LWRA LWRB LFIN RSHO "
      "RUPA RELB RFRM RWRA RWRB RFIN LFWT RFWT LBWT RBWT LTHI LKNE LSHN LANK LHEE LTOE LMT5 RTHI "
      "RKNE RSHN RANK RHEE RTOE RMT5";
  for (const auto& [subject, order] : {std::pair{"Male:", cmu}, std::pair{"meinard:", hdm}}) {
    std::vector<std::string> labels;
    std::stringstream in(order);
    for (std::string l; in >> l;) labels.push_back(l[0] == '*' ? l : subject + l);
    const MarkerBinding b = BindMarkers(set, labels);
    EXPECT_TRUE(b.unbound.empty()) << subject;
    for (std::size_t m = 0; m < set.markers().size(); ++m) {
      EXPECT_EQ(labels[static_cast<std::size_t>(b.point_of_marker[m])],
                subject + set.markers()[m].label);
    }
  }
}

TEST(MarkerSetLoader, SyntaxErrorsGiveLineAndColumn) {
  const std::string e = Error("name = \"x\"\nsegments = [\n");
  // toml++ reports where the open array began to fail: line 2, and a column.
  EXPECT_EQ(e.rfind("test.toml:2:", 0), 0U) << e;
  EXPECT_NE(e.find("end-of-file"), std::string::npos) << e;
}

TEST(MarkerSetLoader, StructuralErrorsNameTheKey) {
  const std::string seg = "[[segments]]\nname = \"head\"\nmarkers = [1, 2, 3]\n";
  EXPECT_EQ(Error("name = \"x\"\n" + seg), "");
  EXPECT_EQ(Error(seg), "test.toml: name: missing");
  EXPECT_EQ(Error("name = 3\n" + seg), "test.toml: name: must be a string, not integer");
  EXPECT_EQ(
      Error("name = \"x\"\nsegment = 1\n" + seg),
      "test.toml: segment: unknown key (expected name, version, description, segments, joints)");
  EXPECT_EQ(Error("name = \"x\"\n"), "test.toml: segments: missing");
  EXPECT_EQ(Error("name = \"x\"\n[[segments]]\nname = \"head\"\nmarkers = [1, 2.5]\n"),
            "test.toml: segments[0].markers[1]: a marker is a label (string) or an id (integer), "
            "not floating-point");
  EXPECT_EQ(Error("name = \"x\"\n[[segments]]\nname = \"head\"\nmarkers = [-1]\n"),
            "test.toml: segments[0].markers[0]: marker id -1 is out of range 0..1000000");
  EXPECT_EQ(Error("name = \"x\"\n[[segments]]\nname = \"head\"\nmarker = [1]\n"),
            "test.toml: segments[0].marker: unknown key (expected name, markers)");
  EXPECT_NE(Error("name = \"x\"\n[[segments]]\nname = \"neck\"\nmarkers = [1]\n")
                .find("test.toml: segments[0].name: unknown segment 'neck'"),
            std::string::npos);
  EXPECT_EQ(Error("name = \"x\"\n" + seg + "[[joints]]\nname = \"neck\"\nparent = \"chest\"\n"),
            "test.toml: joints[0].child: missing");
  EXPECT_EQ(Error("name = \"x\"\n" + seg +
                  "[[joints]]\nname = \"neck\"\nparent = \"chest\"\nchild = \"head\"\n"),
            "test.toml: joints[0].parent: segment 'chest' is not defined");
  EXPECT_EQ(Error("name = \"x\"\nversion = \"2\"\n" + seg),
            "test.toml: version: must be an integer, not string");
}

TEST(MarkerSetLoader, MissingFile) {
  try {
    LoadMarkerSet("/nonexistent.toml");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(), "/nonexistent.toml: cannot open the marker-set file");
  }
}

}  // namespace
}  // namespace skel::config
