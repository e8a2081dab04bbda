#include "core/eval/error_stats.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace skel::eval {
namespace {

constexpr double kTight = 1e-12;

TEST(Summarize, TwoValues) {
  const ErrorSummary s = Summarize({4.0, 3.0});
  EXPECT_EQ(s.count, 2U);
  EXPECT_EQ(s.nonfinite, 0U);
  EXPECT_NEAR(s.rmse, std::sqrt(12.5), kTight);
  EXPECT_NEAR(s.median, 3.5, kTight);  // mean of the two middle values
  EXPECT_NEAR(s.p95, 3.95, kTight);    // h = 0.95: 3 + 0.95 (4 - 3)
  EXPECT_EQ(s.max, 4.0);
}

TEST(Summarize, OddCountSingleValueAndEmpty) {
  const ErrorSummary odd = Summarize({5.0, 1.0, 3.0});
  EXPECT_EQ(odd.median, 3.0);
  EXPECT_NEAR(odd.rmse, std::sqrt(35.0 / 3.0), kTight);
  EXPECT_NEAR(odd.p95, 3.0 + 0.9 * 2.0, kTight);  // h = 1.9
  const ErrorSummary one = Summarize({2.5});
  EXPECT_EQ(one.count, 1U);
  EXPECT_EQ(one.rmse, 2.5);
  EXPECT_EQ(one.median, 2.5);
  EXPECT_EQ(one.p95, 2.5);
  EXPECT_EQ(one.max, 2.5);
  const ErrorSummary none = Summarize({});
  EXPECT_EQ(none.count, 0U);
  EXPECT_TRUE(std::isnan(none.rmse));
  EXPECT_TRUE(std::isnan(none.median));
  EXPECT_TRUE(std::isnan(none.p95));
  EXPECT_TRUE(std::isnan(none.max));
}

TEST(Summarize, PercentilesOfOneToHundredInAnyOrder) {
  std::vector<double> values;
  for (int i = 1; i <= 100; ++i) values.push_back(i);
  std::mt19937_64 rng(17);
  std::shuffle(values.begin(), values.end(), rng);
  const ErrorSummary s = Summarize(values);
  EXPECT_NEAR(s.median, 50.5, kTight);
  EXPECT_NEAR(s.p95, 95.05, 1e-9);  // h = 99 * 0.95 = 94.05: x_94 = 95, x_95 = 96
  EXPECT_EQ(s.max, 100.0);
  EXPECT_NEAR(s.rmse, std::sqrt(101.0 * 201.0 / 6.0), 1e-9);  // mean of i^2 = (n+1)(2n+1)/6
}

TEST(Percentile, EndsAndRange) {
  const std::vector<double> sorted = {1.0, 2.0, 4.0, 8.0};
  EXPECT_EQ(Percentile(sorted, 0.0), 1.0);
  EXPECT_EQ(Percentile(sorted, 1.0), 8.0);
  EXPECT_NEAR(Percentile(sorted, 0.5), 3.0, kTight);
  EXPECT_NEAR(Percentile(sorted, 0.25), 1.75, kTight);  // h = 0.75
  EXPECT_THROW(Percentile(sorted, 1.5), std::invalid_argument);
  EXPECT_THROW(Percentile(sorted, -0.1), std::invalid_argument);
  EXPECT_TRUE(std::isnan(Percentile({}, 0.5)));
}

TEST(Summarize, NonFiniteErrorsAreCountedApart) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const ErrorSummary s = Summarize({3.0, nan, 4.0, inf});
  EXPECT_EQ(s.count, 2U);
  EXPECT_EQ(s.nonfinite, 2U);
  EXPECT_NEAR(s.rmse, std::sqrt(12.5), kTight);
  EXPECT_EQ(s.max, 4.0);
}

