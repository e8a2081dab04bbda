#include "core/eval/gap_injection.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <system_error>

namespace skel::eval {
namespace {

constexpr double kTimeTolerance = 1e-9;  // seconds, for n / rate against decimal boundaries
constexpr int kMaxCount = 100000;

// ---------------------------------------------------------------------------------------------
// Parsing

std::string_view Trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r\n");
  return s.substr(first, last - first + 1);
}

std::vector<std::string_view> Split(std::string_view s, char separator) {
  std::vector<std::string_view> parts;
  std::size_t begin = 0;
  while (true) {
    const auto end = s.find(separator, begin);
    if (end == std::string_view::npos) {
      parts.push_back(s.substr(begin));
      return parts;
    }
    parts.push_back(s.substr(begin, end - begin));
    begin = end + 1;
  }
}

class EntryError {
 public:
  EntryError(int index, std::string_view text)
      : prefix_("gap spec entry " + std::to_string(index) + " '" + std::string(text) + "': ") {}
  [[noreturn]] void Throw(const std::string& problem) const {
    throw std::invalid_argument(prefix_ + problem);
  }

 private:
  std::string prefix_;
};

GapKind ParseKind(std::string_view token, const EntryError& error) {
  for (const GapKind kind : kGapKinds) {
    if (token == ToString(kind)) return kind;
  }
  error.Throw("unknown kind '" + std::string(token) + "' (expected single, pair or segment)");
}

// A positive number of seconds, optionally followed by "s". `what` is "minimum length" etc.
double ParseSeconds(std::string_view token, std::string_view what, const EntryError& error) {
  std::string_view number = Trim(token);
  if (!number.empty() && number.back() == 's') number = Trim(number.substr(0, number.size() - 1));
  double value = 0.0;
  const char* end = number.data() + number.size();
  const auto [ptr, ec] = std::from_chars(number.data(), end, value);
  if (number.empty() || ec != std::errc() || ptr != end) {
    error.Throw(std::string(what) + " '" + std::string(Trim(token)) +
                "' is not a number of seconds");
  }
  if (!std::isfinite(value) || value <= 0.0) {
    error.Throw(std::string(what) + " " + std::string(number) + " s must be positive");
  }
  return value;
}

void ParseLengths(std::string_view token, GapRequest* request, const EntryError& error) {
  const auto parts = Split(token, '-');
  if (parts.size() == 1) {
    request->min_s = request->max_s = ParseSeconds(parts[0], "length", error);
    return;
  }
  if (parts.size() != 2) {
    error.Throw("lengths '" + std::string(Trim(token)) +
                "' must be MIN-MAX or one value, in positive seconds");
  }
  request->min_s = ParseSeconds(parts[0], "minimum length", error);
  request->max_s = ParseSeconds(parts[1], "maximum length", error);
  if (request->min_s > request->max_s) {
    error.Throw("minimum length " + std::string(Trim(parts[0])) + " s is greater than maximum " +
                std::string(Trim(parts[1])) + " s");
  }
}

int ParseCount(std::string_view token, const EntryError& error) {
  const std::string_view number = Trim(token);
  int value = 0;
  const char* end = number.data() + number.size();
  const auto [ptr, ec] = std::from_chars(number.data(), end, value);
  if (number.empty() || ec != std::errc() || ptr != end) {
    error.Throw("count '" + std::string(number) + "' is not a non-negative integer");
  }
  if (value < 0) error.Throw("count " + std::string(number) + " must not be negative");
  if (value > kMaxCount) {
    error.Throw("count " + std::string(number) + " is more than " + std::to_string(kMaxCount));
  }
  return value;
}

std::string FormatNumber(double value) {
  char buffer[64];
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof buffer, value);
  return ec == std::errc() ? std::string(buffer, ptr) : std::to_string(value);
}

// ---------------------------------------------------------------------------------------------
// Random numbers: from the engine's raw output only, so that plans are the same everywhere.

// Uniform in [0, n), n > 0, without modulo bias (reject the 2^64 mod n lowest raw values).
std::uint64_t UniformBelow(std::mt19937_64& rng, std::uint64_t n) {
  const std::uint64_t threshold = (std::uint64_t{0} - n) % n;
  while (true) {
    const std::uint64_t x = rng();
    if (x >= threshold) return x % n;
  }
}

