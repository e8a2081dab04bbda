// The markers CSV of `skel solve` (and later `skel subscribe`): a header
// `frame,time_s,<label>_x,<label>_y,<label>_z,<label>_state,...`, then one row per frame, in mm,
// with empty coordinates only when nothing at all is known about a marker.
#pragma once

#include <cstdio>
#include <span>
#include <string>
#include <vector>

#include "core/frame.h"

namespace skel::io {

class MarkerCsvWriter {
 public:
  // `file` stays owned by the caller.
  MarkerCsvWriter(std::FILE* file, const std::vector<std::string>& labels);
  void WriteRow(std::int64_t frame, double time_s, std::span<const MarkerEstimate> markers);

 private:
  std::FILE* file_;
};

}  // namespace skel::io
