// The reader against the real recordings in ../shared/data/mocap, file by file, with the figures
// of that folder's SOURCES.md (obtained there with an independent reader). Skips with a message
// when the folder is absent.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>

#include "core/io/c3d.h"
#include "core/io/recording_stats.h"

namespace skel::io {
namespace {

const std::filesystem::path kMocap = std::filesystem::path(SKEL_SHARED_DATA_DIR) / "mocap";

struct Facts {
  const char* file;
  double rate;
  int first_frame;
  int frames;
  int points;
  const char* units;
  long long missing;
  int frames_with_gaps;
  int points_with_gaps;
  std::vector<std::string> first_labels;  // subject-free
};

void PrintTo(const Facts& f, std::ostream* os) { *os << f.file; }

class RealFile : public ::testing::TestWithParam<Facts> {};

TEST_P(RealFile, MatchesSources) {
  const Facts& f = GetParam();
  const auto path = kMocap / f.file;
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent (../shared not here)";
  const C3dFile file = ReadC3d(path.string());
  const PointRecording& rec = file.points;
  EXPECT_EQ(file.processor, C3dProcessor::kIntel);
  EXPECT_TRUE(file.float_data);
  EXPECT_DOUBLE_EQ(rec.rate_hz, f.rate);
  EXPECT_EQ(rec.first_frame, f.first_frame);
  EXPECT_EQ(rec.frame_count, f.frames);
  EXPECT_EQ(rec.point_count(), f.points);
  EXPECT_EQ(file.units, f.units);
  const RecordingStats stats = ComputeStats(rec);
  EXPECT_EQ(stats.missing_samples, f.missing);
  EXPECT_EQ(stats.frames_with_gaps, f.frames_with_gaps);
  EXPECT_EQ(stats.points_with_gaps, f.points_with_gaps);
  const auto labels = SubjectFreeLabels(rec.labels);
  for (std::size_t i = 0; i < f.first_labels.size(); ++i) EXPECT_EQ(labels[i], f.first_labels[i]);
}

INSTANTIATE_TEST_SUITE_P(
    SharedMocap, RealFile,
    ::testing::Values(
        Facts{
            "85_12.c3d", 120, 1, 4499, 41, "mm", 0, 0, 0, {"LFWT", "RFWT", "LBWT", "RBWT", "LTHI"}},
        Facts{"85_02.c3d", 120, 1, 810, 41, "mm", 0, 0, 0, {"LFWT", "RFWT", "LBWT", "RBWT"}},
        Facts{
            "HDM_mm_01-02_03_120.c3d", 120, 1, 3990, 44, "mm", 0, 0, 0, {"*0", "*1", "*2", "LFHD"}},
        Facts{
            "HDM_bd_05-01_01_120.c3d", 120, 1, 5920, 44, "mm", 0, 0, 0, {"*0", "*1", "*2", "LFHD"}},
        Facts{"03_rolling.c3d", 175, 1368, 2305, 68, "mm", 35965, 2305, 67, {"LRFHD", "LLFHD"}},
        Facts{"mocap36.c3d", 100, 1, 1380, 36, "mm", 8244, 229, 36, {"Hip2", "Hip1", "Hip4"}},
        Facts{"kinematics_tennis_serve.c3d",
              50,
              1,
              1092,
              39,
              "m",
              0,
              0,
              0,
              {"C7", "CLAV", "LANK", "LASI"}}),
    [](const auto& p) {
      std::string name = p.param.file;
      for (char& c : name) {
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      }
      return name;
    });

std::optional<C3dFile> Load(const char* name) {
  const auto path = kMocap / name;
  if (!std::filesystem::exists(path)) return std::nullopt;
  return ReadC3d(path.string());
}

// SOURCES.md: "LABEL missing/segments/longest" for every marker of 03_rolling.
constexpr const char* kRollingGaps =
    "LRFHD 281/3/135; LLFHD 409/4/214; LLBHD 186/2/126; LRBHD 429/5/215; LCLAV 1358/3/515; "
    "LSTRN 1484/4/578; LLAC 54/1/54; LLUA1 124/3/65; LLUA2 368/2/240; LCV7 287/3/130; "
    "LTV10 407/3/177; LL_IPS 428/3/181; LR_IPS 396/3/215; LRAC 132/3/94; LRUA1 360/5/134; "
    "LRUA2 324/4/157; LL_HLE 400/2/257; LR_HLE 343/2/221; LL_RSP 620/3/445; LL_USP 643/3/352; "
    "LL_HM1 782/4/541; LL_HL5 500/3/271; LR_RSP 436/4/326; LR_USP 294/4/165; LRF1 630/3/389; "
    "LRF2 312/2/196; LR_HM1 355/4/136; LR_HL5 244/5/118; LLF1 780/3/501; LLF2 746/2/388; "
    "LR_IAS 679/5/328; LL_IAS 1247/4/434; LL_FTC 259/2/148; LR_FTC 308/3/160; LL_TH1 355/2/183; "
    "LL_TH2 597/3/341; LL_TH3 771/2/400; LL_TH4 465/4/358; LL_FLE 83/2/63; LL_FME 710/5/338; "
    "LL_SK1 593/2/357; LL_SK2 943/3/500; LL_SK3 705/6/396; LL_SK4 630/3/334; LR_TH1 345/3/170; "
    "LR_TH2 803/3/554; LR_TH3 806/4/548; LR_TH4 321/4/183; LR_FLE 264/3/170; "
    "LR_FME 1895/1/1895; LR-SK1 358/3/207; LR_SK2 408/3/150; LR_SK3 384/4/153; "
    "LR_SK4 427/3/291; LR_FCC 0/0/0; LR_TAM 286/2/171; LR_FAL 415/3/190; LR_FM1 663/2/548; "
    "LR_FM2 226/3/181; LR_FM5 1892/1/1892; LL_FCC 200/6/88; LL_FAL 694/3/364; LL_TAM 144/4/58; "
    "LL_FM2 203/3/178; LL_FM1 180/2/167; LL_FM5 1522/2/1511; LR_HME 428/4/218; "
    "LL_HME 644/8/477";

TEST(RealFiles, RollingGapsPerMarker) {
  const auto file = Load("03_rolling.c3d");
  if (!file) GTEST_SKIP() << "03_rolling.c3d is absent (../shared not here)";
  const RecordingStats stats = ComputeStats(file->points);
  const auto labels = SubjectFreeLabels(file->points.labels);
  std::stringstream list(kRollingGaps);
  std::string entry;
  int checked = 0;
  while (std::getline(list, entry, ';')) {
    std::stringstream e(entry);
    std::string label;
    int missing = 0, gaps = 0, longest = 0;
    char slash = 0;
    e >> label >> missing >> slash >> gaps >> slash >> longest;
    const auto it = std::find(labels.begin(), labels.end(), label);
    ASSERT_NE(it, labels.end()) << label;
    const auto& s = stats.points[static_cast<std::size_t>(it - labels.begin())];
    EXPECT_EQ(s.missing_samples, missing) << label;
    EXPECT_EQ(s.gaps, gaps) << label;
    EXPECT_EQ(s.longest_gap, longest) << label;
    ++checked;
  }
  EXPECT_EQ(checked, 68);
  EXPECT_EQ(stats.longest_gap, 1895);
  // Raw measured residuals survive: SOURCES counts 120,360 samples with residual > 0.
  long long positive = 0;
  for (float r : file->points.residual) positive += r > 0.0F;
  EXPECT_EQ(positive, 120360);
}

TEST(RealFiles, Mocap36MissingDescriptionLengthAndTrailingGap) {
  const auto file = Load("mocap36.c3d");
  if (!file) GTEST_SKIP() << "mocap36.c3d is absent (../shared not here)";
  // The POINT:LABELS entry lacks its description-length byte; the chain must still be intact,
  // so every later parameter is found.
  EXPECT_NE(file->FindParameter("POINT", "LABELS"), nullptr);
  EXPECT_NE(file->FindParameter("POINT", "UNITS"), nullptr);
  const auto& rec = file->points;
  ASSERT_EQ(rec.frame_count, 1380);
  for (int p = 0; p < rec.point_count(); ++p) {
    for (int f = 0; f < 1151; ++f) ASSERT_FALSE(rec.missing(f, p)) << f << " " << p;
    for (int f = 1151; f < 1380; ++f) ASSERT_TRUE(rec.missing(f, p)) << f << " " << p;
  }
}

TEST(RealFiles, HdmDuplicatesAreExactCopies) {
  const auto file = Load("HDM_mm_01-02_03_120.c3d");
  if (!file) GTEST_SKIP() << "HDM_mm_01-02_03_120.c3d is absent (../shared not here)";
  const auto labels = SubjectFreeLabels(file->points.labels);
  // SOURCES: *0 *1 *2 duplicate LFHD, CLAV, LFWT (0.0 mm apart).
  const std::pair<int, const char*> dup[] = {{0, "LFHD"}, {1, "CLAV"}, {2, "LFWT"}};
  for (const auto& [index, label] : dup) {
    const int original =
        static_cast<int>(std::find(labels.begin(), labels.end(), label) - labels.begin());
    for (int f = 0; f < file->points.frame_count; f += 97) {
      for (int a = 0; a < 3; ++a) {
        ASSERT_EQ(file->points.position(f, index)[a], file->points.position(f, original)[a]);
      }
    }
  }
}

TEST(RealFiles, TennisMetresBecomeMillimetresAndHeadIsRigid) {
  const auto file = Load("kinematics_tennis_serve.c3d");
  if (!file) GTEST_SKIP() << "kinematics_tennis_serve.c3d is absent (../shared not here)";
  const auto& rec = file->points;
  const auto labels = SubjectFreeLabels(rec.labels);
  auto index = [&](const char* l) {
    return static_cast<int>(std::find(labels.begin(), labels.end(), l) - labels.begin());
  };
  const int lfhd = index("LFHD");
  const int rfhd = index("RFHD");
  double min_d = 1e9, max_d = 0;
  for (int f = 0; f < rec.frame_count; ++f) {
    const float* a = rec.position(f, lfhd);
    const float* b = rec.position(f, rfhd);
    const double d = std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
    min_d = std::min(min_d, d);
    max_d = std::max(max_d, d);
  }
  // A head is some 100-200 mm across in millimetres (0.1-0.2 if the metres were not converted),
  // and the two front-head markers stay within a few mm of each other's distance.
  EXPECT_GT(min_d, 50.0);
  EXPECT_LT(max_d, 300.0);
  EXPECT_LT(max_d - min_d, 10.0);
}

}  // namespace
}  // namespace skel::io
