#include "core/synth/occlusion.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "core/synth/internal/seeded_random.h"

namespace skel::synth {
namespace {

constexpr double kTimeTolerance = 1e-9;  // seconds, for n / rate against decimal boundaries
constexpr int kRedraws = 100;            // per gap of a percentage entry

std::string_view Trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r\n");
  return s.substr(first, last - first + 1);
}

std::string EntryPrefix(int index, std::string_view text) {
  return "gap spec entry " + std::to_string(index) + " '" + std::string(Trim(text)) + "': ";
}

// KIND:LENGTHS:P% -> the fraction P / 100, with eval's grammar for everything before the count.
OcclusionEntry ParseEntry(std::string_view text, int index) {
  const auto colon = text.rfind(':');
  std::string_view count =
      colon == std::string_view::npos ? std::string_view{} : Trim(text.substr(colon + 1));
  const bool percent = !count.empty() && count.back() == '%';
  // eval::ParseGapSpec checks kind, lengths and (for plain counts) the count; a percentage is
  // replaced by a zero count for it.
  const std::string plain = percent ? std::string(text.substr(0, colon)) + ":0" : std::string(text);
  eval::GapSpec parsed;
  try {
    parsed = eval::ParseGapSpec(plain);
  } catch (const std::invalid_argument& e) {
    // Renumber: eval saw this entry alone, as entry 1, and maybe with its count replaced.
    const std::string message = e.what();
    const auto cut = message.find("': ");
    throw std::invalid_argument(EntryPrefix(index, text) +
                                (cut == std::string::npos ? message : message.substr(cut + 3)));
  }
  if (parsed.entries.size() != 1) {
    throw std::invalid_argument(EntryPrefix(index, text) + "expected KIND:MIN-MAX:COUNT");
  }
  const eval::GapRequest& r = parsed.entries[0];
  OcclusionEntry entry{r.kind, r.min_s, r.max_s, r.count, -1.0};
  if (percent) {
    const std::string_view number = Trim(count.substr(0, count.size() - 1));
    double value = 0.0;
    const auto [ptr, ec] = std::from_chars(number.data(), number.data() + number.size(), value);
    if (number.empty() || ec != std::errc() || ptr != number.data() + number.size() ||
        !std::isfinite(value)) {
      throw std::invalid_argument(EntryPrefix(index, text) + "percentage '" + std::string(count) +
                                  "' is not a number");
    }
    if (!(value > 0.0 && value <= 100.0)) {
      throw std::invalid_argument(EntryPrefix(index, text) + "percentage " + std::string(number) +
                                  " must be in (0, 100]");
    }
    entry.count = 0;
    entry.fraction = value / 100.0;
  }
  return entry;
}

std::string FormatPercent(double fraction) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g %%", 100.0 * fraction);
  return buffer;
}

int SecondsToFramesCeil(double seconds, double rate_hz) {
  return static_cast<int>(std::ceil(seconds * rate_hz - kTimeTolerance * rate_hz));
}

struct LengthRange {
  int lo, hi;  // inclusive frame counts
};

LengthRange Lengths(const OcclusionEntry& e, double rate_hz) {
  const int lo = std::max(1, SecondsToFramesCeil(e.min_s, rate_hz));
  const int hi = SecondsToFramesCeil(e.max_s, rate_hz) - 1;  // n / rate < max_s
  if (e.min_s == e.max_s || lo > hi) {
    const int n = std::max(1, static_cast<int>(std::lround(e.min_s * rate_hz)));
    return {n, n};
  }
  return {lo, hi};
}

struct Candidates {
  std::vector<int> markers;                          // markers on some segment
  std::vector<std::vector<int>> markers_of_segment;  // sorted
  std::vector<int> pair_segments;                    // >= 2 markers
  std::vector<int> whole_segments;                   // >= 1 marker
};

Candidates FindCandidates(const MarkerSet& set) {
  Candidates c;
  for (int m = 0; m < static_cast<int>(set.markers().size()); ++m) c.markers.push_back(m);
  c.markers_of_segment.resize(set.segments().size());
  for (std::size_t s = 0; s < set.segments().size(); ++s) {
    auto& on = c.markers_of_segment[s];
    on = set.segments()[s].markers;
    std::sort(on.begin(), on.end());
    on.erase(std::unique(on.begin(), on.end()), on.end());
    if (on.size() >= 2) c.pair_segments.push_back(static_cast<int>(s));
    if (!on.empty()) c.whole_segments.push_back(static_cast<int>(s));
  }
  return c;
}

bool HasCandidate(const Candidates& c, eval::GapKind kind) {
  switch (kind) {
    case eval::GapKind::kSingle:
      return !c.markers.empty();
    case eval::GapKind::kPair:
      return !c.pair_segments.empty();
    case eval::GapKind::kSegment:
      return !c.whole_segments.empty();
  }
  return false;
}

template <typename T>
const T& PickOne(std::mt19937_64& rng, const std::vector<T>& items) {
  return items[internal::UniformBelow(rng, items.size())];
}

