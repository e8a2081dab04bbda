// Seeded occlusion gaps for the evaluator (`skel eval`): what to hide, where, and how to hide it.
//
// The evaluator takes a recording whose markers are (mostly) measured, hides chosen samples,
// runs each prediction method over the occluded copy and compares its output at the hidden
// samples with the original measurements. This header holds the three steps before the run:
//
//   1. a gap specification (GapSpec), parsed from a SPEC string such as
//        "single:0.1-0.5:20,pair:0.5-1:10,segment:1-4:5"
//      i.e. comma-separated entries KIND:MIN-MAX:COUNT with lengths in seconds;
//   2. PlanGaps: a seeded draw of concrete gaps (which points, which frames), grouped into passes
//      whose gaps are far enough apart in time that each gap is measured from a recovered state;
//   3. ApplyPass: a copy of the recording with one pass's samples hidden, and a mask saying which
//      samples were hidden by which gap.
//
// Gap kinds (the cases of DESIGN section 3.1 they exercise):
//   single  - one marker (rigid transfer from its segment's other markers, case 2);
//   pair    - two markers of one segment (fewer neighbours: cases 2 and 3);
//   segment - every bound marker of one segment, including markers it shares with an adjacent
//             segment (the whole-segment case 5).
//
// Times: frames are 0-based indices into the recording (not the file's frame numbers); lengths
// convert to frames at the rate the caller gives. Reproducibility: the same recording, marker
// set, binding, rate, spec, options and seed give the same plan on every platform (the random
// numbers are drawn from std::mt19937_64's raw output, whose sequence the standard fixes; no
// std::*_distribution, whose algorithms it does not).
#pragma once

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/io/c3d.h"
#include "core/markerset/markerset.h"

namespace skel::eval {

enum class GapKind { kSingle, kPair, kSegment };

inline constexpr std::array<GapKind, 3> kGapKinds = {GapKind::kSingle, GapKind::kPair,
                                                     GapKind::kSegment};

// "single", "pair", "segment": the spelling of the SPEC string and of the evaluator's reports.
std::string_view ToString(GapKind kind);

// ---------------------------------------------------------------------------------------------
// Specification

// One entry KIND:MIN-MAX:COUNT of a SPEC string: `count` gaps of `kind` with lengths drawn
// uniformly from the frame counts n with min_s <= n / rate < max_s (half-open, like the
// reporting buckets, so that an entry "0.1-0.5" stays inside the bucket "0.1-0.5s"); when
// min_s == max_s every gap lasts round(min_s * rate) frames.
struct GapRequest {
  GapKind kind = GapKind::kSingle;
  double min_s = 0.0;  // seconds, > 0
  double max_s = 0.0;  // seconds, >= min_s
  int count = 0;       // >= 0

  friend bool operator==(const GapRequest&, const GapRequest&) = default;
};

struct GapSpec {
  std::vector<GapRequest> entries;

  friend bool operator==(const GapSpec&, const GapSpec&) = default;
};

// Parses a SPEC string. Grammar (spaces around tokens are ignored):
//   SPEC  := ENTRY ("," ENTRY)*
//   ENTRY := KIND ":" LENGTHS ":" COUNT
//   KIND  := "single" | "pair" | "segment"
//   LENGTHS := SECONDS "-" SECONDS | SECONDS     (a single value means MIN = MAX)
//   SECONDS := a positive decimal number, optionally followed by "s"
//   COUNT := a non-negative integer (at most 100000)
// Throws std::invalid_argument with one line naming the entry (1-based, and its text) and the
// problem, e.g. "gap spec entry 2 'pair:1-0.5:3': minimum length 1 s is greater than maximum
// 0.5 s".
GapSpec ParseGapSpec(std::string_view text);

// The canonical SPEC string of a spec (ParseGapSpec(ToString(s)) == s for any parsed spec,
// lengths printed with up to 17 significant digits).
std::string ToString(const GapSpec& spec);

// The default: every kind in every reporting bucket (see kLengthBuckets), more of the short and
// single gaps (they are the common case in real recordings), fewer of the long ones (each costs
// recording time). 149 gaps, about 177 s of hidden time.
inline constexpr std::string_view kDefaultGapSpec =
    "single:0.1-0.5:20,single:0.5-1:20,single:1-2:15,single:2-4:10,"
    "pair:0.1-0.5:12,pair:0.5-1:12,pair:1-2:10,pair:2-4:8,"
    "segment:0.1-0.5:12,segment:0.5-1:12,segment:1-2:10,segment:2-4:8";

GapSpec DefaultGapSpec();

// ---------------------------------------------------------------------------------------------
// Reporting buckets of gap length

struct LengthBucket {
  double min_s;  // inclusive
  double max_s;  // exclusive, except for the last bucket, which includes max_s
  std::string_view label;
};

// [0.1, 0.5), [0.5, 1), [1, 2), [2, 4] seconds.
inline constexpr std::array<LengthBucket, 4> kLengthBuckets = {{
    {0.1, 0.5, "0.1-0.5s"},
    {0.5, 1.0, "0.5-1s"},
    {1.0, 2.0, "1-2s"},
    {2.0, 4.0, "2-4s"},
}};
inline constexpr std::string_view kShorterThanBuckets = "<0.1s";
inline constexpr std::string_view kLongerThanBuckets = ">4s";

// The label of the bucket holding a gap of `seconds`; kShorterThanBuckets or kLongerThanBuckets
// outside [0.1, 4]. Boundaries are compared with a tolerance of 1e-9 s, so that n / rate lands
// in the bucket its decimal value names (60 frames at 120 Hz is "0.5-1s").
std::string_view LengthBucketLabel(double seconds);
std::string_view LengthBucketLabel(int length_frames, double rate_hz);

// ---------------------------------------------------------------------------------------------
// Planning

// One hidden block: `points` (recording point indices, ascending, distinct) are hidden in the
// frames [start_frame, start_frame + length_frames).
struct Gap {
  GapKind kind = GapKind::kSingle;
  std::vector<int> points;
  int start_frame = 0;
  int length_frames = 0;
  // Where it came from, for reports: the marker indices (MarkerSet::markers) hidden, ascending;
  // the segment of a pair or segment gap (-1 for single); the GapSpec entry (0-based).
  std::vector<int> markers;
  int segment = -1;
  int entry = -1;

