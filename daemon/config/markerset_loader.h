// Reads marker-set files (config/markersets/*.toml) into core's MarkerSet.
//
// File format:
//   name = "cmu-41"              # required
//   version = 1                  # optional, >= 1
//   description = "..."          # optional
//   [[segments]]                 # one table per segment, in any order
//   name = "head"                # a segment name of DESIGN section 4
//   markers = ["LFHD", "RFHD"]   # labels (strings) or numeric ids (integers >= 0)
//   [[joints]]
//   name = "neck"                # a joint name of DESIGN section 4
//   parent = "chest"
//   child = "head"
//
// Every error is one line: "FILE: KEY: problem" (or "FILE:LINE:COL: problem" for TOML syntax).
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

#include "core/markerset/markerset.h"

namespace skel::config {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

MarkerSet LoadMarkerSet(const std::string& path);
// Parses TOML text; `source` names it in error messages.
MarkerSet ParseMarkerSet(std::string_view toml_text, const std::string& source);

}  // namespace skel::config
