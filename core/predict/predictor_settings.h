// Predictor options by name, for `--set NAME=VALUE` on the command line and the daemon's
// configuration: e.g. "filter.acceleration_psd=3e7" or "partial_rigid_sigma_mm=20".
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/predict/predictor.h"

namespace skel::predict {

// Sets one option from "NAME=VALUE". Throws std::invalid_argument naming the setting and the
// problem (unknown name, not a number); the options' IsValid() checks the value's range.
void ApplySetting(PredictorOptions& options, std::string_view setting);

// Every settable name with its current value, "NAME=VALUE".
std::vector<std::string> ListSettings(const PredictorOptions& options);

}  // namespace skel::predict
