// The allocation counter must see what it claims to see, or "zero allocations" proves nothing.
#include "tests/support/alloc_counter.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cstdlib>
#include <memory>
#include <vector>

namespace skel::testing {
namespace {

// Escapes a pointer so that the compiler cannot elide the allocation.
void* volatile g_sink = nullptr;

TEST(AllocationCounterTest, CountsOperatorNew) {
  AllocationCounter counter;
  EXPECT_EQ(counter.count(), 0U);
  int* one = new int(7);
  g_sink = one;
  EXPECT_EQ(counter.count(), 1U);
  delete one;
  int* many = new int[100];
  g_sink = many;
  delete[] many;
  EXPECT_EQ(counter.count(), 2U);
  std::vector<double> values;
  values.reserve(64);
  g_sink = values.data();
  EXPECT_EQ(counter.count(), 3U);
}

TEST(AllocationCounterTest, CountsMallocAndEigen) {
  if (!CountsMalloc()) GTEST_SKIP() << "malloc is not counted in this build (sanitizer)";
  AllocationCounter counter;
  void* raw = std::malloc(32);
  g_sink = raw;
  std::free(raw);
  EXPECT_EQ(counter.count(), 1U);
  Eigen::VectorXd dynamic(100);  // Eigen's aligned_malloc, not operator new
  g_sink = dynamic.data();
  EXPECT_EQ(counter.count(), 2U);
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 8, 1> bounded(5);  // inline storage
  g_sink = bounded.data();
  EXPECT_EQ(counter.count(), 2U);
}

TEST(AllocationCounterTest, FreesAreNotCountedAndRestartWorks) {
  auto owned = std::make_unique<double>(1.0);
  AllocationCounter counter;
  owned.reset();
  EXPECT_EQ(counter.count(), 0U);
  owned = std::make_unique<double>(2.0);
  EXPECT_EQ(counter.count(), 1U);
  counter.Restart();
  EXPECT_EQ(counter.count(), 0U);
}

}  // namespace
}  // namespace skel::testing
