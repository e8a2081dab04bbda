// Occlusion gaps for synthetic recordings (`skel synth --occlude SPEC`).
//
// SPEC uses the grammar of skel::eval::ParseGapSpec (core/eval/gap_injection.h),
//   "single:0.1-0.5:20,segment:0.5-2:10"   (KIND:MIN-MAX:COUNT, lengths in seconds),
// and also accepts a percentage as COUNT: "segment:0.5-2:30%" draws gaps of that kind and length
// range until 30 % of the recording's frames lie in at least one gap of that entry.
//
// Unlike the evaluator's plans (which keep gaps apart so that each is measured from a recovered
// state), these gaps are what a recording looks like: they may overlap in time, within an entry
// and across entries, and the same marker may be hidden by two gaps at once. No gap starts before
// the lead-in. Which markers a gap hides follows the evaluator: single = one marker, pair = two
// markers of one segment (with at least two), segment = every marker of one segment, including
// markers it shares with an adjacent segment. The same marker set, frame count, rate, spec and
// seed give the same gaps on every platform.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "core/eval/gap_injection.h"
#include "core/markerset/markerset.h"

namespace skel::synth {

struct OcclusionEntry {
  eval::GapKind kind = eval::GapKind::kSingle;
  double min_s = 0.0;  // as eval::GapRequest: lengths n with min_s <= n / rate < max_s
  double max_s = 0.0;
  int count = 0;           // used when fraction < 0
  double fraction = -1.0;  // in (0, 1] for "P%": the fraction of frames to cover
};

struct OcclusionSpec {
  std::vector<OcclusionEntry> entries;
};

// Parses SPEC (an empty or blank string gives no entries). Throws std::invalid_argument with one
// line naming the entry, as eval::ParseGapSpec does, e.g. "gap spec entry 2 'pair:1-2:120%':
// percentage 120 must be in (0, 100]".
OcclusionSpec ParseOcclusionSpec(std::string_view text);

struct OcclusionGap {
  eval::GapKind kind = eval::GapKind::kSingle;
  int entry = -1;            // index into OcclusionSpec::entries
  int segment = -1;          // the segment of a pair or segment gap, -1 for single
  std::vector<int> markers;  // MarkerSet::markers indices, ascending
  int start_frame = 0;       // 0-based
  int length_frames = 0;

  [[nodiscard]] int end_frame() const { return start_frame + length_frames; }  // exclusive
};

struct OcclusionOptions {
  double lead_in_s = 1.0;  // no gap starts before this time
};

// Draws the gaps of every entry, in spec order. A count entry draws `count` gaps with starts
// uniform in [lead-in, frame_count - length]. A percentage entry draws gaps until the frames
// covered by its gaps reach round(fraction * frame_count); a gap that would overshoot that goal
// by more than 1 % of the frames is redrawn (at another start, where it may overlap earlier gaps
// more) up to 100 times, then the draw closest to the goal is kept.
// Throws std::invalid_argument when rate_hz or the lead-in is out of range, when an entry's
// lengths do not fit between the lead-in and the end, when its kind has no candidate markers,
// or when a percentage cannot be reached after the lead-in.
std::vector<OcclusionGap> PlanOcclusion(const MarkerSet& markers, int frame_count, double rate_hz,
                                        const OcclusionSpec& spec, std::uint64_t seed,
                                        const OcclusionOptions& options = {});

}  // namespace skel::synth
