// The joints CSV: the true joint centres of `skel synth --truth-joints` and the solved ones of
// `skel solve --joints-out`. A header
//   frame,time_s,<joint>_x,<joint>_y,<joint>_z,<joint>_state,...
// for the joints in the order given, then one row per frame: the frame number, the time in
// seconds (6 decimals), and per joint its world position in mm (3 decimals) and its state as
// spelled by ToString(JointState) ("uninitialised", "estimated", "visible", "corrected").
// Coordinates are empty exactly when the state is uninitialised.
#pragma once

#include <cstdint>
#include <cstdio>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "core/frame.h"

namespace skel::io {

class JointCsvWriter {
 public:
  // Writes the header. `file` stays owned by the caller.
  JointCsvWriter(std::FILE* file, const std::vector<std::string>& joint_names);
  // One row; `joints` in the order of the names given to the constructor (extra entries are
  // ignored, missing ones written as uninitialised).
  void WriteRow(std::int64_t frame, double time_s, std::span<const JointEstimate> joints);

 private:
  std::FILE* file_;
  std::size_t count_;
};

struct JointTrack {
  std::vector<std::string> joints;
  std::vector<std::int64_t> frame;
  std::vector<double> time_s;
  std::vector<std::vector<JointEstimate>> rows;  // rows[i][joint]
};

// Reads a joints CSV. Throws std::runtime_error "PATH:LINE: problem" on malformed input: a
// header not of the form above, a row with the wrong number of columns, a bad number, an unknown
// state, or coordinates that are present for an uninitialised joint or absent for another.
// Accepts LF and CRLF line endings.
JointTrack ReadJointCsv(const std::string& path);
// The same for CSV text; `source` names it in messages.
JointTrack ParseJointCsv(std::string_view text, const std::string& source);

}  // namespace skel::io
