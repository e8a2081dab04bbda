// The segments CSV of `skel solve --segments-out`: a header
// `frame,time_s,<segment>_x,_y,_z,_qw,_qx,_qy,_qz,_state,_measured,_residual_mm,...`, then one row
// per frame. The pose is X_WS: the segment frame's origin (its markers' reference centroid, mm)
// and orientation (unit quaternion, w >= 0) in the world. A segment still waiting to initialise
// has empty pose cells.
#pragma once

#include <cstdio>
#include <span>
#include <string>
#include <vector>

#include "core/pose/segment_pose.h"

namespace skel::io {

class SegmentCsvWriter {
 public:
  // `file` stays owned by the caller.
  SegmentCsvWriter(std::FILE* file, const std::vector<std::string>& segment_names);
  void WriteRow(std::int64_t frame, double time_s, std::span<const pose::SegmentPose> segments);

 private:
  std::FILE* file_;
};

}  // namespace skel::io
