// GUFF_ASSERT under the build's policy. The test build compiles with "throw" (cmake/GuffOptions.cmake
// picks it when the tests are built), so a broken contract is an exception a test can catch; the
// abort and off policies are tested in their own translation units (assert_abort_test.cpp,
// assert_off_test.cpp), which choose the policy before including the header.
#include "guff/base/assert.h"

#include <gtest/gtest.h>

#include <string>
#include <type_traits>

#include "guff/base/thread_pool.h"

namespace guff::test {
namespace {

static_assert(std::is_base_of_v<std::logic_error, AssertionError>);

#if GUFF_ASSERT_MODE == 2

int checked_divide(int a, int b) {
  GUFF_ASSERT(b != 0);
  return a / b;
}

TEST(GuffAssert, ViolatedAssertThrowsWithTheConditionFileAndLine) {
  EXPECT_EQ(checked_divide(6, 3), 2);  // a kept contract costs nothing
  try {
    checked_divide(1, 0);
    FAIL() << "no exception";
  } catch (const AssertionError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("GUFF_ASSERT(b != 0) failed"), std::string::npos) << what;
    EXPECT_NE(what.find("assert_test.cpp:"), std::string::npos) << what;  // file:line of the assert
  }
  // It is a std::logic_error: code that reports logic errors sees it as one.
  EXPECT_THROW(checked_divide(1, 0), std::logic_error);
}

TEST(GuffAssert, EvaluatesTheConditionOnceAndAcceptsCommas) {
  int calls = 0;
  const auto count = [&calls] { return ++calls > 0; };
  GUFF_ASSERT(count());
  EXPECT_EQ(calls, 1);
  GUFF_ASSERT(std::is_same_v<int, int>);  // a comma inside the condition
  EXPECT_THROW(GUFF_ASSERT(std::is_same_v<int, long>), AssertionError);
}

// Running a pool's job from inside one of its own tasks would deadlock (the workers are busy
// running the caller) or overwrite the running job: the pool asserts instead. A one-thread pool
// runs every task on the caller, so the exception comes back to the test.
TEST(GuffAssert, ThreadPoolEnteredFromItsOwnTaskIsABrokenContract) {
  ThreadPool pool(1);
  struct Ctx {
    ThreadPool* pool;
    std::string what;
    int ran = 0;
  } ctx{&pool, {}, 0};
  const auto nested = [](void* c, int, int) {
    auto* x = static_cast<Ctx*>(c);
    ++x->ran;
    x->pool->run(
        2, [](void*, int, int) {}, nullptr);
  };
  try {
    pool.run(2, nested, &ctx);
  } catch (const AssertionError& e) {
    ctx.what = e.what();
  }
  EXPECT_EQ(ctx.ran, 1);
  EXPECT_NE(ctx.what.find("GUFF_ASSERT(t_running != this) failed"), std::string::npos) << ctx.what;
  ctx.what.clear();
  try {
    pool.run_each([](int, void* c) { static_cast<Ctx*>(c)->pool->run_each([](int, void*) {}, nullptr); }, &ctx);
  } catch (const AssertionError& e) {
    ctx.what = e.what();
  }
  EXPECT_NE(ctx.what.find("t_running != this"), std::string::npos) << ctx.what;
  // The pool is still usable afterwards, and another pool may be run from a task.
  ThreadPool other(1);
  ctx.pool = &other;
  ctx.ran = 0;
  pool.run(
      2,
      [](void* c, int, int) {
        auto* x = static_cast<Ctx*>(c);
        ++x->ran;
        x->pool->run(
            1, [](void*, int, int) {}, nullptr);
      },
      &ctx);
  EXPECT_EQ(ctx.ran, 2);
}

#else

TEST(GuffAssert, ViolatedAssertThrowsWithTheConditionFileAndLine) {
  GTEST_SKIP() << "this build's GUFF_ASSERT_POLICY is not throw";
}

#endif

}  // namespace
}  // namespace guff::test
