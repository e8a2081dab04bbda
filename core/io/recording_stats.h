// Occlusion statistics of a recording: how many samples are missing, per point and in total,
// and how the missing samples group into gaps (runs of consecutive missing frames).
#pragma once

#include <vector>

#include "core/io/c3d.h"

namespace skel::io {

struct PointGapStats {
  int missing_samples = 0;
  int gaps = 0;                // runs of consecutive missing frames
  int longest_gap = 0;         // frames
  int longest_gap_start = -1;  // frame index (0-based) where the longest gap begins
};

struct RecordingStats {
  std::vector<PointGapStats> points;  // one per point, in the recording's order
  long long missing_samples = 0;
  long long samples = 0;
  int frames_with_gaps = 0;  // frames with at least one missing point
  int points_with_gaps = 0;  // points missing in at least one frame
  int longest_gap = 0;       // over all points, frames
  int longest_gap_point = -1;
};

RecordingStats ComputeStats(const PointRecording& recording);

}  // namespace skel::io
