// Turns a frame of id-tagged markers (as a rig or a network client sends them: any order, some
// absent, possibly with unknown or repeated ids) into the solver's fixed-size MarkerFrame.
//
// Ids: a numeric marker of the set (a PhaseSpace LED) has its own id; a labelled marker has its
// index in the set. Unknown ids are dropped and counted; a repeated id keeps its first sample and
// counts the rest; markers that are absent are missing this frame; a frame with a different
// number of markers than the set is used as far as it goes and counted. NaN and absurd
// coordinates are the predictor's business (it treats them as missing and counts them).
//
// Real-time contract: the constructor allocates; Assemble() does not (once `out` is sized).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "core/frame.h"
#include "core/markerset/markerset.h"

namespace skel {

struct TaggedMarker {
  int id = -1;
  Eigen::Vector3d p_WM = Eigen::Vector3d::Zero();
  bool measured = false;  // PhaseSpace cond > 0
};

struct AssemblyCounters {
  std::int64_t frames = 0;
  std::int64_t unknown_ids = 0;
  std::int64_t duplicate_ids = 0;
  std::int64_t count_mismatches = 0;  // frames whose marker count differs from the set's
};

class FrameAssembler {
 public:
  explicit FrameAssembler(const MarkerSet& markers);

  // The marker index of an id, or -1.
  [[nodiscard]] int MarkerOf(int id) const {
    return id >= 0 && static_cast<std::size_t>(id) < index_of_id_.size()
               ? index_of_id_[static_cast<std::size_t>(id)]
               : -1;
  }
  // The id a marker is sent with.
  [[nodiscard]] int IdOf(int marker) const {
    return id_of_marker_[static_cast<std::size_t>(marker)];
  }

  void Assemble(std::int64_t frame, double time_s, std::span<const TaggedMarker> in,
                MarkerFrame& out);
  [[nodiscard]] const AssemblyCounters& counters() const { return counters_; }

 private:
  std::vector<int> index_of_id_;
  std::vector<int> id_of_marker_;
  std::vector<char> seen_;
  AssemblyCounters counters_;
};

}  // namespace skel
