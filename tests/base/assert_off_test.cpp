// GUFF_ASSERT under the off policy: the condition is compiled away, never evaluated. This
// translation unit chooses the policy itself, before the header is included.
// clang-format off
#undef GUFF_ASSERT_POLICY
#define GUFF_ASSERT_POLICY off
#include "guff/base/assert.h"
// clang-format on

#include <gtest/gtest.h>

namespace guff::test {
namespace {

static_assert(GUFF_ASSERT_MODE == 3);

TEST(GuffAssert, OffPolicyDoesNotEvaluateTheCondition) {
  int calls = 0;
  const auto fails = [&calls] { return ++calls < 0; };
  GUFF_ASSERT(fails());  // false, but never called: no abort, no throw
  EXPECT_EQ(calls, 0);
}

}  // namespace
}  // namespace guff::test
