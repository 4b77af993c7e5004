#include "processes/loop_timing.hpp"

#include <algorithm>
#include <cmath>

namespace hddservo {

ClockedWait controller_clocked_wait(const scenario::ScenarioSpec& spec, bool lockstep) {
  return {.enabled = !lockstep && spec.realtime.controller_wake_us.has_value(),
          .period_ns = scenario::wall_period_ns(spec),
          .wake_offset_ns = std::llround(spec.realtime.controller_wake_us.value_or(0.0) * 1e3)};
}

PeriodicClock::Tick tick_for_sample(PeriodicClock::Tick tick, int64_t sample,
                                    int64_t period_ns) noexcept {
  tick.intended_ns -= (tick.index - sample) * period_ns;
  tick.index = sample;
  return tick;
}

PeriodicClock::Tick lockstep_tick(int64_t last_published, int64_t now_ns) noexcept {
  PeriodicClock::Tick tick;
  tick.index = last_published + 1;
  tick.woke_ns = tick.intended_ns = now_ns;
  return tick;
}

int64_t refgen_poll_period_ns(const scenario::ScenarioSpec& spec, bool lockstep) {
  return lockstep ? 0
                  : scenario::wall_period_ns(spec) * std::max(1, spec.realtime.lead_samples / 8);
}

}  // namespace hddservo
