#include "core/predict/predictor_settings.h"

#include <charconv>
#include <cstdio>
#include <stdexcept>
#include <variant>

namespace skel::predict {
namespace {

struct Setting {
  const char* name;
  std::variant<double PredictorOptions::*, int PredictorOptions::*, double MarkerFilter::Options::*,
               bool MarkerFilter::Options::*>
      field;
};

const Setting kSettings[] = {
    {"rate_hz", &PredictorOptions::rate_hz},
    {"measurement_sigma_mm", &PredictorOptions::measurement_sigma_mm},
    {"max_abs_coordinate_mm", &PredictorOptions::max_abs_coordinate_mm},
    {"lost_after_s", &PredictorOptions::lost_after_s},
    {"rigid_sigma_floor_mm", &PredictorOptions::rigid_sigma_floor_mm},
    {"distance_sigma_floor_mm", &PredictorOptions::distance_sigma_floor_mm},
    {"min_distance_samples", &PredictorOptions::min_distance_samples},
    {"partial_rigid_sigma_mm", &PredictorOptions::partial_rigid_sigma_mm},
    {"shift_sigma_mm", &PredictorOptions::shift_sigma_mm},
    {"ray_sigma_mm", &PredictorOptions::ray_sigma_mm},
    {"skeleton_sigma_floor_mm", &PredictorOptions::skeleton_sigma_floor_mm},
    {"joint_anchor_sigma_mm", &PredictorOptions::joint_anchor_sigma_mm},
    {"anchor_prior_sigma_floor_mm", &PredictorOptions::anchor_prior_sigma_floor_mm},
    {"anchor_prior_sigma_growth_mm_per_s", &PredictorOptions::anchor_prior_sigma_growth_mm_per_s},
    {"skeleton_sigma_growth_mm_per_s", &PredictorOptions::skeleton_sigma_growth_mm_per_s},
    {"skeleton_prior_below_neighbours", &PredictorOptions::skeleton_prior_below_neighbours},
    {"filter.reinitialize_after_gated_s", &MarkerFilter::Options::reinitialize_after_gated_s},
    {"cv_acceleration_psd", &PredictorOptions::cv_acceleration_psd},
    {"filter.acceleration_psd", &MarkerFilter::Options::acceleration_psd},
    {"filter.turn_rate_psd", &MarkerFilter::Options::turn_rate_psd},
    {"filter.alpha", &MarkerFilter::Options::alpha},
    {"filter.beta", &MarkerFilter::Options::beta},
    {"filter.kappa", &MarkerFilter::Options::kappa},
    {"filter.initial_velocity_sigma", &MarkerFilter::Options::initial_velocity_sigma},
    {"filter.initial_turn_rate_sigma", &MarkerFilter::Options::initial_turn_rate_sigma},
    {"filter.gate", &MarkerFilter::Options::gate},
    {"filter.gate_probability", &MarkerFilter::Options::gate_probability},
    {"filter.max_turn_rate_sigma", &MarkerFilter::Options::max_turn_rate_sigma},
};

}  // namespace

void ApplySetting(PredictorOptions& options, std::string_view setting) {
  const std::size_t eq = setting.find('=');
  if (eq == std::string_view::npos) {
    throw std::invalid_argument("setting '" + std::string(setting) + "': expected NAME=VALUE");
  }
  const std::string_view name = setting.substr(0, eq);
  const std::string value(setting.substr(eq + 1));
  for (const Setting& s : kSettings) {
    if (name != s.name) continue;
    double number = 0.0;
    const auto [end, error] = std::from_chars(value.data(), value.data() + value.size(), number);
    const bool is_bool = std::holds_alternative<bool MarkerFilter::Options::*>(s.field);
    if (is_bool && (value == "true" || value == "false"))
      number = value == "true" ? 1.0 : 0.0;
    else if (error != std::errc() || end != value.data() + value.size()) {
      throw std::invalid_argument("setting " + std::string(name) + ": '" + value +
                                  "' is not a number");
    }
    std::visit(
        [&](auto field) {
          using Field = decltype(field);
          if constexpr (std::is_same_v<Field, double PredictorOptions::*>) {
            options.*field = number;
          } else if constexpr (std::is_same_v<Field, int PredictorOptions::*>) {
            options.*field = static_cast<int>(number);
          } else if constexpr (std::is_same_v<Field, double MarkerFilter::Options::*>) {
            options.filter.*field = number;
          } else {
            options.filter.*field = number != 0.0;
          }
        },
        s.field);
    return;
  }
  throw std::invalid_argument("setting '" + std::string(name) +
                              "' is unknown (skel solve --list-settings shows them)");
}

std::vector<std::string> ListSettings(const PredictorOptions& options) {
  std::vector<std::string> out;
  for (const Setting& s : kSettings) {
    char value[64];
    std::visit(
        [&](auto field) {
          using Field = decltype(field);
          if constexpr (std::is_same_v<Field, double PredictorOptions::*>) {
            std::snprintf(value, sizeof value, "%g", options.*field);
          } else if constexpr (std::is_same_v<Field, int PredictorOptions::*>) {
            std::snprintf(value, sizeof value, "%d", options.*field);
          } else if constexpr (std::is_same_v<Field, double MarkerFilter::Options::*>) {
            std::snprintf(value, sizeof value, "%g", options.filter.*field);
          } else {
            std::snprintf(value, sizeof value, "%s", options.filter.*field ? "true" : "false");
          }
        },
        s.field);
    out.push_back(std::string(s.name) + "=" + value);
  }
  return out;
}

}  // namespace skel::predict
