#include "core/eval/error_stats.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <tuple>

#include "core/eval/gap_injection.h"

namespace skel::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Print rank of a kind: the gap kinds in their order, then others, then kAll.
int KindRank(std::string_view kind) {
  for (std::size_t i = 0; i < kGapKinds.size(); ++i) {
    if (kind == ToString(kGapKinds[i])) return static_cast<int>(i);
  }
  return kind == kAll ? 1000 : 999;
}

// Print rank of a bucket label: shorter, the buckets by length, longer, others, then kAll.
int BucketRank(std::string_view bucket) {
  if (bucket == kShorterThanBuckets) return 0;
  for (std::size_t i = 0; i < kLengthBuckets.size(); ++i) {
    if (bucket == kLengthBuckets[i].label) return static_cast<int>(i) + 1;
  }
  if (bucket == kLongerThanBuckets) return static_cast<int>(kLengthBuckets.size()) + 1;
  return bucket == kAll ? 1000 : 999;
}

template <typename Rank>
std::vector<std::string> SortedKeys(const auto& map, Rank rank) {
  std::vector<std::string> keys;
  for (const auto& [key, value] : map) keys.push_back(key);
  std::sort(keys.begin(), keys.end(), [&](const std::string& a, const std::string& b) {
    return std::forward_as_tuple(rank(a), a) < std::forward_as_tuple(rank(b), b);
  });
  return keys;
}

void Append(std::vector<double>* to, const std::vector<double>& from) {
  to->insert(to->end(), from.begin(), from.end());
}

}  // namespace

double Percentile(const std::vector<double>& sorted, double q) {
  if (!(q >= 0.0 && q <= 1.0)) {
    throw std::invalid_argument("percentile " + std::to_string(q) + " is not in [0, 1]");
  }
  if (sorted.empty()) return kNaN;
  const double h = static_cast<double>(sorted.size() - 1) * q;
  const auto below = static_cast<std::size_t>(std::floor(h));
  if (below + 1 >= sorted.size()) return sorted.back();
  const double fraction = h - static_cast<double>(below);
  return sorted[below] + fraction * (sorted[below + 1] - sorted[below]);
}

ErrorSummary Summarize(std::vector<double> errors_mm) {
  ErrorSummary s;
  const auto finite_end =
      std::partition(errors_mm.begin(), errors_mm.end(), [](double e) { return std::isfinite(e); });
  s.nonfinite = static_cast<std::size_t>(errors_mm.end() - finite_end);
  errors_mm.erase(finite_end, errors_mm.end());
  s.count = errors_mm.size();
  if (errors_mm.empty()) {
    s.rmse = s.median = s.p95 = s.max = kNaN;
    return s;
  }
  std::sort(errors_mm.begin(), errors_mm.end());
  double sum_squares = 0.0;
  for (const double e : errors_mm) sum_squares += e * e;
  s.rmse = std::sqrt(sum_squares / static_cast<double>(errors_mm.size()));
  s.median = Percentile(errors_mm, 0.5);
  s.p95 = Percentile(errors_mm, 0.95);
  s.max = errors_mm.back();
  return s;
}

void ErrorStats::Add(std::string_view method, std::string_view kind, std::string_view bucket,
                     double error_mm) {
  if (method.empty() || kind.empty() || bucket.empty()) {
    throw std::invalid_argument("error key (method '" + std::string(method) + "', kind '" +
                                std::string(kind) + "', bucket '" + std::string(bucket) +
                                "') has an empty name");
  }
  if (kind == kAll || bucket == kAll) {
    throw std::invalid_argument("error key kind or bucket '" + std::string(kAll) +
                                "' is reserved for aggregates");
  }
  if (error_mm < 0.0) {
    throw std::invalid_argument("error " + std::to_string(error_mm) + " mm is negative");
  }
  auto method_it = errors_.find(method);
  if (method_it == errors_.end()) {
    methods_.emplace_back(method);
    method_it = errors_.emplace(std::string(method), Kinds{}).first;
  }
  Kinds& kinds = method_it->second;
  auto kind_it = kinds.find(kind);
  if (kind_it == kinds.end()) kind_it = kinds.emplace(std::string(kind), Buckets{}).first;
  Buckets& buckets = kind_it->second;
  auto bucket_it = buckets.find(bucket);
  if (bucket_it == buckets.end()) {
    bucket_it = buckets.emplace(std::string(bucket), std::vector<double>{}).first;
  }
  bucket_it->second.push_back(error_mm);
}

std::vector<ErrorRow> ErrorStats::Rows() const {
  std::vector<ErrorRow> rows;
  const std::string all(kAll);
  for (const std::string& method : methods_) {
    const Kinds& kinds = errors_.at(method);
    std::vector<double> method_errors;
    for (const std::string& kind : SortedKeys(kinds, KindRank)) {
      const Buckets& buckets = kinds.at(kind);
      std::vector<double> kind_errors;
      for (const std::string& bucket : SortedKeys(buckets, BucketRank)) {
        const std::vector<double>& errors = buckets.at(bucket);
        rows.push_back({{method, kind, bucket}, Summarize(errors)});
        Append(&kind_errors, errors);
      }
      Append(&method_errors, kind_errors);
      rows.push_back({{method, kind, all}, Summarize(std::move(kind_errors))});
    }
    rows.push_back({{method, all, all}, Summarize(std::move(method_errors))});
  }
  return rows;
}

std::optional<ErrorSummary> ErrorStats::Find(std::string_view method, std::string_view kind,
                                             std::string_view bucket) const {
  const auto method_it = errors_.find(method);
  if (method_it == errors_.end()) return std::nullopt;
  const Kinds& kinds = method_it->second;
  std::vector<double> errors;
  if (kind == kAll) {
    if (bucket != kAll) return std::nullopt;
    for (const auto& [kind_name, buckets] : kinds) {
      for (const auto& [bucket_name, values] : buckets) Append(&errors, values);
    }
    return Summarize(std::move(errors));
  }
  const auto kind_it = kinds.find(kind);
  if (kind_it == kinds.end()) return std::nullopt;
  if (bucket == kAll) {
    for (const auto& [bucket_name, values] : kind_it->second) Append(&errors, values);
    return Summarize(std::move(errors));
  }
  const auto bucket_it = kind_it->second.find(bucket);
  if (bucket_it == kind_it->second.end()) return std::nullopt;
  return Summarize(bucket_it->second);
}

}  // namespace skel::eval
