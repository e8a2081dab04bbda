#include "core/markerset/markerset.h"

#include <gtest/gtest.h>

namespace skel {
namespace {

MarkerSetSpec TwoSegmentSpec() {
  MarkerSetSpec spec;
  spec.name = "arm";
  spec.segments = {{"r_upper_arm", {{{}, "RSHO"}, {{}, "RUPA"}, {{}, "RELB"}}},
                   {"r_lower_arm", {{{}, "RELB"}, {{}, "RFRM"}, {{}, "RWRA"}}}};
  spec.joints = {{"r_elbow", "r_upper_arm", "r_lower_arm"}};
  return spec;
}

std::string BuildError(const MarkerSetSpec& spec) {
  try {
    MarkerSet::Build(spec);
  } catch (const MarkerSetError& e) {
    return e.what();
  }
  return "";
}

TEST(MarkerSet, BuildsSharedMarkersOnce) {
  const MarkerSet set = MarkerSet::Build(TwoSegmentSpec());
  ASSERT_EQ(set.markers().size(), 5U);  // RELB is shared
  EXPECT_EQ(set.segments()[1].markers[0], 2);
  EXPECT_EQ(set.marker_segments()[2], (std::vector<int>{0, 1}));
  EXPECT_EQ(set.RootSegment(), 0);
  EXPECT_EQ(set.FindJoint("r_elbow"), 0);
  EXPECT_FALSE(set.FindSegment("head"));
}

TEST(MarkerSet, ErrorsNameTheKeyAndTheProblem) {
  auto spec = TwoSegmentSpec();
  spec.segments[1].name = "r_forearm";
  EXPECT_EQ(BuildError(spec).rfind("segments[1].name: unknown segment 'r_forearm'", 0), 0U)
      << BuildError(spec);

  spec = TwoSegmentSpec();
  spec.segments[1].markers[2] = {{}, "RSHO"};  // RSHO on upper and lower arm: allowed (adjacent)
  EXPECT_EQ(BuildError(spec), "");
  spec.segments[1].markers[1] = {{}, "Subject:rupa"};  // same marker as RUPA, case/prefix aside
  spec.segments[1].markers[2] = {{}, "RFRM"};
  EXPECT_EQ(BuildError(spec), "");

  spec = TwoSegmentSpec();
  spec.segments[0].markers.push_back({{}, "RSHO"});
  EXPECT_NE(BuildError(spec).find("segments[0].markers[3]: marker RSHO is listed twice"),
            std::string::npos);

  spec = TwoSegmentSpec();
  spec.joints[0].parent = "r_lower_arm";
  spec.joints[0].child = "r_upper_arm";
  EXPECT_NE(BuildError(spec).find("joints[0]: joint 'r_elbow' must connect parent 'r_upper_arm'"),
            std::string::npos)
      << BuildError(spec);

  spec = TwoSegmentSpec();
  spec.joints[0].name = "elbow";
  EXPECT_NE(BuildError(spec).find("joints[0].name: unknown joint 'elbow'"), std::string::npos);

  spec = TwoSegmentSpec();
  spec.joints.clear();  // RELB shared by two segments that no joint connects
  EXPECT_NE(BuildError(spec).find("which no joint connects"), std::string::npos);

  spec = TwoSegmentSpec();
  spec.segments[0].markers.clear();
  EXPECT_NE(BuildError(spec).find("segments[0].markers: segment 'r_upper_arm' has no markers"),
            std::string::npos);

  spec = TwoSegmentSpec();
  spec.segments.push_back({"r_hand", {{{}, "RELB"}}});
  spec.joints.push_back({"r_wrist", "r_lower_arm", "r_hand"});
  EXPECT_NE(BuildError(spec).find("on more than two segments"), std::string::npos);

  spec = TwoSegmentSpec();
  spec.joints.push_back({"r_wrist", "r_lower_arm", "r_hand"});
  EXPECT_NE(BuildError(spec).find("joints[1].child: segment 'r_hand' is not defined"),
            std::string::npos);

  spec = TwoSegmentSpec();
  spec.segments[0].markers[0] = {-3, ""};
  EXPECT_NE(BuildError(spec).find("negative"), std::string::npos);

  spec = TwoSegmentSpec();
  spec.name.clear();
  EXPECT_EQ(BuildError(spec), "name: missing or empty");
}

TEST(MarkerSet, BindsLabelsWithOrWithoutSubjectAndIdsByLabelOrIndex) {
  const MarkerSet set = MarkerSet::Build(TwoSegmentSpec());
  const MarkerBinding b =
      BindMarkers(set, {"Male:RWRA", "Male:RELB", "Male:rsho", "Male:RUPA", "X"});
  EXPECT_EQ(b.point_of_marker, (std::vector<int>{2, 3, 1, -1, 0}));
  EXPECT_EQ(b.unbound, (std::vector<int>{3}));

  MarkerSetSpec ids;
  ids.name = "ids";
  ids.segments = {{"head", {{7, ""}, {1, ""}, {2, ""}}}};
  const MarkerSet numeric = MarkerSet::Build(ids);
  // "7" binds to the point labelled 7; 1 and 2 have no such label and bind by index.
  const MarkerBinding nb = BindMarkers(numeric, {"a", "b", "c", "S:7"});
  EXPECT_EQ(nb.point_of_marker, (std::vector<int>{3, 1, 2}));
  const MarkerBinding short_file = BindMarkers(numeric, {"a", "b"});
  EXPECT_EQ(short_file.point_of_marker, (std::vector<int>{-1, 1, -1}));
}

}  // namespace
}  // namespace skel
