// TickCostEstimator on measurements given by hand (no clock), and the World's own measurement:
// after ticks with characters, the type is measured and the prediction grows with the count.
#include "guff/world/tick_cost.h"

#include <gtest/gtest.h>

#include <array>

#include "guff/world/world.h"
#include "support/alloc_counter.h"
#include "world/soldier.h"

namespace guff::test {
namespace {

using world::TickCostEstimator;
using world::TypeTickCost;

TEST(TickCost, ApportionsTheWallTimeByBusyTime) {
  TickCostEstimator e(2);
  // 1000 ns of wall time; type 0 was busy 600 ns for 3 characters, type 1 400 ns for 2.
  const std::array<TypeTickCost, 2> tick{TypeTickCost{3, 600}, TypeTickCost{2, 400}};
  e.observe(1000, tick);
  EXPECT_DOUBLE_EQ(e.per_character_ns(0), 200.0);
  EXPECT_DOUBLE_EQ(e.per_character_ns(1), 200.0);
  EXPECT_EQ(e.ticks(), 1u);
  // Two threads: 1000 ns of wall time, 1800 ns busy in all: the wall time is what is shared out.
  TickCostEstimator two(1);
  const std::array<TypeTickCost, 1> parallel{TypeTickCost{10, 1800}};
  two.observe(1000, parallel);
  EXPECT_DOUBLE_EQ(two.per_character_ns(0), 100.0);
}

TEST(TickCost, MeanOfTheFirstTicksThenAMovingAverage) {
  TickCostEstimator::Options o;
  o.warmup_ticks = 4;
  o.smoothing = 0.5;
  TickCostEstimator e(o, 1);
  for (int64_t wall : {100, 200, 300, 400}) {
    const std::array<TypeTickCost, 1> t{TypeTickCost{1, wall}};
    e.observe(wall, t);
  }
  EXPECT_DOUBLE_EQ(e.per_character_ns(0), 250.0);  // (100 + 200 + 300 + 400) / 4
  const std::array<TypeTickCost, 1> t{TypeTickCost{1, 50}};
  e.observe(50, t);
  EXPECT_DOUBLE_EQ(e.per_character_ns(0), 150.0);  // 250 + 0.5 * (50 - 250)
}

TEST(TickCost, OneSlowTickMovesTheEstimateALittle) {
  TickCostEstimator e(1);  // smoothing 0.05, outliers capped at 4x
  const std::array<TypeTickCost, 1> steady{TypeTickCost{100, 100000}};
  for (int i = 0; i < 20; ++i) e.observe(100000, steady);
  EXPECT_DOUBLE_EQ(e.per_character_ns(0), 1000.0);
  // A tick 100 times as long (the machine preempted the world): counted as 4x, weighted 0.05.
  const std::array<TypeTickCost, 1> stall{TypeTickCost{100, 100000}};
  e.observe(10000000, stall);
  EXPECT_DOUBLE_EQ(e.per_character_ns(0), 1000.0 + 0.05 * (4000.0 - 1000.0));
  // A lasting change is followed: many ticks at twice the cost bring the estimate near 2000.
  const std::array<TypeTickCost, 1> doubled{TypeTickCost{100, 200000}};
  for (int i = 0; i < 200; ++i) e.observe(200000, doubled);
  EXPECT_NEAR(e.per_character_ns(0), 2000.0, 1.0);
}

TEST(TickCost, EmptyTypesAndTicksTeachNothing) {
  TickCostEstimator e(2);
  const std::array<TypeTickCost, 2> empty{TypeTickCost{0, 0}, TypeTickCost{0, 0}};
  e.observe(5000, empty);
  EXPECT_EQ(e.ticks(), 0u);
  EXPECT_FALSE(e.measured(0));
  EXPECT_EQ(e.estimate_ns(0), 0.0);  // nothing measured: no estimate at all
  const std::array<TypeTickCost, 2> one{TypeTickCost{4, 800}, TypeTickCost{0, 0}};
  e.observe(800, one);
  EXPECT_TRUE(e.measured(0));
  EXPECT_FALSE(e.measured(1));
  EXPECT_DOUBLE_EQ(e.per_character_ns(1), 0.0);
  // A type never measured is estimated as the costliest measured one.
  EXPECT_DOUBLE_EQ(e.estimate_ns(1), 200.0);
  const std::array<size_t, 2> counts{10, 5};
  EXPECT_DOUBLE_EQ(e.predicted_ns(counts), 15 * 200.0);
  // Out of range: nothing.
  EXPECT_DOUBLE_EQ(e.per_character_ns(7), 0.0);
  EXPECT_FALSE(e.measured(7));
}

TEST(TickCost, TheWorldMeasuresItsTicksWithoutAllocating) {
  ThreadPool pool(2);
  world::World w({}, &pool);
  ASSERT_TRUE(w.add_type(soldier_type()).ok());
  EXPECT_FALSE(w.cost_estimate().measured(0));
  for (int i = 0; i < 64; ++i) {
    world::SpawnParams p;
    p.position = Vec3(float(i % 8) * 150.0f, float(i / 8) * 150.0f, 0.0f);
    ASSERT_TRUE(w.spawn("soldier", p).ok());
  }
  w.tick(1.0 / 60.0);  // warm-up
  {
    AllocationCounter counter;
    for (int i = 0; i < 30; ++i) w.tick(1.0 / 60.0);
    EXPECT_EQ(counter.count(), 0u);
  }
  ASSERT_EQ(w.last_tick_costs().size(), 1u);
  EXPECT_EQ(w.last_tick_costs()[0].characters, 64u);
  EXPECT_GT(w.last_tick_costs()[0].busy_ns, 0);
  EXPECT_EQ(w.cost_estimate().ticks(), 31u);
  EXPECT_TRUE(w.cost_estimate().measured(0));
  const double each = w.cost_estimate().per_character_ns(0);
  EXPECT_GT(each, 0.0);
  EXPECT_EQ(w.num_characters(0), 64u);
  EXPECT_EQ(w.num_characters(1), 0u);
  const std::array<size_t, 1> more{128};
  EXPECT_DOUBLE_EQ(w.cost_estimate().predicted_ns(more), 128 * each);
  // A world with no characters measures nothing (and keeps what it knew).
  world::World idle({}, &pool);
  ASSERT_TRUE(idle.add_type(soldier_type()).ok());
  for (int i = 0; i < 5; ++i) idle.tick(1.0 / 60.0);
  EXPECT_EQ(idle.cost_estimate().ticks(), 0u);
  EXPECT_FALSE(idle.cost_estimate().measured(0));
}

}  // namespace
}  // namespace guff::test
