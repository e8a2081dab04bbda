// The joints CSV: writer and reader round trip, and malformed files.
#include "core/io/joint_csv.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace skel::io {
namespace {

std::string WriteToString(const std::vector<std::string>& names,
                          const std::vector<std::vector<JointEstimate>>& rows) {
  std::FILE* f = std::tmpfile();
  JointCsvWriter writer(f, names);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    writer.WriteRow(static_cast<std::int64_t>(r + 1), r / 120.0, rows[r]);
  }
  std::rewind(f);
  std::string text;
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, f)) > 0;) text.append(buffer, n);
  std::fclose(f);
  return text;
}

TEST(JointCsv, WritesTheDocumentedFormat) {
  const std::string text = WriteToString(
      {"neck", "l_knee"}, {{{Eigen::Vector3d(1, -2.5, 1000.12345), JointState::kVisible},
                            {Eigen::Vector3d(9, 9, 9), JointState::kUninitialised}}});
  EXPECT_EQ(text,
            "frame,time_s,neck_x,neck_y,neck_z,neck_state,l_knee_x,l_knee_y,l_knee_z,l_knee_state\n"
            "1,0.000000,1.000,-2.500,1000.123,visible,,,,uninitialised\n");
}

TEST(JointCsv, RoundTrip) {
  const std::vector<std::string> names = {"neck", "root", "r_hip"};
  std::vector<std::vector<JointEstimate>> rows;
  for (int r = 0; r < 50; ++r) {
    std::vector<JointEstimate> row(3);
    for (int j = 0; j < 3; ++j) {
      row[static_cast<std::size_t>(j)].state = static_cast<JointState>((r + j) % 4);
      row[static_cast<std::size_t>(j)].p_WJ = Eigen::Vector3d(r * 1.25, -j * 3.5, 1234.567 + r);
    }
    rows.push_back(row);
  }
  const std::string text = WriteToString(names, rows);
  const auto path = std::filesystem::temp_directory_path() / "skel_joint_csv_test.csv";
  std::ofstream(path, std::ios::binary) << text;
  const JointTrack track = ReadJointCsv(path.string());
  std::filesystem::remove(path);
  EXPECT_EQ(track.joints, names);
  ASSERT_EQ(track.rows.size(), 50U);
  for (std::size_t r = 0; r < 50; ++r) {
    EXPECT_EQ(track.frame[r], static_cast<std::int64_t>(r + 1));
    EXPECT_NEAR(track.time_s[r], r / 120.0, 1e-6);
    for (std::size_t j = 0; j < 3; ++j) {
      EXPECT_EQ(track.rows[r][j].state, rows[r][j].state);
      if (rows[r][j].state != JointState::kUninitialised) {
        EXPECT_LT((track.rows[r][j].p_WJ - rows[r][j].p_WJ).norm(), 1e-9);
      }
    }
  }
  // CRLF line endings read the same.
  std::string crlf;
  for (char c : text) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  EXPECT_EQ(ParseJointCsv(crlf, "crlf.csv").rows.size(), 50U);
}

void ExpectError(const std::string& text, const std::string& message) {
  try {
    ParseJointCsv(text, "j.csv");
    ADD_FAILURE() << text;
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), message);
  }
}

TEST(JointCsv, MalformedFilesGiveLineErrors) {
  const std::string header = "frame,time_s,neck_x,neck_y,neck_z,neck_state\n";
  ExpectError("", "j.csv:1: empty file, expected the header frame,time_s,...");
  ExpectError("frame,time,neck_x,neck_y,neck_z,neck_state\n",
              "j.csv:1: header must be frame,time_s followed by "
              "<joint>_x,<joint>_y,<joint>_z,<joint>_state per joint");
  ExpectError("frame,time_s,neck_x,neck_y,neck_z\n",
              "j.csv:1: header must be frame,time_s followed by "
              "<joint>_x,<joint>_y,<joint>_z,<joint>_state per joint");
  ExpectError("frame,time_s,neck_x,neck_y,root_z,neck_state\n",
              "j.csv:1: header column 5 'root_z' should be neck_z");
  ExpectError("frame,time_s,neck,neck_y,neck_z,neck_state\n",
              "j.csv:1: header column 3 'neck' should be <joint>_x");
  ExpectError(header + "1,0.0,1,2,3,visible\n2,0.1,1,2,visible\n",
              "j.csv:3: 5 columns, expected 6");
  ExpectError(header + "1,0.0,1,2e,3,visible\n", "j.csv:2: bad number '2e' for neck_y");
  ExpectError(header + "x,0.0,1,2,3,visible\n", "j.csv:2: bad frame number 'x'");
  ExpectError(header + "1,zero,1,2,3,visible\n", "j.csv:2: bad number 'zero' for time_s");
  ExpectError(header + "1,0.0,1,2,3,seen\n",
              "j.csv:2: unknown state 'seen' for neck (expected uninitialised, estimated, visible "
              "or corrected)");
  ExpectError(header + "1,0.0,,,,visible\n", "j.csv:2: bad number '' for neck_x");
  ExpectError(header + "1,0.0,1,2,3,uninitialised\n",
              "j.csv:2: coordinates given for neck, which is uninitialised");
  EXPECT_THROW(ReadJointCsv("/nonexistent/j.csv"), std::runtime_error);
}

}  // namespace
}  // namespace skel::io
