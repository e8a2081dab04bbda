// Error statistics of the evaluator: Euclidean position errors (mm) of each method, grouped by
// gap kind and gap-length bucket, summarised as count, RMSE, median, 95th percentile and max.
//
// Conventions:
//   - RMSE = sqrt(mean of e^2).
//   - Percentiles interpolate linearly between order statistics (Hyndman & Fan type 7, the
//     default of numpy.percentile, R's quantile and Excel's PERCENTILE.INC): for the sorted
//     values x_0 <= ... <= x_{n-1} and q in [0, 1], h = (n - 1) q and
//       P(q) = x_floor(h) + (h - floor(h)) (x_floor(h)+1 - x_floor(h)).
//     The median is P(0.5): the middle value for odd n, the mean of the two middle values for
//     even n ({3, 4} -> 3.5). The 95th percentile is P(0.95) ({3, 4} -> 3.95).
//   - Errors that are not finite (a method that produced NaN) are counted in `nonfinite` and
//     left out of every other figure, so that one bad sample neither hides nor poisons the rest.
//
// Offline code: every error is kept (the median and percentiles need them all).
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace skel::eval {

struct ErrorSummary {
  std::size_t count = 0;      // finite errors
  std::size_t nonfinite = 0;  // NaN or infinite errors, not in the figures below
  double rmse = 0.0;          // mm; NaN when count == 0, as are the others
  double median = 0.0;
  double p95 = 0.0;
  double max = 0.0;
};

// Percentile q in [0, 1] of ascending `sorted` values, by the convention above. NaN when empty.
// Throws std::invalid_argument for q outside [0, 1].
double Percentile(const std::vector<double>& sorted, double q);

// Summary of any errors, in any order.
ErrorSummary Summarize(std::vector<double> errors_mm);

// The name that stands for "every kind" or "every bucket" in ErrorKey.
inline constexpr std::string_view kAll = "all";

struct ErrorKey {
  std::string method;  // e.g. "solver", "hold", "linear", "spline"
  std::string kind;    // "single", "pair", "segment" (ToString(GapKind)), or kAll
  std::string bucket;  // "0.1-0.5s" ... (LengthBucketLabel), or kAll

  friend bool operator==(const ErrorKey&, const ErrorKey&) = default;
};

struct ErrorRow {
  ErrorKey key;
  ErrorSummary summary;
};

// Accumulates errors by (method, kind, bucket) and reports them with two aggregates per method:
// (method, kind, "all") over all buckets of a kind, and (method, "all", "all") over everything.
class ErrorStats {
 public:
  // Throws std::invalid_argument for a negative error, an empty name, or a kind or bucket that is
  // kAll (aggregates are computed, not added).
  void Add(std::string_view method, std::string_view kind, std::string_view bucket,
           double error_mm);

  // Every row that has at least one error (finite or not), in print order:
  //   methods in the order they were first added; within a method, kinds in the order single,
  //   pair, segment, then any other kind alphabetically, then kAll; within a kind, buckets by
  //   length (kShorterThanBuckets, the kLengthBuckets in order, kLongerThanBuckets), then any
  //   other label alphabetically, then kAll.
  // The order depends only on which keys were added and the order of the methods' first errors.
  [[nodiscard]] std::vector<ErrorRow> Rows() const;

  // The summary of one row of Rows() (the two aggregates included); nullopt for a key Rows()
  // would not print (nothing added under it, or kind kAll with a bucket other than kAll).
  [[nodiscard]] std::optional<ErrorSummary> Find(std::string_view method, std::string_view kind,
                                                 std::string_view bucket) const;

  [[nodiscard]] const std::vector<std::string>& methods() const { return methods_; }

 private:
  // Per method: kind -> bucket -> errors. The maps' order is irrelevant; Rows() sorts.
  using Buckets = std::map<std::string, std::vector<double>, std::less<>>;
  using Kinds = std::map<std::string, Buckets, std::less<>>;

  std::vector<std::string> methods_;  // first-added order
  std::map<std::string, Kinds, std::less<>> errors_;
};

}  // namespace skel::eval
