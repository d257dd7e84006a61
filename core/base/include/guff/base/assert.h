#pragma once
// GUFF_ASSERT(condition): a contract the code relies on, checked with a policy fixed at compile
// time (docs/design.md "Errors"). For broken invariants only — a slot table out of step with its
// pools, a pose block past its arena, a thread pool entered from its own task —, never for user
// input, which keeps returning Result / bool.
//
// The policy is the definition GUFF_ASSERT_POLICY (CMake option GUFF_ASSERT_POLICY, applied to
// every target of a build tree through guff_options):
//   abort  prints "file:line: GUFF_ASSERT(condition) failed" to stderr and calls std::abort()
//          (the default, and the product's);
//   throw  throws guff::AssertionError (a std::logic_error) whose what() is that same text, so a
//          test can check that a broken contract is caught (the test build's policy);
//   off    compiles the condition away: it is not evaluated (it must still compile).
// One build tree uses one policy (a library's private inline code must expand GUFF_ASSERT the same
// way in every translation unit). Only the macro depends on the policy, and Guff uses it in .cpp
// files and private headers only, so a program linking the libraries may pick its own.

#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#ifndef GUFF_ASSERT_POLICY
#define GUFF_ASSERT_POLICY abort
#endif

#define GUFF_ASSERT_POLICY_abort_ 1
#define GUFF_ASSERT_POLICY_throw_ 2
#define GUFF_ASSERT_POLICY_off_ 3
#define GUFF_ASSERT_PASTE_(a, b) a##b##_
#define GUFF_ASSERT_PASTE(a, b) GUFF_ASSERT_PASTE_(a, b)
#define GUFF_ASSERT_MODE GUFF_ASSERT_PASTE(GUFF_ASSERT_POLICY_, GUFF_ASSERT_POLICY)

#if GUFF_ASSERT_MODE != 1 && GUFF_ASSERT_MODE != 2 && GUFF_ASSERT_MODE != 3
#error "GUFF_ASSERT_POLICY must be abort, throw or off"
#endif

namespace guff {

// What a violated GUFF_ASSERT throws under the throw policy.
class AssertionError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

namespace detail {

inline std::string assert_message(const char* condition, const char* file, int line) {
  return std::string(file) + ":" + std::to_string(line) + ": GUFF_ASSERT(" + condition + ") failed";
}
// The failure paths (cold, never return). Both always exist and neither depends on the policy, so
// translation units compiled with different policies share them without breaking the ODR.
[[noreturn, gnu::cold, gnu::noinline]] inline void assert_throw(const char* condition, const char* file, int line) {
  throw AssertionError(assert_message(condition, file, line));
}
[[noreturn, gnu::cold, gnu::noinline]] inline void assert_abort(const char* condition, const char* file, int line) {
  std::fprintf(stderr, "%s\n", assert_message(condition, file, line).c_str());
  std::fflush(stderr);
  std::abort();
}

}  // namespace detail
}  // namespace guff

#if GUFF_ASSERT_MODE == 3
// sizeof: the condition is type-checked but never evaluated. (Variadic, so a condition may hold
// commas, e.g. template arguments.)
#define GUFF_ASSERT(...) static_cast<void>(sizeof(static_cast<bool>(__VA_ARGS__)))
#elif GUFF_ASSERT_MODE == 2
#define GUFF_ASSERT(...)                                 \
  (static_cast<bool>(__VA_ARGS__) ? static_cast<void>(0) \
                                  : ::guff::detail::assert_throw(#__VA_ARGS__, __FILE__, __LINE__))
#else
#define GUFF_ASSERT(...)                                 \
  (static_cast<bool>(__VA_ARGS__) ? static_cast<void>(0) \
                                  : ::guff::detail::assert_abort(#__VA_ARGS__, __FILE__, __LINE__))
#endif
