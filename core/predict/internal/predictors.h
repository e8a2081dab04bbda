// The concrete predictors. Internal to core/predict: use MakePredictor().
#pragma once

#include <vector>

#include "core/predict/internal/marker_context.h"
#include "core/predict/marker_filter.h"
#include "core/predict/predictor.h"

namespace skel::predict::internal {

// What every predictor holds: its options and the shared per-frame context.
class ContextPredictor : public MarkerPredictor {
 public:
  ContextPredictor(const MarkerSet& markers, const PredictorOptions& options)
      : options_(options), context_(markers, options) {}
  [[nodiscard]] int marker_count() const override { return context_.size(); }
  void TakeMarkerStates(const MarkerPredictor& from, std::span<const int> old_of_new) override;

 protected:
  // The part of a state transfer below the context: each predictor's own per-marker state.
  virtual void TakeOwnStates(const ContextPredictor& from, std::span<const int> old_of_new) = 0;

  PredictorOptions options_;
  MarkerContext context_;
};

// DESIGN 3.1: one VTM UKF per marker, fed in order of preference by the measured position, a
// rigid transfer from 3+ measured neighbours, distance constraints to 1-3 measured neighbours
// with loose rigid priors, a single-camera ray, and (the whole segment hidden) a prior from the
// nearest tracked segment.
class UkfPredictor final : public ContextPredictor {
 public:
  UkfPredictor(const MarkerSet& markers, const PredictorOptions& options);
  [[nodiscard]] const char* name() const override { return "ukf"; }
  void Step(const MarkerFrame& in, std::span<MarkerEstimate> out) override;
  void ResetMarker(int marker) override;

 private:
  MarkerEstimate StepMarker(int m);
  void TakeOwnStates(const ContextPredictor& from, std::span<const int> old_of_new) override;

  std::vector<MarkerFilter> filters_;
};

// A constant-velocity Kalman filter per marker and axis, on the marker's own measurements only.
class ConstantVelocityPredictor final : public ContextPredictor {
 public:
  ConstantVelocityPredictor(const MarkerSet& markers, const PredictorOptions& options);
  [[nodiscard]] const char* name() const override { return "cv"; }
  void Step(const MarkerFrame& in, std::span<MarkerEstimate> out) override;
  void ResetMarker(int marker) override;

 private:
  struct Axis {
    double p = 0, v = 0;
    double ppp = 0, ppv = 0, pvv = 0;  // covariance [[pp, pv], [pv, vv]]
  };
  struct Track {
    bool initialized = false;
    Axis axis[3];
  };
  void TakeOwnStates(const ContextPredictor& from, std::span<const int> old_of_new) override;
  std::vector<Track> tracks_;
};

// Fills without a motion model. kHold: the last known value. kRigid: Horn from 3+ measured
// markers of the segment, else the smallest rotation from 2, else the translation of 1.
// kSkeletonRigid: as kRigid, but a segment with fewer than 2 measured markers moves rigidly with
// the nearest segment of the tree that has 3+.
class FillPredictor final : public ContextPredictor {
 public:
  enum class Mode { kHold, kRigid, kSkeletonRigid };
  FillPredictor(const MarkerSet& markers, const PredictorOptions& options, Mode mode);
  [[nodiscard]] const char* name() const override;
  void Step(const MarkerFrame& in, std::span<MarkerEstimate> out) override;
  void ResetMarker(int marker) override;

 private:
  bool Transfer(int m, Eigen::Vector3d* p, MarkerState* state) const;
  void TakeOwnStates(const ContextPredictor& from, std::span<const int> old_of_new) override;

  Mode mode_;
  std::vector<MarkerEstimate> last_;
};

}  // namespace skel::predict::internal