int UniformInt(std::mt19937_64& rng, int lo, int hi) {  // inclusive
  return lo + static_cast<int>(UniformBelow(rng, static_cast<std::uint64_t>(hi - lo) + 1));
}

template <typename T>
const T& PickOne(std::mt19937_64& rng, const std::vector<T>& items) {
  return items[UniformBelow(rng, items.size())];
}

int SecondsToFramesCeil(double seconds, double rate_hz) {
  return static_cast<int>(std::ceil(seconds * rate_hz - kTimeTolerance * rate_hz));
}

// Frame count of one gap of `request` (see GapRequest).
int DrawLength(std::mt19937_64& rng, const GapRequest& request, double rate_hz) {
  const int lo = std::max(1, SecondsToFramesCeil(request.min_s, rate_hz));
  const int hi = SecondsToFramesCeil(request.max_s, rate_hz) - 1;  // n / rate < max_s
  if (request.min_s == request.max_s || lo > hi) {
    return std::max(1, static_cast<int>(std::lround(request.min_s * rate_hz)));
  }
  return UniformInt(rng, lo, hi);
}

// ---------------------------------------------------------------------------------------------
// Planning

// What each kind can choose from.
struct Candidates {
  std::vector<int> bound_markers;                    // for single gaps
  std::vector<std::vector<int>> markers_of_segment;  // bound markers only, per segment
  std::vector<int> pair_segments;                    // >= 2 bound markers
  std::vector<int> whole_segments;                   // >= 1 bound marker
};

Candidates FindCandidates(const MarkerSet& markers, std::span<const int> point_of_marker) {
  Candidates c;
  for (int m = 0; m < static_cast<int>(point_of_marker.size()); ++m) {
    if (point_of_marker[m] >= 0) c.bound_markers.push_back(m);
  }
  const auto& segments = markers.segments();
  c.markers_of_segment.resize(segments.size());
  for (int s = 0; s < static_cast<int>(segments.size()); ++s) {
    for (const int m : segments[s].markers) {
      if (point_of_marker[m] >= 0) c.markers_of_segment[s].push_back(m);
    }
    std::sort(c.markers_of_segment[s].begin(), c.markers_of_segment[s].end());
    const auto n = c.markers_of_segment[s].size();
    if (n >= 2) c.pair_segments.push_back(s);
    if (n >= 1) c.whole_segments.push_back(s);
  }
  return c;
}

std::string NoCandidateReason(GapKind kind) {
  switch (kind) {
    case GapKind::kSingle:
      return "no marker is bound to a point of the recording";
    case GapKind::kPair:
      return "no segment has two bound markers";
    case GapKind::kSegment:
      return "no segment has a bound marker";
  }
  return "no candidate";
}

bool HasCandidate(const Candidates& c, GapKind kind) {
  switch (kind) {
    case GapKind::kSingle:
      return !c.bound_markers.empty();
    case GapKind::kPair:
      return !c.pair_segments.empty();
    case GapKind::kSegment:
      return !c.whole_segments.empty();
  }
  return false;
}

// Fills gap->markers, ->segment and ->points for its kind.
void ChoosePoints(std::mt19937_64& rng, const Candidates& c, std::span<const int> point_of_marker,
                  Gap* gap) {
  gap->markers.clear();
  gap->segment = -1;
  switch (gap->kind) {
    case GapKind::kSingle:
      gap->markers.push_back(PickOne(rng, c.bound_markers));
      break;
    case GapKind::kPair: {
      gap->segment = PickOne(rng, c.pair_segments);
      const auto& on_segment = c.markers_of_segment[gap->segment];
      const auto first = UniformBelow(rng, on_segment.size());
      auto second = UniformBelow(rng, on_segment.size() - 1);
      if (second >= first) ++second;
      gap->markers = {on_segment[first], on_segment[second]};
      std::sort(gap->markers.begin(), gap->markers.end());
      break;
    }
    case GapKind::kSegment:
      gap->segment = PickOne(rng, c.whole_segments);
      gap->markers = c.markers_of_segment[gap->segment];
      break;
  }
  gap->points.clear();
  for (const int m : gap->markers) gap->points.push_back(point_of_marker[m]);
  std::sort(gap->points.begin(), gap->points.end());
  gap->points.erase(std::unique(gap->points.begin(), gap->points.end()), gap->points.end());
}

