// Writer -> reader round trips with seeded random data, for float and integer data and every
// processor type.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/io/c3d.h"
#include "tests/core/io/c3d_test_util.h"

namespace skel::io {
namespace {

using testing::RandomRecording;

struct Case {
  C3dProcessor processor;
  bool float_data;
};

class RoundTrip : public ::testing::TestWithParam<Case> {};

TEST_P(RoundTrip, AgreesToStoragePrecision) {
  const Case c = GetParam();
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    const PointRecording in = RandomRecording(seed, 1 + static_cast<int>(seed * 7 % 60),
                                              static_cast<int>(seed * 13 % 200));
    C3dWriteOptions options;
    options.processor = c.processor;
    options.float_data = c.float_data;
    const C3dFile out = ParseC3d(EncodeC3d(in, options), "roundtrip");
    ASSERT_EQ(out.processor, c.processor);
    ASSERT_EQ(out.float_data, c.float_data);
    const PointRecording& r = out.points;
    ASSERT_EQ(r.labels, in.labels);
    ASSERT_EQ(r.frame_count, in.frame_count);
    ASSERT_EQ(r.first_frame, in.first_frame);
    ASSERT_DOUBLE_EQ(r.rate_hz, in.rate_hz);
    // Integer data: the writer picks scale = max|coordinate| / 32000 (at most 3000 / 32000 here),
    // so a coordinate is off by at most half a step. Float data is exact. |POINT:SCALE| is the
    // residual step in both cases.
    const double step = std::fabs(out.point_scale);
    if (!c.float_data) {
      ASSERT_GT(step, 0.0);
      ASSERT_LE(step, 3000.0 / 32000.0 + 1e-6);
    }
    const double tolerance = c.float_data ? 0.0 : 0.5 * step + 1e-3;
    const double residual_step = step;
    for (std::size_t i = 0; i < in.residual.size(); ++i) {
      const bool missing = in.residual[i] < 0.0F;
      ASSERT_EQ(r.residual[i] < 0.0F, missing) << "sample " << i << " seed " << seed;
      if (missing) continue;
      for (int a = 0; a < 3; ++a) {
        ASSERT_NEAR(r.xyz[i * 3 + a], in.xyz[i * 3 + a], tolerance) << "sample " << i;
      }
      // The residual byte holds round(r / step) up to 255.
      const double expected =
          std::min(std::round(in.residual[i] / residual_step), 255.0) * residual_step;
      ASSERT_NEAR(r.residual[i], expected, 1e-3 + 1e-6 * expected) << "sample " << i;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    AllProcessors, RoundTrip,
    ::testing::Values(Case{C3dProcessor::kIntel, true}, Case{C3dProcessor::kDec, true},
                      Case{C3dProcessor::kMips, true}, Case{C3dProcessor::kIntel, false},
                      Case{C3dProcessor::kDec, false}, Case{C3dProcessor::kMips, false}),
    [](const auto& p) {
      return std::string(ToString(p.param.processor)) + (p.param.float_data ? "Float" : "Integer");
    });

TEST(RoundTrip, MoreThan255LabelsUseLabels2) {
  const PointRecording in = RandomRecording(3, 600, 3);
  const C3dFile out = ParseC3d(EncodeC3d(in, {}), "many");
  EXPECT_EQ(out.points.labels, in.labels);
  ASSERT_NE(out.FindParameter("POINT", "LABELS2"), nullptr);
  ASSERT_NE(out.FindParameter("POINT", "LABELS3"), nullptr);
  EXPECT_EQ(out.FindParameter("POINT", "LABELS")->strings.size(), 255U);
}

TEST(RoundTrip, MetresAreReadBackAsMillimetres) {
  const PointRecording in = RandomRecording(4, 5, 50);
  C3dWriteOptions options;
  options.units = "m";
  const C3dFile out = ParseC3d(EncodeC3d(in, options), "metres");
  EXPECT_EQ(out.units, "m");
  for (std::size_t i = 0; i < in.xyz.size(); ++i) {
    ASSERT_NEAR(out.points.xyz[i], in.xyz[i], 1e-6 * 3000.0 + 1e-4);
  }
}

TEST(RoundTrip, FirstFrameAndLongTakesUseTheTrialGroup) {
  PointRecording in = RandomRecording(5, 1, 70000, 0.0);
  in.first_frame = 1368;
  const C3dFile out = ParseC3d(EncodeC3d(in, {}), "long");
  EXPECT_EQ(out.points.first_frame, 1368);
  EXPECT_EQ(out.points.frame_count, 70000);
  EXPECT_EQ(out.points.last_frame(), 1368 + 70000 - 1);
  EXPECT_EQ(out.points.xyz, in.xyz);
}

TEST(RoundTrip, WritesAndReadsAFile) {
  const PointRecording in = RandomRecording(6, 10, 30);
  const auto path = std::filesystem::temp_directory_path() / "skel_roundtrip_test.c3d";
  WriteC3d(path.string(), in);
  const C3dFile out = ReadC3d(path.string());
  EXPECT_EQ(out.path, path.string());
  EXPECT_EQ(out.points.labels, in.labels);
  EXPECT_EQ(out.points.xyz.size(), in.xyz.size());
  std::filesystem::remove(path);
}

TEST(RoundTrip, EmptyRecording) {
  PointRecording in;
  in.rate_hz = 100.0;
  in.Allocate(0);
  const C3dFile out = ParseC3d(EncodeC3d(in, {}), "empty");
  EXPECT_EQ(out.points.frame_count, 0);
  EXPECT_EQ(out.points.point_count(), 0);
}

TEST(Writer, RejectsWhatTheFormatCannotHold) {
  PointRecording in = RandomRecording(7, 2, 2);
  in.rate_hz = 0.0;
  EXPECT_THROW(EncodeC3d(in, {}), C3dError);
  in.rate_hz = 100.0;
  in.xyz.pop_back();
  EXPECT_THROW(EncodeC3d(in, {}), C3dError);
  in = RandomRecording(7, 2, 2);
  in.labels[0] = std::string(300, 'x');
  EXPECT_THROW(EncodeC3d(in, {}), C3dError);
  C3dWriteOptions feet;
  feet.units = "ft";
  EXPECT_THROW(EncodeC3d(RandomRecording(7, 2, 2), feet), C3dError);
}

TEST(Labels, SubjectPrefixes) {
  EXPECT_EQ(StripSubjectPrefix("Male:LFHD"), "LFHD");
  EXPECT_EQ(StripSubjectPrefix("LFHD"), "LFHD");
  EXPECT_EQ(StripSubjectPrefix(" a:b:C7 "), "C7");
  EXPECT_EQ(SubjectFreeLabels({"Skeleton_Hip1", "Skeleton_Hip2", ""}),
            (std::vector<std::string>{"Hip1", "Hip2", ""}));
  // A shared leading letter is not a prefix; only a shared "Name_" is.
  EXPECT_EQ(SubjectFreeLabels({"LL_IAS", "LR_IAS"}),
            (std::vector<std::string>{"LL_IAS", "LR_IAS"}));
  EXPECT_EQ(SubjectFreeLabels({"L_IAS", "L_IPS"}), (std::vector<std::string>{"L_IAS", "L_IPS"}));
  EXPECT_EQ(SubjectFreeLabels({"Bob_IAS", "Bob_IPS"}), (std::vector<std::string>{"IAS", "IPS"}));
  EXPECT_EQ(SubjectFreeLabels({"meinard:LFHD", "*0"}), (std::vector<std::string>{"LFHD", "*0"}));
}

}  // namespace
}  // namespace skel::io