void ChooseMarkers(std::mt19937_64& rng, const Candidates& c, OcclusionGap* gap) {
  gap->markers.clear();
  gap->segment = -1;
  switch (gap->kind) {
    case eval::GapKind::kSingle:
      gap->markers.push_back(PickOne(rng, c.markers));
      break;
    case eval::GapKind::kPair: {
      gap->segment = PickOne(rng, c.pair_segments);
      const auto& on = c.markers_of_segment[static_cast<std::size_t>(gap->segment)];
      const auto first = internal::UniformBelow(rng, on.size());
      auto second = internal::UniformBelow(rng, on.size() - 1);
      if (second >= first) ++second;
      gap->markers = {on[first], on[second]};
      std::sort(gap->markers.begin(), gap->markers.end());
      break;
    }
    case eval::GapKind::kSegment:
      gap->segment = PickOne(rng, c.whole_segments);
      gap->markers = c.markers_of_segment[static_cast<std::size_t>(gap->segment)];
      break;
  }
}

}  // namespace

OcclusionSpec ParseOcclusionSpec(std::string_view text) {
  OcclusionSpec spec;
  if (Trim(text).empty()) return spec;
  std::size_t begin = 0;
  int index = 1;
  while (true) {
    const auto end = text.find(',', begin);
    const std::string_view part =
        text.substr(begin, end == std::string_view::npos ? std::string_view::npos : end - begin);
    spec.entries.push_back(ParseEntry(part, index));
    if (end == std::string_view::npos) break;
    begin = end + 1;
    ++index;
  }
  return spec;
}

std::vector<OcclusionGap> PlanOcclusion(const MarkerSet& markers, int frame_count, double rate_hz,
                                        const OcclusionSpec& spec, std::uint64_t seed,
                                        const OcclusionOptions& options) {
  if (!(rate_hz > 0.0 && std::isfinite(rate_hz))) {
    throw std::invalid_argument("occlusion: the rate must be positive");
  }
  if (!(options.lead_in_s >= 0.0 && std::isfinite(options.lead_in_s))) {
    throw std::invalid_argument("occlusion: the lead-in must be >= 0 s");
  }
  std::vector<OcclusionGap> gaps;
  if (spec.entries.empty() || frame_count <= 0) return gaps;
  const Candidates candidates = FindCandidates(markers);
  const int lead =
      std::min(frame_count,
               static_cast<int>(std::ceil(options.lead_in_s * rate_hz - kTimeTolerance * rate_hz)));
  std::mt19937_64 rng = internal::Stream(seed, 0x0CC1);
  for (std::size_t e = 0; e < spec.entries.size(); ++e) {
    const OcclusionEntry& entry = spec.entries[e];
    const std::string name = "gap spec entry " + std::to_string(e + 1) + ": ";
    if (entry.fraction < 0.0 && entry.count == 0) continue;
    if (!HasCandidate(candidates, entry.kind)) {
      throw std::invalid_argument(name + "no segment or marker of the marker set can take a " +
                                  std::string(eval::ToString(entry.kind)) + " gap");
    }
    const LengthRange range = Lengths(entry, rate_hz);
    if (lead + range.lo > frame_count) {
      throw std::invalid_argument(name + "gaps of " + std::to_string(range.lo) +
                                  " frames do not fit between the lead-in and the end (" +
                                  std::to_string(frame_count) + " frames)");
    }
    auto draw = [&](OcclusionGap& gap) {
      gap.kind = entry.kind;
      gap.entry = static_cast<int>(e);
      gap.length_frames =
          std::min(internal::UniformInt(rng, range.lo, range.hi), frame_count - lead);
      gap.start_frame = internal::UniformInt(rng, lead, frame_count - gap.length_frames);
      ChooseMarkers(rng, candidates, &gap);
    };
    if (entry.fraction < 0.0) {
      for (int g = 0; g < entry.count; ++g) {
        OcclusionGap gap;
        draw(gap);
        gaps.push_back(std::move(gap));
      }
      continue;
    }
    const int goal = static_cast<int>(std::lround(entry.fraction * frame_count));
    if (goal > frame_count - lead) {
      throw std::invalid_argument(name + FormatPercent(entry.fraction) +
                                  " of the frames cannot be covered: only " +
                                  std::to_string(frame_count - lead) + " of " +
                                  std::to_string(frame_count) + " frames lie after the lead-in");
    }
    const int slack = std::max(1, frame_count / 100);
    std::vector<char> covered(static_cast<std::size_t>(frame_count), 0);
    int total = 0;
    auto added = [&](const OcclusionGap& g) {
      int n = 0;
      for (int f = g.start_frame; f < g.end_frame(); ++f) n += covered[f] ? 0 : 1;
      return n;
    };
    while (total < goal) {
      OcclusionGap best;
      int best_miss = -1;
      for (int attempt = 0; attempt < kRedraws; ++attempt) {
        OcclusionGap gap;
        draw(gap);
        const int after = total + added(gap);
        if (after == total) continue;  // no new frame: never accept, or the loop might not end
        const int miss = std::abs(after - goal);
        if (after <= goal + slack) {  // acceptable: take this one
          best = std::move(gap);
          best_miss = miss;
          break;
        }
        if (best_miss < 0 || miss < best_miss) {
          best = std::move(gap);
          best_miss = miss;
        }
      }
      if (best_miss < 0) break;  // cannot happen while frames after the lead-in are uncovered
      for (int f = best.start_frame; f < best.end_frame(); ++f) {
        total += covered[f] ? 0 : 1;
        covered[f] = 1;
      }
      gaps.push_back(std::move(best));
    }
  }
  return gaps;
}

}  // namespace skel::synth
