#pragma once
// The plant's sample clock rules (docs/timing.md, "Timing semantics"), with time as an argument:
// when a control arrived, which ticks are due when the plant wakes, and when the emulated world
// waits for the emulator instead of running on. The plant process owns the real clock; this owns
// the rules.
//
// The emulator stands for physics, which never runs late. Two kinds of lateness are kept apart:
//   - the controller's deadline miss: the answer to sample k-1 arrived after t_k or not at all. The
//     world runs on: every tick whose t_j came before the answer arrived is a miss of the
//     controller (plant_node.hpp: its control-ahead prediction, else hold, counted; watchdog,
//     retract), all of them run and in the truth, none skipped; only the newest goes to the
//     controller as a position (it answers the newest sample after an overrun of its own);
//   - the emulator's stall: the plant published its newest sample m at least one period T' after it
//     could have (after t_m, or after the late answer arrived, whichever is later). Then the world
//     waits: the sample index, the model, the disk and the disturbances go on from where they were,
//     and the clock re-anchors, t_0 += p - t_m (p: when y_m went out), so the next tick is at p +
//     T'. The stall is recorded (EmulatorStallRecord), never counted as a controller's miss.
// A lateness under one period is wake-up latency (measured in the plant's timing histograms), as
// before.
//
// The hold (hold_over()). A stall can freeze the controller with the plant (a host stopping the
// VM's CPUs, a stopped process group): the plant comes back late, and the answer to its last
// sample, which the controller could not make either, arrives late by the wall clock though nothing
// in the emulated world was. So before the wake-up is judged, the plant measures how long it was
// held since its last sample went out: the time it did not spend polling its clock (PlantWait,
// held_ns()). With the controller on another CPU, nothing the controller does holds the plant: all
// of it counts (a preemption, a SIGSTOP, a frozen CPU, its own work). With the controller on the
// plant's CPU above it, the plant is off its CPU while the controller works, which is the
// controller's time: only the plant's own CPU time outside the polls counts (the plant thread's CPU
// clock; this VM reports no steal time, so a frozen CPU is charged to the task that was on it, and
// the plant is on its CPU whenever the controller is not). When the plant woke a period or more
// late and the hold was a period or more, the world waited for it: t_0 += hold, recorded as a stall
// at k, and the plant waits out the rest of the period (t_k + hold may be after the wake-up: the
// controller gets what was left of its period when the world stopped). The answer is then judged
// against the re-anchored t_k: a controller's miss only if it came after the plant needed it on the
// dilated timeline.
//
// Placements. With the controller on another CPU, a plant stall (a preempted or stopped plant) does
// not delay the controller: its answer carries the controller's own send time and is in time by it.
// With the controller on the plant's CPU above it, the controller's lateness is what delays the
// plant's wake-up: the plant runs only once the controller has published (late) and blocked, so the
// answer's arrival is after t_k (a miss), and the plant's own lateness is counted only from that
// arrival on, so the wake-up the controller delayed is not a stall. A stall of the plant after an
// answer that had come (the VM stopping the CPU, another task) is a stall.
//
// Pure arithmetic, real-time safe (nothing allocates but stall_report_json()).
#include <algorithm>
#include <array>
#include <cstdint>
#include <limits>
#include <string>

