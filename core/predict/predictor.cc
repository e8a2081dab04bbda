#include "core/predict/predictor.h"

#include <array>
#include <cmath>
#include <stdexcept>

#include "core/predict/internal/predictors.h"

namespace skel::predict {
namespace {

constexpr std::array<std::string_view, 5> kNames = {"ukf", "hold", "cv", "rigid", "skeleton-rigid"};

bool Check(bool ok, std::string* why, const std::string& what) {
  if (!ok && why != nullptr) *why = what;
  return ok;
}

std::string Field(const char* name, double value, const char* rule) {
  return std::string(name) + " = " + std::to_string(value) + ": " + rule;
}

}  // namespace

bool PredictorOptions::IsValid(std::string* why) const {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  return Check(positive(rate_hz), why, Field("rate_hz", rate_hz, "must be > 0")) &&
         Check(positive(measurement_sigma_mm), why,
               Field("measurement_sigma_mm", measurement_sigma_mm, "must be > 0")) &&
         Check(positive(max_abs_coordinate_mm), why,
               Field("max_abs_coordinate_mm", max_abs_coordinate_mm, "must be > 0")) &&
         Check(positive(lost_after_s), why, Field("lost_after_s", lost_after_s, "must be > 0")) &&
         Check(positive(rigid_sigma_floor_mm), why,
               Field("rigid_sigma_floor_mm", rigid_sigma_floor_mm, "must be > 0")) &&
         Check(positive(distance_sigma_floor_mm), why,
               Field("distance_sigma_floor_mm", distance_sigma_floor_mm, "must be > 0")) &&
         Check(min_distance_samples >= 2, why,
               Field("min_distance_samples", min_distance_samples, "must be >= 2")) &&
         Check(positive(partial_rigid_sigma_mm), why,
               Field("partial_rigid_sigma_mm", partial_rigid_sigma_mm, "must be > 0")) &&
         Check(positive(shift_sigma_mm), why,
               Field("shift_sigma_mm", shift_sigma_mm, "must be > 0")) &&
         Check(positive(ray_sigma_mm), why, Field("ray_sigma_mm", ray_sigma_mm, "must be > 0")) &&
         Check(positive(joint_anchor_sigma_mm), why,
               Field("joint_anchor_sigma_mm", joint_anchor_sigma_mm, "must be > 0")) &&
         Check(positive(anchor_prior_sigma_floor_mm), why,
               Field("anchor_prior_sigma_floor_mm", anchor_prior_sigma_floor_mm, "must be > 0")) &&
         Check(std::isfinite(anchor_prior_sigma_growth_mm_per_s) &&
                   anchor_prior_sigma_growth_mm_per_s >= 0,
               why,
               Field("anchor_prior_sigma_growth_mm_per_s", anchor_prior_sigma_growth_mm_per_s,
                     "must be >= 0")) &&
         Check(positive(skeleton_sigma_floor_mm), why,
               Field("skeleton_sigma_floor_mm", skeleton_sigma_floor_mm, "must be > 0")) &&
         Check(std::isfinite(skeleton_sigma_growth_mm_per_s) && skeleton_sigma_growth_mm_per_s >= 0,
               why,
               Field("skeleton_sigma_growth_mm_per_s", skeleton_sigma_growth_mm_per_s,
                     "must be >= 0")) &&
         Check(positive(cv_acceleration_psd), why,
               Field("cv_acceleration_psd", cv_acceleration_psd, "must be > 0")) &&
         filter.IsValid(why);
}

void internal::ContextPredictor::TakeMarkerStates(const MarkerPredictor& from,
                                                  std::span<const int> old_of_new) {
  const auto* other = dynamic_cast<const ContextPredictor*>(&from);
  if (other == nullptr || std::string_view(other->name()) != name()) return;
  context_.TakeFrom(other->context_, old_of_new);
  TakeOwnStates(*other, old_of_new);
  counters_ = other->counters_;
}

void MarkerPredictor::Reset() {
  for (int m = 0; m < marker_count(); ++m) ResetMarker(m);
}

std::span<const std::string_view> PredictorNames() { return kNames; }

std::unique_ptr<MarkerPredictor> MakePredictor(std::string_view name, const MarkerSet& markers,
                                               const PredictorOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument("predictor options: " + why);
  if (name == "ukf") return std::make_unique<internal::UkfPredictor>(markers, options);
  using Fill = internal::FillPredictor;
  if (name == "hold") return std::make_unique<Fill>(markers, options, Fill::Mode::kHold);
  if (name == "cv") return std::make_unique<internal::ConstantVelocityPredictor>(markers, options);
  if (name == "rigid") return std::make_unique<Fill>(markers, options, Fill::Mode::kRigid);
  if (name == "skeleton-rigid") {
    return std::make_unique<Fill>(markers, options, Fill::Mode::kSkeletonRigid);
  }
  std::string list;
  for (auto n : kNames) list += (list.empty() ? "" : ", ") + std::string(n);
  throw std::invalid_argument("unknown predictor '" + std::string(name) + "' (expected " + list +
                              ")");
}

}  // namespace skel::predict