// ok[s - first_start] for s in [first_start, last_start]: every point measured in [s, s + n).
std::vector<char> MeasuredStarts(const io::PointRecording& rec, const std::vector<int>& points,
                                 int n, int first_start, int last_start) {
  // missing_before[f] = frames in [0, f) where some chosen point is missing.
  std::vector<int> missing_before(static_cast<std::size_t>(rec.frame_count) + 1, 0);
  for (int f = 0; f < rec.frame_count; ++f) {
    bool missing = false;
    for (const int p : points) missing = missing || rec.missing(f, p);
    missing_before[f + 1] = missing_before[f] + (missing ? 1 : 0);
  }
  std::vector<char> ok(static_cast<std::size_t>(last_start - first_start + 1), 0);
  for (int s = first_start; s <= last_start; ++s) {
    ok[s - first_start] = missing_before[s + n] == missing_before[s] ? 1 : 0;
  }
  return ok;
}

// Starts s in [first_start, last_start] (as a mask) at which a gap of n frames keeps `recovery`
// frames away from every gap of `pass`, among those allowed by `measured`.
std::vector<char> FreeStarts(const std::vector<Gap>& pass, const std::vector<char>& measured, int n,
                             int recovery, int first_start, int last_start) {
  // A start s is blocked by g when s + n + recovery > g.start and s < g.end + recovery.
  const int size = last_start - first_start + 1;
  std::vector<int> blocked_delta(static_cast<std::size_t>(size) + 1, 0);
  for (const Gap& g : pass) {
    const int lo = std::max(first_start, g.start_frame - recovery - n + 1);
    const int hi = std::min(last_start, g.end_frame() + recovery - 1);
    if (lo > hi) continue;
    ++blocked_delta[lo - first_start];
    --blocked_delta[hi - first_start + 1];
  }
  std::vector<char> free = measured;
  int blocked = 0;
  for (int i = 0; i < size; ++i) {
    blocked += blocked_delta[i];
    if (blocked > 0) free[i] = 0;
  }
  return free;
}

// Uniform among the set entries of `mask`; -1 when none is set.
int PickSet(std::mt19937_64& rng, const std::vector<char>& mask) {
  const auto count = static_cast<std::uint64_t>(std::count(mask.begin(), mask.end(), 1));
  if (count == 0) return -1;
  std::uint64_t k = UniformBelow(rng, count);
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (mask[i] != 0 && k-- == 0) return static_cast<int>(i);
  }
  return -1;
}

void InsertSorted(std::vector<Gap>* pass, Gap gap) {
  const auto at = std::upper_bound(pass->begin(), pass->end(), gap.start_frame,
                                   [](int start, const Gap& g) { return start < g.start_frame; });
  pass->insert(at, std::move(gap));
}

void CheckRecording(const io::PointRecording& rec) {
  const auto samples = static_cast<std::size_t>(std::max(rec.frame_count, 0)) * rec.labels.size();
  if (rec.frame_count < 0 || rec.residual.size() != samples || rec.xyz.size() != samples * 3) {
    throw std::invalid_argument("recording: xyz/residual sizes do not match " +
                                std::to_string(rec.frame_count) + " frames of " +
                                std::to_string(rec.point_count()) + " points");
  }
}

void CheckPlanArguments(const io::PointRecording& rec, const MarkerSet& markers,
                        std::span<const int> point_of_marker, double rate_hz,
                        const InjectionOptions& options) {
  CheckRecording(rec);
  if (!std::isfinite(rate_hz) || rate_hz <= 0.0) {
    throw std::invalid_argument("rate " + FormatNumber(rate_hz) + " Hz must be positive");
  }
  if (point_of_marker.size() != markers.markers().size()) {
    throw std::invalid_argument("binding has " + std::to_string(point_of_marker.size()) +
                                " entries for " + std::to_string(markers.markers().size()) +
                                " markers");
  }
  for (std::size_t m = 0; m < point_of_marker.size(); ++m) {
    const int p = point_of_marker[m];
    if (p < -1 || p >= rec.point_count()) {
      throw std::invalid_argument("binding of marker " + markers.markers()[m].ToString() +
                                  ": point " + std::to_string(p) + " is not -1 or in [0, " +
                                  std::to_string(rec.point_count()) + ")");
    }
  }
  if (!(options.lead_in_s >= 0.0) || !std::isfinite(options.lead_in_s)) {
    throw std::invalid_argument("lead_in_s " + FormatNumber(options.lead_in_s) +
                                " must be finite and >= 0");
  }
  if (!(options.recovery_s >= 0.0) || !std::isfinite(options.recovery_s)) {
    throw std::invalid_argument("recovery_s " + FormatNumber(options.recovery_s) +
                                " must be finite and >= 0");
  }
  if (options.max_attempts < 1) {
    throw std::invalid_argument("max_attempts " + std::to_string(options.max_attempts) +
                                " must be at least 1");
  }
}

}  // namespace

