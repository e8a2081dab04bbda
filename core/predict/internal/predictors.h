// The concrete predictors. Internal to core/predict: use MakePredictor().
#pragma once

#include <vector>

#include "core/predict/internal/marker_context.h"
#include "core/predict/marker_filter.h"
#include "core/predict/predictor.h"

namespace skel::predict::internal {

// DESIGN 3.1: one VTM UKF per marker, fed in order of preference by the measured position, a
// rigid transfer from 3+ measured neighbours, distance constraints to 1-2 measured neighbours,
// a single-camera ray, and (the whole segment hidden) a prior from the nearest tracked segment.
class UkfPredictor final : public MarkerPredictor {
 public:
  UkfPredictor(const MarkerSet& markers, const PredictorOptions& options);
  [[nodiscard]] const char* name() const override { return "ukf"; }
  void Step(const MarkerFrame& in, std::span<MarkerEstimate> out) override;
  void ResetMarker(int marker) override;
  [[nodiscard]] int marker_count() const override { return context_.size(); }

 private:
  MarkerEstimate StepMarker(int m);

  PredictorOptions options_;
  MarkerContext context_;
  std::vector<MarkerFilter> filters_;
};

// Hold the last known value.
class HoldPredictor final : public MarkerPredictor {
 public:
  HoldPredictor(const MarkerSet& markers, const PredictorOptions& options);
  [[nodiscard]] const char* name() const override { return "hold"; }
  void Step(const MarkerFrame& in, std::span<MarkerEstimate> out) override;
  void ResetMarker(int marker) override;
  [[nodiscard]] int marker_count() const override { return context_.size(); }

 private:
  PredictorOptions options_;
  MarkerContext context_;
  std::vector<MarkerEstimate> last_;
};

// A constant-velocity Kalman filter per marker and axis, on the marker's own measurements only.
class ConstantVelocityPredictor final : public MarkerPredictor {
 public:
  ConstantVelocityPredictor(const MarkerSet& markers, const PredictorOptions& options);
  [[nodiscard]] const char* name() const override { return "cv"; }
  void Step(const MarkerFrame& in, std::span<MarkerEstimate> out) override;
  void ResetMarker(int marker) override;
  [[nodiscard]] int marker_count() const override { return context_.size(); }

 private:
  struct Axis {
    double p = 0, v = 0;
    double ppp = 0, ppv = 0, pvv = 0;  // covariance [[pp, pv], [pv, vv]]
  };
  struct Track {
    bool initialized = false;
    Axis axis[3];
  };
  PredictorOptions options_;
  MarkerContext context_;
  std::vector<Track> tracks_;
};

// Rigid-body fill: Horn from 3+ measured markers of the segment, else the smallest rotation from
// 2, else the translation of 1; `skeleton` adds: a segment with fewer than 2 measured markers
// moves rigidly with the nearest segment of the tree that has 3+.
class RigidFillPredictor final : public MarkerPredictor {
 public:
  RigidFillPredictor(const MarkerSet& markers, const PredictorOptions& options, bool skeleton);
  [[nodiscard]] const char* name() const override { return skeleton_ ? "skeleton-rigid" : "rigid"; }
  void Step(const MarkerFrame& in, std::span<MarkerEstimate> out) override;
  void ResetMarker(int marker) override;
  [[nodiscard]] int marker_count() const override { return context_.size(); }

 private:
  PredictorOptions options_;
  MarkerContext context_;
  bool skeleton_;
  std::vector<MarkerEstimate> last_;
};

}  // namespace skel::predict::internal
