// GUFF_ASSERT under the abort policy (the product's): prints file:line and the condition, then
// aborts. This translation unit chooses the policy itself, before the header is included.
// clang-format off
#undef GUFF_ASSERT_POLICY
#define GUFF_ASSERT_POLICY abort
#include "guff/base/assert.h"
// clang-format on

#include <gtest/gtest.h>

namespace guff::test {
namespace {

static_assert(GUFF_ASSERT_MODE == 1);

void must_be_positive(int v) { GUFF_ASSERT(v > 0); }

TEST(GuffAssertDeathTest, AbortPolicyPrintsTheConditionAndAborts) {
  must_be_positive(1);
  EXPECT_DEATH(must_be_positive(-1), "assert_abort_test.cpp:[0-9]+: GUFF_ASSERT\\(v > 0\\) failed");
}

}  // namespace
}  // namespace guff::test