std::string_view ToString(GapKind kind) {
  switch (kind) {
    case GapKind::kSingle:
      return "single";
    case GapKind::kPair:
      return "pair";
    case GapKind::kSegment:
      return "segment";
  }
  return "unknown";
}

GapSpec ParseGapSpec(std::string_view text) {
  if (Trim(text).empty()) throw std::invalid_argument("gap spec is empty");
  GapSpec spec;
  const auto entries = Split(text, ',');
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const std::string_view entry = Trim(entries[i]);
    const EntryError error(static_cast<int>(i) + 1, entry);
    if (entry.empty()) error.Throw("empty entry (expected KIND:MIN-MAX:COUNT)");
    const auto fields = Split(entry, ':');
    if (fields.size() != 3) {
      error.Throw("expected KIND:MIN-MAX:COUNT, found " + std::to_string(fields.size()) +
                  " field(s)");
    }
    GapRequest request;
    request.kind = ParseKind(Trim(fields[0]), error);
    ParseLengths(fields[1], &request, error);
    request.count = ParseCount(fields[2], error);
    spec.entries.push_back(request);
  }
  return spec;
}

std::string ToString(const GapSpec& spec) {
  std::string out;
  for (const GapRequest& r : spec.entries) {
    if (!out.empty()) out += ',';
    out += ToString(r.kind);
    out +=
        ':' + FormatNumber(r.min_s) + '-' + FormatNumber(r.max_s) + ':' + std::to_string(r.count);
  }
  return out;
}

GapSpec DefaultGapSpec() { return ParseGapSpec(kDefaultGapSpec); }

std::string_view LengthBucketLabel(double seconds) {
  if (!(seconds >= kLengthBuckets.front().min_s - kTimeTolerance)) return kShorterThanBuckets;
  for (std::size_t i = 0; i + 1 < kLengthBuckets.size(); ++i) {
    if (seconds < kLengthBuckets[i].max_s - kTimeTolerance) return kLengthBuckets[i].label;
  }
  if (seconds <= kLengthBuckets.back().max_s + kTimeTolerance) return kLengthBuckets.back().label;
  return kLongerThanBuckets;
}

std::string_view LengthBucketLabel(int length_frames, double rate_hz) {
  return LengthBucketLabel(static_cast<double>(length_frames) / rate_hz);
}

int InjectionPlan::placed() const {
  int n = 0;
  for (const auto& pass : passes) n += static_cast<int>(pass.size());
  return n;
}

std::size_t HiddenMask::hidden_count() const {
  return static_cast<std::size_t>(
      std::count_if(gap_index.begin(), gap_index.end(), [](int g) { return g >= 0; }));
}