namespace hddservo::plant {

// A control's arrival time for a clockless run (lockstep, `servo sim`): in time for every tick.
inline constexpr int64_t kAlwaysInTime = std::numeric_limits<int64_t>::min();
// The arrival time of an answer that has not come.
inline constexpr int64_t kNoArrival = std::numeric_limits<int64_t>::max();
// The deadline of a tick in a clockless run: every control that has come is in time.
inline constexpr int64_t kNoDeadline = std::numeric_limits<int64_t>::max();

// When a control arrived, as closely as the plant's receiving side can tell [ns, CLOCK_MONOTONIC].
// It took the control off the ring at `taken_ns`; the control was not there when it last looked
// (`looked_ns`, the start of its previous drain of the ring, which takes everything there); the
// controller published it at `sent_ns` (its own stamp, the same clock on one host). While the plant
// polls (a spinning clock, the early wake's poll) looked and taken are a poll apart and bound the
// arrival; while it slept or was stalled they do not, and the send time is the earliest it can have
// come:
//   arrival = max(looked, min(sent, taken)).
// min(sent, taken): a send stamp after the take is not believed (another host's clock).
inline int64_t control_arrival_ns(int64_t sent_ns, int64_t looked_ns, int64_t taken_ns) noexcept {
  return std::max(looked_ns, std::min(sent_ns, taken_ns));
}

// The plant's wait between publishing sample k-1 and waking for k, as the plant process measured
// it.
struct PlantWait {
  int64_t from_ns = 0;      // y_{k-1} went out [ns, CLOCK_MONOTONIC]
  int64_t cpu_from_ns = 0;  // the plant thread's CPU clock then [ns]
  int64_t woke_ns = 0;      // the wake-up for k
  int64_t cpu_ns = 0;       // the plant thread's CPU time over [from, woke] [ns]
  int64_t polled_ns =
      0;  // time in polls of the clock each shorter than kPollGapNs: the plant going on
  int64_t slept_ns = 0;  // a sleeping clock's planned sleep (until t_k minus the early wake)
};
// A gap between two polls of the clock this long or longer: the plant was not going on [ns] (a poll
// with a control taken is a few us).
inline constexpr int64_t kPollGapNs = 10'000;

// How long the plant was held over the wait (header, "The hold") [ns]: with the controller on the
// plant's CPU, its CPU time outside the polls; otherwise all its time outside the polls and the
// planned sleep.
inline int64_t held_ns(const PlantWait& w, bool controller_on_plant_cpu) noexcept {
  const int64_t held = controller_on_plant_cpu ? w.cpu_ns - w.polled_ns
                                               : (w.woke_ns - w.from_ns) - w.polled_ns - w.slept_ns;
  return std::max<int64_t>(held, 0);
}

struct EmulatorStall {
  int64_t seq = -1;     // the sample published late, after which the world waited
  int64_t wall_ns = 0;  // how long it waited: the shift of t_0 [ns]
};

// The emulator's stalls of a run: counts and totals, and the longest kLongest of them, longest
// first.
struct EmulatorStallRecord {
  static constexpr int kLongest = 16;
  int64_t count = 0;
  int64_t total_ns = 0;
  int64_t max_ns = 0;
  std::array<EmulatorStall, kLongest> longest{};
  int n_longest = 0;
  void add(const EmulatorStall& stall) noexcept;
};

// summary.json's plant section keys for the record (JSON object text): emulator_stalls (count),
// emulator_stall_wall_s (total), emulator_stall_max_s and emulator_stall_longest ([{seq, wall_s}],
// longest first, at most kLongest). Not real-time: it allocates.
std::string stall_report_json(const EmulatorStallRecord& record);

class SampleClock {
 public:
  // t_k = t_0 + k T' with t_0 = start_ns until a stall moves it.
  SampleClock(int64_t period_ns, int64_t start_ns) noexcept
      : period_ns_(period_ns), start_ns_(start_ns) {}

  int64_t period_ns() const noexcept { return period_ns_; }
  int64_t tick_ns(int64_t k) const noexcept { return start_ns_ + k * period_ns_; }

  // The plant woke at `woke_ns` (>= t_k) for the next sample k; the answer to k-1 arrived at
  // `answer_arrival_ns` (kNoArrival: not yet; kAlwaysInTime: nothing to answer, the first tick).
  // Returns the last sample to tick now (k .. it, each published): k when the answer came by t_k;
  // otherwise every j with t_j before the arrival and at or before the wake-up, the controller's
  // misses, at most last_sample.
  int64_t last_due(int64_t k, int64_t woke_ns, int64_t answer_arrival_ns,
                   int64_t last_sample) const noexcept;

  // The plant woke at `woke_ns` for sample k after a hold of `held_ns` (held_ns()). If it woke a
  // period or more after t_k and the hold was a period or more, the world waited: t_0 moves by the
  // hold, the stall is recorded at k, and it returns true (the plant then waits for the re-anchored
  // t_k, which may be after woke_ns, before it judges the answer). Otherwise nothing changes.
  bool hold_over(int64_t k, int64_t woke_ns, int64_t held_ns) noexcept;

  // Sample m goes out at `published_ns`, the last of the ticks last_due() gave for an answer that
  // arrived at `answer_arrival_ns`. If that is a period or more after the plant could have
  // published it (t_m, or the late arrival when it is later), the emulator stalled: t_0 moves by
  // published - t_m, so t_m becomes published_ns and t_{m+1} = published + T', the stall is
  // recorded, and it returns true. The plant calls it just before it sends y_m, which then carries
  // the re-anchored t_m: what follows the send (a controller above the plant on its CPU answering
  // y_m) is the controller's time, never a stall.
  bool settle(int64_t m, int64_t published_ns, int64_t answer_arrival_ns) noexcept;

  const EmulatorStallRecord& stalls() const noexcept { return stalls_; }

 private:
  int64_t period_ns_;
  int64_t start_ns_;
  EmulatorStallRecord stalls_;
};

}  // namespace hddservo::plant
