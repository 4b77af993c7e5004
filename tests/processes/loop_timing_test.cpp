// The loop processes' timing rules (processes/loop_timing.hpp) on given numbers: the clocked
// controller's wake and poll deadlines, the plant's tick remapped onto its sample, the lockstep
// tick, the refgen's poll.
#include "processes/loop_timing.hpp"

#include <gtest/gtest.h>

namespace hddservo {
namespace {

const std::string kDemo = std::string(HDD_SOURCE_DIR) + "/config/scenarios/demo.yaml";

TEST(ClockedWait, WakesAtTheNextSampleTimePlusItsOffsetAndPollsUntilTenMicrosecondsAfterIt) {
  const ClockedWait w{.enabled = true, .period_ns = 37'879, .wake_offset_ns = -5'000};
  EXPECT_EQ(w.next_sample_ns(1'000'000), 1'037'879);
  EXPECT_EQ(w.wake_ns(1'000'000), 1'032'879);        // t_{k+1} - 5 us
  EXPECT_EQ(w.poll_until_ns(1'000'000), 1'047'879);  // t_{k+1} + kClockedPollAfterNs
  EXPECT_EQ(kClockedPollAfterNs, 10'000);
}

TEST(ClockedWait, TheScenarioSetsItOnlyWithControllerWakeUsAndNeverInLockstep) {
  scenario::Overrides slower;
  slower.time_scale = 2.0;
  scenario::ScenarioSpec spec = scenario::load_scenario(kDemo, slower);
  EXPECT_FALSE(
      controller_clocked_wait(spec, false).enabled);  // demo.yaml has no controller_wake_us
  spec.realtime.controller_wake_us = -2.4996;
  const ClockedWait w = controller_clocked_wait(spec, false);
  EXPECT_TRUE(w.enabled);
  EXPECT_EQ(w.wake_offset_ns, -2'500);  // rounded to the nanosecond
  EXPECT_EQ(w.period_ns, std::llround(spec.sample_time_s * 2.0 * 1e9));  // T' = T x time_scale
  EXPECT_FALSE(controller_clocked_wait(spec, true).enabled);
}

TEST(PlantTick, AnOverrunPastTheEndIsTheLastSampleWithItsOwnIntendedTime) {
  PeriodicClock::Tick tick{.index = 105,
                           .intended_ns = 1'000 + 105 * 40'000,
                           .woke_ns = 5'300'000,
                           .skipped = 3,
                           .late_ns = 77};
  const PeriodicClock::Tick t = tick_for_sample(tick, 99, 40'000);
  EXPECT_EQ(t.index, 99);
  EXPECT_EQ(t.intended_ns, 1'000 + 99 * 40'000);  // t_0 + k T'
  EXPECT_EQ(t.woke_ns, 5'300'000);
  EXPECT_EQ(t.skipped, 3);
  EXPECT_EQ(t.late_ns, 77);
  EXPECT_EQ(tick_for_sample(tick, 105, 40'000).intended_ns,
            tick.intended_ns);  // in the run: unchanged
}

TEST(PlantTick, ALockstepTickIsTheSampleAfterTheLastOnePublishedAtNow) {
  const PeriodicClock::Tick t = lockstep_tick(41, 123'456);
  EXPECT_EQ(t.index, 42);
  EXPECT_EQ(t.intended_ns, 123'456);
  EXPECT_EQ(t.woke_ns, 123'456);
  EXPECT_EQ(t.late_ns, 0);
  EXPECT_EQ(lockstep_tick(-1, 5).index, 0);  // before any: sample 0
}

TEST(RefgenPoll, PollsEveryEighthOfTheLeadAtLeastEveryPeriodAndNotInLockstep) {
  scenario::ScenarioSpec spec = scenario::load_scenario(kDemo);
  const int64_t period = scenario::wall_period_ns(spec);
  spec.realtime.lead_samples = 64;
  EXPECT_EQ(refgen_poll_period_ns(spec, false), 8 * period);
  spec.realtime.lead_samples = 20;
  EXPECT_EQ(refgen_poll_period_ns(spec, false), 2 * period);  // 20 / 8 = 2 periods
  spec.realtime.lead_samples = 4;
  EXPECT_EQ(refgen_poll_period_ns(spec, false), period);
  EXPECT_EQ(refgen_poll_period_ns(spec, true), 0);
}

}  // namespace
}  // namespace hddservo