InjectionPlan PlanGaps(const io::PointRecording& recording, const MarkerSet& markers,
                       std::span<const int> point_of_marker, double rate_hz, const GapSpec& spec,
                       std::uint64_t seed, const InjectionOptions& options) {
  CheckPlanArguments(recording, markers, point_of_marker, rate_hz, options);
  std::mt19937_64 rng(seed);
  const Candidates candidates = FindCandidates(markers, point_of_marker);
  const int lead_in = std::max(0, SecondsToFramesCeil(options.lead_in_s, rate_hz));
  const int recovery = std::max(0, SecondsToFramesCeil(options.recovery_s, rate_hz));

  // Every requested gap with its length, in spec order; then longest first.
  struct Pending {
    GapKind kind;
    int length;
    int entry;
  };
  InjectionPlan plan;
  std::vector<Pending> pending;
  for (int e = 0; e < static_cast<int>(spec.entries.size()); ++e) {
    const GapRequest& request = spec.entries[e];
    for (int i = 0; i < request.count; ++i) {
      pending.push_back({request.kind, DrawLength(rng, request, rate_hz), e});
    }
  }
  plan.requested = static_cast<int>(pending.size());
  std::stable_sort(pending.begin(), pending.end(),
                   [](const Pending& a, const Pending& b) { return a.length > b.length; });

  for (const Pending& request : pending) {
    const int n = request.length;
    auto drop = [&](std::string reason) {
      plan.dropped.push_back({request.kind, n, request.entry, std::move(reason)});
    };
    if (!HasCandidate(candidates, request.kind)) {
      drop(NoCandidateReason(request.kind));
      continue;
    }
    const int first_start = lead_in;
    const int last_start = recording.frame_count - n;
    if (last_start < first_start) {
      drop("a gap of " + std::to_string(n) + " frames does not fit between the lead-in (" +
           FormatNumber(options.lead_in_s) + " s) and the end of the recording (" +
           std::to_string(recording.frame_count) + " frames)");
      continue;
    }
    bool placed = false;
    for (int attempt = 0; attempt < options.max_attempts && !placed; ++attempt) {
      Gap gap;
      gap.kind = request.kind;
      gap.length_frames = n;
      gap.entry = request.entry;
      ChoosePoints(rng, candidates, point_of_marker, &gap);
      const std::vector<char> measured =
          MeasuredStarts(recording, gap.points, n, first_start, last_start);
      if (std::find(measured.begin(), measured.end(), 1) == measured.end()) continue;
      for (auto& pass : plan.passes) {
        const int pick =
            PickSet(rng, FreeStarts(pass, measured, n, recovery, first_start, last_start));
        if (pick < 0) continue;
        gap.start_frame = first_start + pick;
        InsertSorted(&pass, std::move(gap));
        placed = true;
        break;
      }
      if (!placed) {
        gap.start_frame = first_start + PickSet(rng, measured);
        plan.passes.push_back({std::move(gap)});
        placed = true;
      }
    }
    if (!placed) {
      drop("no window of " + std::to_string(n) +
           " frames in which the chosen markers were all measured (" +
           std::to_string(options.max_attempts) + " attempts)");
    }
  }
  return plan;
}

OccludedRecording ApplyPass(const io::PointRecording& original, std::span<const Gap> pass) {
  CheckRecording(original);
  OccludedRecording out{original, {}};
  HiddenMask& mask = out.mask;
  mask.frame_count = original.frame_count;
  mask.point_count = original.point_count();
  mask.gap_index.assign(original.residual.size(), -1);
  io::PointRecording& rec = out.recording;
  for (int i = 0; i < static_cast<int>(pass.size()); ++i) {
    const Gap& g = pass[i];
    const std::string name = "gap " + std::to_string(i);
    if (g.length_frames <= 0 || g.start_frame < 0 || g.end_frame() > rec.frame_count) {
      throw std::invalid_argument(name + ": frames [" + std::to_string(g.start_frame) + ", " +
                                  std::to_string(g.end_frame()) + ") are not inside [0, " +
                                  std::to_string(rec.frame_count) + ") or empty");
    }
    for (const int p : g.points) {
      if (p < 0 || p >= rec.point_count()) {
        throw std::invalid_argument(name + ": point " + std::to_string(p) + " is not in [0, " +
                                    std::to_string(rec.point_count()) + ")");
      }
      for (int f = g.start_frame; f < g.end_frame(); ++f) {
        const std::size_t sample =
            static_cast<std::size_t>(f) * rec.labels.size() + static_cast<std::size_t>(p);
        if (mask.gap_index[sample] >= 0) {
          throw std::invalid_argument(name + " and gap " + std::to_string(mask.gap_index[sample]) +
                                      " both hide point " + std::to_string(p) + " at frame " +
                                      std::to_string(f));
        }
        mask.gap_index[sample] = i;
        rec.residual[sample] = -1.0F;
        float* xyz = rec.position(f, p);
        xyz[0] = xyz[1] = xyz[2] = 0.0F;
      }
    }
  }
  return out;
}

}  // namespace skel::eval
