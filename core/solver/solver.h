// The per-frame solver: what the daemon runs on its real-time thread and `skel solve` runs over
// a file, frame by frame, with no look-ahead. For now it predicts missing markers (DESIGN 3.1);
// segment poses, joint centres and FABRIK join it in later stages.
//
// Real-time contract: the constructor allocates everything; Step() allocates nothing, takes no
// lock, never logs and never throws.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/frame.h"
#include "core/io/c3d.h"
#include "core/markerset/markerset.h"
#include "core/predict/predictor.h"

namespace skel {

struct SolverOptions {
  std::string predictor = "ukf";  // see predict::PredictorNames()
  predict::PredictorOptions prediction;
};

struct SolvedFrame {
  std::int64_t frame = 0;
  double time_s = 0.0;
  std::vector<MarkerEstimate> markers;  // the marker set's order
};

class Solver {
 public:
  // Throws std::invalid_argument on bad options.
  Solver(const MarkerSet& markers, const SolverOptions& options);

  const SolvedFrame& Step(const MarkerFrame& in);
  void Reset() { predictor_->Reset(); }

  [[nodiscard]] const MarkerSet& markers() const { return markers_; }
  [[nodiscard]] const predict::MarkerPredictor& predictor() const { return *predictor_; }
  [[nodiscard]] const SolvedFrame& last() const { return out_; }

 private:
  MarkerSet markers_;
  std::unique_ptr<predict::MarkerPredictor> predictor_;
  SolvedFrame out_;
};

// Fills `frame` (sized to the set's markers) with frame index f of a recording: each bound
// marker's point, measured unless missing; unbound markers are never measured.
void FillMarkerFrame(const io::PointRecording& recording, const MarkerBinding& binding, int f,
                     MarkerFrame& frame);

}  // namespace skel
