// The command-line flags that tune the marker predictor, shared by solve and eval.
#pragma once

#include <CLI/CLI.hpp>
#include <cstdio>
#include <string>
#include <vector>

#include "core/predict/predictor_settings.h"

namespace skel::tools {

// --set NAME=VALUE (repeatable) into `settings`, and --list-settings.
inline void AddPredictorSettingFlags(CLI::App* cmd, std::vector<std::string>* settings) {
  cmd->add_option("--set", *settings,
                  "Predictor option NAME=VALUE (repeatable), e.g. filter.acceleration_psd=3e7; "
                  "--list-settings shows them");
  cmd->add_flag_callback(
      "--list-settings",
      [] {
        for (const auto& s : predict::ListSettings({})) std::printf("%s\n", s.c_str());
        throw CLI::Success();
      },
      "List the predictor options and their defaults, then exit");
}

inline void ApplyPredictorSettings(const std::vector<std::string>& settings,
                                   predict::PredictorOptions& options) {
  for (const auto& s : settings) predict::ApplySetting(options, s);
}

}  // namespace skel::tools
