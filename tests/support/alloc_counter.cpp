#include "support/alloc_counter.h"

#include <cstdlib>
#include <new>

#if defined(__SANITIZE_ADDRESS__)
#define GUFF_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define GUFF_ASAN 1
#endif
#endif

namespace {
thread_local size_t t_allocations = 0;
thread_local size_t t_largest = 0;
thread_local int t_active = 0;

void count_one(size_t bytes) {
  if (t_active <= 0) return;
  ++t_allocations;
  if (bytes > t_largest) t_largest = bytes;
}
}  // namespace

#if defined(GUFF_ASAN)
// Under AddressSanitizer the runtime owns operator new/delete (replacing them would mix its
// allocator with ours); it calls these hooks on every allocation instead, operator new included.
// Declared here because GCC does not ship <sanitizer/allocator_interface.h>; both GCC's and clang's
// ASan runtimes export it.
extern "C" int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, size_t),
                                                         void (*free_hook)(const volatile void*));

namespace {
void malloc_hook(const volatile void*, size_t n) { count_one(n); }
void free_hook(const volatile void*) {}
[[maybe_unused]] const int kInstalled = __sanitizer_install_malloc_and_free_hooks(malloc_hook, free_hook);
}  // namespace

#else
// Everywhere else the test binary replaces the global allocation functions.
namespace {
void* counted_alloc(std::size_t n) {
  count_one(n);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* counted_aligned(std::size_t n, std::align_val_t al) {
  count_one(n);
  const std::size_t a = static_cast<std::size_t>(al);
  if (void* p = std::aligned_alloc(a, (n + a - 1) / a * a)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) { return counted_alloc(n); }
void* operator new[](std::size_t n) { return counted_alloc(n); }
void* operator new(std::size_t n, std::align_val_t a) { return counted_aligned(n, a); }
void* operator new[](std::size_t n, std::align_val_t a) { return counted_aligned(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
#endif

namespace guff::test {
AllocationCounter::AllocationCounter() : start_(t_allocations), outer_largest_(t_largest) {
  t_largest = 0;
  ++t_active;
}
AllocationCounter::~AllocationCounter() {
  --t_active;
  if (outer_largest_ > t_largest) t_largest = outer_largest_;
}
size_t AllocationCounter::count() const { return t_allocations - start_; }
size_t AllocationCounter::largest() const { return t_largest; }
}  // namespace guff::test
