#pragma once
// Counts heap allocations made by the current thread between construction and count().
// The test binary replaces global operator new / delete (alloc_counter.cpp) to do it.

#include <cstddef>

namespace guff::test {

class AllocationCounter {
 public:
  AllocationCounter();
  ~AllocationCounter();
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;
  size_t count() const;

 private:
  size_t start_;
};

}  // namespace guff::test
