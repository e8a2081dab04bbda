#include "core/frame_assembler.h"

#include <algorithm>

namespace skel {

FrameAssembler::FrameAssembler(const MarkerSet& markers) {
  const auto& keys = markers.markers();
  int max_id = static_cast<int>(keys.size()) - 1;
  for (std::size_t m = 0; m < keys.size(); ++m) {
    id_of_marker_.push_back(keys[m].id ? *keys[m].id : static_cast<int>(m));
    max_id = std::max(max_id, id_of_marker_.back());
  }
  index_of_id_.assign(static_cast<std::size_t>(max_id + 1), -1);
  for (std::size_t m = 0; m < keys.size(); ++m) {
    index_of_id_[static_cast<std::size_t>(id_of_marker_[m])] = static_cast<int>(m);
  }
  seen_.assign(keys.size(), 0);
}

void FrameAssembler::Assemble(std::int64_t frame, double time_s, std::span<const TaggedMarker> in,
                              MarkerFrame& out) {
  ++counters_.frames;
  out.frame = frame;
  out.time_s = time_s;
  out.markers.resize(seen_.size());
  std::fill(seen_.begin(), seen_.end(), 0);
  for (MarkerInput& m : out.markers) {
    m.measured = false;
    m.has_ray = false;
  }
  if (in.size() != seen_.size()) ++counters_.count_mismatches;
  for (const TaggedMarker& t : in) {
    const int m = MarkerOf(t.id);
    if (m < 0) {
      ++counters_.unknown_ids;
      continue;
    }
    if (seen_[static_cast<std::size_t>(m)] != 0) {
      ++counters_.duplicate_ids;
      continue;
    }
    seen_[static_cast<std::size_t>(m)] = 1;
    MarkerInput& dst = out.markers[static_cast<std::size_t>(m)];
    dst.p_WM = t.p_WM;
    dst.measured = t.measured;
  }
}

}  // namespace skel
