// Reads BVH mapping files: how a BVH skeleton that is none of the built-in families
// (core/synth/bvh_performer.h) maps onto the project's 15 segments and 14 joints.
//
// File format:
//   name = "my-rig"          # required
//   base = "cmu-mb-2010"     # optional: start from a built-in table and override entries
//   mm_per_unit = 10.0       # required without base: millimetres per file unit (> 0)
//   up = "y"                 # required without base: the file's up axis, "x", "y" or "z"
//   skip_frames = 1          # optional: leading frames to drop (default: drop frame 0 when it
//                            # is a synthetic T-pose)
//   [segments]               # per segment name of DESIGN section 4: the BVH joint whose frame
//   pelvis = "Hips"          # it rides on (all 15 without base)
//   ...
//   [joints]                 # per joint name of DESIGN section 4: the BVH joint at its centre
//   l_knee = "LeftLeg"       # (all 14 without base)
//   ...
//
// Every error is one line: "FILE: KEY: problem" (or "FILE:LINE:COL: problem" for TOML syntax).
#pragma once

#include <string>
#include <string_view>

#include "core/synth/bvh_performer.h"
#include "daemon/config/markerset_loader.h"

namespace skel::config {

synth::BvhMapping LoadBvhMapping(const std::string& path);
// Parses TOML text; `source` names it in error messages.
synth::BvhMapping ParseBvhMapping(std::string_view toml_text, const std::string& source);

}  // namespace skel::config
