#include "core/io/recording_stats.h"

namespace skel::io {

RecordingStats ComputeStats(const PointRecording& recording) {
  RecordingStats stats;
  const int n = recording.point_count();
  stats.points.resize(static_cast<std::size_t>(n));
  stats.samples = static_cast<long long>(n) * recording.frame_count;
  std::vector<int> run(static_cast<std::size_t>(n), 0);
  for (int f = 0; f < recording.frame_count; ++f) {
    bool frame_has_gap = false;
    for (int p = 0; p < n; ++p) {
      PointGapStats& s = stats.points[static_cast<std::size_t>(p)];
      int& r = run[static_cast<std::size_t>(p)];
      if (!recording.missing(f, p)) {
        r = 0;
        continue;
      }
      frame_has_gap = true;
      ++s.missing_samples;
      if (r++ == 0) ++s.gaps;
      if (r > s.longest_gap) {
        s.longest_gap = r;
        s.longest_gap_start = f - r + 1;
      }
    }
    if (frame_has_gap) ++stats.frames_with_gaps;
  }
  for (int p = 0; p < n; ++p) {
    const PointGapStats& s = stats.points[static_cast<std::size_t>(p)];
    stats.missing_samples += s.missing_samples;
    if (s.missing_samples > 0) ++stats.points_with_gaps;
    if (s.longest_gap > stats.longest_gap) {
      stats.longest_gap = s.longest_gap;
      stats.longest_gap_point = p;
    }
  }
  return stats;
}

}  // namespace skel::io
