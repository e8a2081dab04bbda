#include "core/io/marker_csv.h"

namespace skel::io {

MarkerCsvWriter::MarkerCsvWriter(std::FILE* file, const std::vector<std::string>& labels)
    : file_(file) {
  std::fputs("frame,time_s", file_);
  for (const auto& l : labels) {
    std::fprintf(file_, ",%s_x,%s_y,%s_z,%s_state", l.c_str(), l.c_str(), l.c_str(), l.c_str());
  }
  std::fputc('\n', file_);
}

void MarkerCsvWriter::WriteRow(std::int64_t frame, double time_s,
                               std::span<const MarkerEstimate> markers) {
  std::fprintf(file_, "%lld,%.6f", static_cast<long long>(frame), time_s);
  for (const MarkerEstimate& e : markers) {
    if (e.state == MarkerState::kUnknown) {
      std::fprintf(file_, ",,,,%s", ToString(e.state));
    } else {
      std::fprintf(file_, ",%.3f,%.3f,%.3f,%s", e.p_WM.x(), e.p_WM.y(), e.p_WM.z(),
                   ToString(e.state));
    }
  }
  std::fputc('\n', file_);
}

}  // namespace skel::io
