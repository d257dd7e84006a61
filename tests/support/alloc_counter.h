#pragma once
// Counts heap allocations made by the current thread between construction and count(), and
// records the largest single one (largest(), in bytes). The test binary replaces global operator
// new / delete (alloc_counter.cpp) to do it; under AddressSanitizer its malloc hook does.
// Counters nest: an outer counter also sees what an inner one saw.

#include <cstddef>

namespace guff::test {

class AllocationCounter {
 public:
  AllocationCounter();
  ~AllocationCounter();
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;
  size_t count() const;
  // The largest single allocation (bytes requested) since construction; 0 when there was none.
  size_t largest() const;

 private:
  size_t start_;
  size_t outer_largest_;  // the enclosing counter's record, restored (max) on destruction
};

}  // namespace guff::test