  [[nodiscard]] int end_frame() const { return start_frame + length_frames; }  // exclusive
  friend bool operator==(const Gap&, const Gap&) = default;
};

// A requested gap that could not be placed.
struct DroppedGap {
  GapKind kind = GapKind::kSingle;
  int length_frames = 0;
  int entry = -1;      // the GapSpec entry (0-based)
  std::string reason;  // one line, e.g. "no segment has two bound markers"
};

struct InjectionOptions {
  double lead_in_s = 3.0;   // no gap starts before this time (the solver's start-up)
  double recovery_s = 1.0;  // minimum time between the end of one gap and the start of the next
                            // in the same pass (the solver recovers from each gap in between)
  int max_attempts = 50;    // per gap: fresh choices of points before the gap is dropped
};

// Within each pass the gaps are sorted by start_frame and satisfy
//   lead-in frames <= start_frame,  end_frame <= frame_count,
//   next.start_frame >= previous.end_frame + recovery frames,
// and every hidden sample was measured (residual >= 0) in the recording.
struct InjectionPlan {
  std::vector<std::vector<Gap>> passes;
  std::vector<DroppedGap> dropped;
  int requested = 0;  // total count of the spec

  [[nodiscard]] int placed() const;
};

// Draws the spec's gaps and packs them into passes.
//
// Choice of points: a single gap picks one bound marker, a pair gap one segment with at least
// two bound markers and two of them, a segment gap one segment with at least one bound marker and
// all of them (all uniformly). Unbound markers (point_of_marker[m] == -1) are never chosen and
// never count. Then a start frame is drawn uniformly among the starts at which every chosen
// point was measured over the whole gap and which keep the pass's constraints; if the data allows
// no start at all, the points are chosen again, up to options.max_attempts times, and then the
// gap is dropped (also dropped at once: a kind with no candidate, or a length that does not fit
// between the lead-in and the end of the recording).
//
// Packing: longest gaps first (ties in spec order), each into the first pass where it fits,
// else into a new pass. So every pass is full in this sense: no gap of a later pass could have
// been placed into an earlier one, at any start.
//
// `point_of_marker` is MarkerBinding::point_of_marker (one entry per marker of `markers`).
// Throws std::invalid_argument if rate_hz is not positive and finite, the binding's size does not
// match the marker set, a bound point index is out of the recording's range, or the options are
// out of range (negative times, max_attempts < 1).
InjectionPlan PlanGaps(const io::PointRecording& recording, const MarkerSet& markers,
                       std::span<const int> point_of_marker, double rate_hz, const GapSpec& spec,
                       std::uint64_t seed, const InjectionOptions& options = {});

// ---------------------------------------------------------------------------------------------
// Applying a pass

// Which samples a pass hid: gap_index[frame * point_count + point] is the index of the gap
// (into the pass) that hid the sample, or -1.
struct HiddenMask {
  int frame_count = 0;
  int point_count = 0;
  std::vector<int> gap_index;

  [[nodiscard]] int gap(int frame, int point) const {
    return gap_index[static_cast<std::size_t>(frame) * static_cast<std::size_t>(point_count) +
                     static_cast<std::size_t>(point)];
  }
  [[nodiscard]] bool hidden(int frame, int point) const { return gap(frame, point) >= 0; }
  [[nodiscard]] std::size_t hidden_count() const;
};

struct OccludedRecording {
  io::PointRecording recording;  // the original with the pass's samples missing
  HiddenMask mask;
};

// Copies `original` and hides every sample of every gap of `pass`: residual -1, xyz 0 (the
// reader's convention for missing samples). Throws std::invalid_argument when a gap leaves the
// recording (frames or points out of range, non-positive length) or two gaps hide the same
// sample. A sample that was already missing is still marked in the mask (PlanGaps never does
// that; a caller with its own passes should skip such samples when scoring).
OccludedRecording ApplyPass(const io::PointRecording& original, std::span<const Gap> pass);

}  // namespace skel::eval
