// Counting heap allocations in tests: "this scope allocates nothing" (DESIGN section 6).
//
// Linking tests/support/alloc_counter.cc into a test executable replaces the global operator
// new and delete (every form: plain, array, nothrow, aligned, sized) and, on glibc without
// sanitizers, also malloc, calloc, realloc, aligned_alloc, posix_memalign and memalign, which
// is where Eigen's own aligned_malloc ends up (Eigen does not use operator new for its dynamic
// storage). Each allocation bumps a counter of the calling thread; frees are not counted.
//
//   skel::testing::AllocationCounter counter;
//   ... code under test ...
//   EXPECT_EQ(counter.count(), 0);
#pragma once

#include <cstdint>

namespace skel::testing {

// Allocations made by the calling thread since it started.
std::uint64_t ThreadAllocationCount();

// True when malloc and friends are counted too (false under AddressSanitizer, which owns them;
// then only operator new is counted).
bool CountsMalloc();

// Counts the calling thread's heap allocations from construction on.
class AllocationCounter {
 public:
  AllocationCounter() : start_(ThreadAllocationCount()) {}
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;

  [[nodiscard]] std::uint64_t count() const { return ThreadAllocationCount() - start_; }
  void Restart() { start_ = ThreadAllocationCount(); }

 private:
  std::uint64_t start_;
};

}  // namespace skel::testing
