#include "core/io/segment_csv.h"

#include <Eigen/Geometry>

namespace skel::io {

SegmentCsvWriter::SegmentCsvWriter(std::FILE* file, const std::vector<std::string>& segment_names)
    : file_(file) {
  std::fputs("frame,time_s", file_);
  for (const auto& n : segment_names) {
    for (const char* field :
         {"x", "y", "z", "qw", "qx", "qy", "qz", "state", "measured", "residual_mm"}) {
      std::fprintf(file_, ",%s_%s", n.c_str(), field);
    }
  }
  std::fputc('\n', file_);
}

void SegmentCsvWriter::WriteRow(std::int64_t frame, double time_s,
                                std::span<const pose::SegmentPose> segments) {
  std::fprintf(file_, "%lld,%.6f", static_cast<long long>(frame), time_s);
  for (const pose::SegmentPose& s : segments) {
    if (s.state == pose::SegmentState::kWaiting) {
      std::fprintf(file_, ",,,,,,,,%s,%d,", pose::ToString(s.state), s.measured);
      continue;
    }
    Eigen::Quaterniond q(s.R_WS);
    q.normalize();
    if (q.w() < 0.0) q.coeffs() = -q.coeffs();
    std::fprintf(file_, ",%.3f,%.3f,%.3f,%.6f,%.6f,%.6f,%.6f,%s,%d,%.3f", s.p_WS.x(), s.p_WS.y(),
                 s.p_WS.z(), q.w(), q.x(), q.y(), q.z(), pose::ToString(s.state), s.measured,
                 s.residual_mm);
  }
  std::fputc('\n', file_);
}

}  // namespace skel::io