TEST(ErrorStats, RowsAggregatesAndOrder) {
  ErrorStats stats;
  // Added out of print order on purpose; methods keep their first-added order.
  stats.Add("solver", "segment", "2-4s", 10.0);
  stats.Add("solver", "single", "0.5-1s", 2.0);
  stats.Add("solver", "single", "0.1-0.5s", 1.0);
  stats.Add("solver", "single", "0.1-0.5s", 3.0);
  stats.Add("linear", "pair", "1-2s", 6.0);
  stats.Add("solver", "custom", "1-2s", 7.0);
  stats.Add("solver", "segment", "<0.1s", 5.0);
  stats.Add("linear", "pair", "1-2s", 8.0);

  const std::vector<ErrorRow> rows = stats.Rows();
  std::vector<std::string> order;
  for (const ErrorRow& row : rows) {
    order.push_back(row.key.method + "/" + row.key.kind + "/" + row.key.bucket);
  }
  const std::vector<std::string> expected = {
      "solver/single/0.1-0.5s", "solver/single/0.5-1s", "solver/single/all",
      "solver/segment/<0.1s",   "solver/segment/2-4s",  "solver/segment/all",
      "solver/custom/1-2s",     "solver/custom/all",    "solver/all/all",
      "linear/pair/1-2s",       "linear/pair/all",      "linear/all/all"};
  EXPECT_EQ(order, expected);
  EXPECT_EQ(stats.methods(), (std::vector<std::string>{"solver", "linear"}));

  const auto find = [&](const char* m, const char* k, const char* b) {
    const auto s = stats.Find(m, k, b);
    EXPECT_TRUE(s.has_value()) << m << "/" << k << "/" << b;
    return s.value_or(ErrorSummary{});
  };
  const ErrorSummary single_short = find("solver", "single", "0.1-0.5s");
  EXPECT_EQ(single_short.count, 2U);
  EXPECT_NEAR(single_short.rmse, std::sqrt(5.0), kTight);
  EXPECT_NEAR(single_short.median, 2.0, kTight);
  const ErrorSummary single_all = find("solver", "single", "all");
  EXPECT_EQ(single_all.count, 3U);
  EXPECT_NEAR(single_all.median, 2.0, kTight);
  EXPECT_NEAR(single_all.rmse, std::sqrt(14.0 / 3.0), kTight);
  const ErrorSummary solver_all = find("solver", "all", "all");
  EXPECT_EQ(solver_all.count, 6U);  // 10, 2, 1, 3, 7, 5
  EXPECT_NEAR(solver_all.median, 4.0, kTight);
  EXPECT_NEAR(solver_all.p95, 9.25, kTight);  // h = 4.75: 7 + 0.75 (10 - 7)
  EXPECT_EQ(solver_all.max, 10.0);
  const ErrorSummary linear_all = find("linear", "all", "all");
  EXPECT_NEAR(linear_all.rmse, std::sqrt(50.0), kTight);

  // Rows and Find agree on every row.
  for (const ErrorRow& row : rows) {
    const auto s = stats.Find(row.key.method, row.key.kind, row.key.bucket);
    ASSERT_TRUE(s.has_value());
    EXPECT_EQ(s->count, row.summary.count);
    EXPECT_EQ(s->rmse, row.summary.rmse);
    EXPECT_EQ(s->p95, row.summary.p95);
  }
  EXPECT_FALSE(stats.Find("hold", "all", "all"));
  EXPECT_FALSE(stats.Find("solver", "pair", "all"));
  EXPECT_FALSE(stats.Find("solver", "single", "2-4s"));
  EXPECT_FALSE(stats.Find("solver", "all", "1-2s"));
}

TEST(ErrorStats, OrderDoesNotDependOnTheOrderOfErrorsWithinAMethod) {
  ErrorStats a, b;
  a.Add("m", "pair", "1-2s", 1.0);
  a.Add("m", "single", "2-4s", 2.0);
  a.Add("m", "single", "0.1-0.5s", 3.0);
  b.Add("m", "single", "0.1-0.5s", 3.0);
  b.Add("m", "single", "2-4s", 2.0);
  b.Add("m", "pair", "1-2s", 1.0);
  const auto ra = a.Rows(), rb = b.Rows();
  ASSERT_EQ(ra.size(), rb.size());
  for (std::size_t i = 0; i < ra.size(); ++i) {
    EXPECT_EQ(ra[i].key, rb[i].key) << i;
    EXPECT_EQ(ra[i].summary.rmse, rb[i].summary.rmse) << i;
  }
}

TEST(ErrorStats, NonFiniteErrorsReachTheRows) {
  ErrorStats stats;
  stats.Add("m", "single", "1-2s", std::numeric_limits<double>::quiet_NaN());
  stats.Add("m", "single", "1-2s", 1.0);
  const auto s = stats.Find("m", "all", "all");
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->count, 1U);
  EXPECT_EQ(s->nonfinite, 1U);
  EXPECT_EQ(s->rmse, 1.0);
}

TEST(ErrorStats, RejectsBadInput) {
  ErrorStats stats;
  EXPECT_THROW(stats.Add("m", "single", "1-2s", -1.0), std::invalid_argument);
  EXPECT_THROW(stats.Add("", "single", "1-2s", 1.0), std::invalid_argument);
  EXPECT_THROW(stats.Add("m", "all", "1-2s", 1.0), std::invalid_argument);
  EXPECT_THROW(stats.Add("m", "single", "all", 1.0), std::invalid_argument);
  EXPECT_TRUE(stats.Rows().empty());
  EXPECT_TRUE(stats.methods().empty());
}

}  // namespace
}  // namespace skel::eval
