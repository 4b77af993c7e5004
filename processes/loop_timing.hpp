#pragma once
// The timing rules of the loop processes that are not a node's (the nodes take time as an
// argument): how a clocked controller waits for its next sample, how long a lockstep loop waits for
// its peer, which sample a plant tick stands for, and how often a clocked refgen polls. The
// arithmetic is here, on given numbers (tested in tests/processes); the waits call the clock and
// the transport.
#include <algorithm>
#include <cstdint>

#include "common/rt_loop.hpp"
#include "scenario/scenario.hpp"
#include "transport/loop_transport.hpp"
#include "transport/process.hpp"

namespace hddservo {

// How long after t_{k+1} a clocked controller polls for y_{k+1} before it blocks: the plant, waking
// early, had it out 4 to 9 us after t_{k+1} (its exec p50 in the clocked 26.4 kHz launches of
// 2026-12-16).
inline constexpr int64_t kClockedPollAfterNs = 10'000;

// The controller's clocked wait (realtime.controller_wake_us set; README "Wake-up strategy"): after
// answering y_k, taken at t_k, sleep until t_{k+1} + W, poll for y_{k+1} until t_{k+1} +
// kClockedPollAfterNs, then fall back on the transport's blocking wait. The answer to y_{k+1} is
// due by t_{k+2}, a whole period later, so the controller need not be woken by the plant's publish:
// that cross-CPU wake-up (20 to 60 us on this VM, and a futex syscall in the plant's tick) is what
// missed 37 % of the samples at 26.4 kHz. The poll is bounded by kClockedPollAfterNs - W per
// period.
struct ClockedWait {
  bool enabled = false;
  int64_t period_ns = 0;       // T' [ns]
  int64_t wake_offset_ns = 0;  // W [ns] (negative: before t_{k+1})
  int64_t poll_after_ns = kClockedPollAfterNs;

  int64_t next_sample_ns(int64_t t_sample_ns) const noexcept {
    return t_sample_ns + period_ns;
  }  // t_{k+1}
  int64_t wake_ns(int64_t t_sample_ns) const noexcept {
    return next_sample_ns(t_sample_ns) + wake_offset_ns;
  }
  int64_t poll_until_ns(int64_t t_sample_ns) const noexcept {
    return next_sample_ns(t_sample_ns) + poll_after_ns;
  }

  // After answering the sample taken at t_sample_ns: sleep, then dispatch `bus` until has_input()
  // or the poll ends. Nothing when not enabled. Real-time safe.
  template <typename HasInput>
  void wait(int64_t t_sample_ns, transport::LoopTransport& bus, HasInput has_input) const noexcept {
    if (!enabled) return;
    sleep_until_ns(wake_ns(t_sample_ns));
    const int64_t until = poll_until_ns(t_sample_ns);
    while (!has_input() && !g_stop_requested && monotonic_ns() < until) bus.dispatch(0);
  }
};
// The scenario's clocked wait: enabled when realtime.controller_wake_us is set and the run is not
// lockstep.
ClockedWait controller_clocked_wait(const scenario::ScenarioSpec& spec, bool lockstep);

// A lockstep loop's wait for its peer (the plant for the control answering its last sample, the
// controller for r_k): 5 s, after which a stalled peer is an error, not a miss.
inline constexpr int64_t kLockstepGiveUpNs = 5'000'000'000;
// Dispatches `bus` (100 ms at a time) until ready(), a stop request or kLockstepGiveUpNs; returns
// ready().
template <typename Ready>
bool lockstep_wait(transport::LoopTransport& bus, Ready ready) noexcept {
  const int64_t give_up = monotonic_ns() + kLockstepGiveUpNs;
  while (!ready() && !g_stop_requested && monotonic_ns() < give_up) bus.dispatch(100'000'000);
  return ready();
}

// A clocked plant tick as the sample it stands for (PlantNode::sample_for_tick: an overrun past the
// end is the last sample, late): index k, intended t_0 + k T' (the tick's t_0 + index T' moved back
// by (index - k) periods); woke, late and skipped as the clock said.
PeriodicClock::Tick tick_for_sample(PeriodicClock::Tick tick, int64_t sample,
                                    int64_t period_ns) noexcept;
// A lockstep plant's tick: the sample after the last one published, intended and woken now.
PeriodicClock::Tick lockstep_tick(int64_t last_published, int64_t now_ns) noexcept;

// How often a clocked refgen polls for positions: every max(1, lead/8) periods T' instead of a wake
// per position. The window refills at lead/2, so the controller still holds at least 3/8 of the
// lead in hand, and at 26.4 kHz the refgen's CPU drops from a quarter of a core (a futex wake per
// sample) to a few percent. 0 in lockstep, which has no clock: there it waits for each position.
int64_t refgen_poll_period_ns(const scenario::ScenarioSpec& spec, bool lockstep);

// A loop's wait for its inputs by poll_period_ns: > 0, poll on a clock of that period (each period,
// hand what has come to its handlers); 0, wait for a message (dispatch, 50 ms at a time). Real-time
// safe.
class InputPoll {
 public:
  InputPoll(int64_t poll_period_ns, int64_t start_ns)
      : poll_ns_(poll_period_ns), clock_(std::max<int64_t>(poll_period_ns, 1), start_ns) {}
  // Returns the messages handled (0: none came), < 0 on a transport error.
  int dispatch(transport::LoopTransport& bus) noexcept {
    if (poll_ns_ <= 0) return bus.dispatch(50'000'000);
    (void)clock_.wait_next();
    return bus.dispatch(0);
  }

 private:
  int64_t poll_ns_;
  PeriodicClock clock_;
};

}  // namespace hddservo
