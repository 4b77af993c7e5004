#pragma once
// The fixed-period real-time loop, after cyclictest and LinuxCNC:
//  - enter_realtime(): mlockall(MCL_CURRENT | MCL_FUTURE), prefault the stack, SCHED_FIFO at a
//  priority
//    and CPU affinity, each checked to have taken effect (a caller prints a "NOT REAL-TIME" banner
//    and reports "rt": false when any did not);
//  - PeriodicClock: clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME) on t_0 + k T with next += T; a
//  loop
//    that wakes after later deadlines skips those periods and counts them as overruns. With an
//    early wake E > 0 it sleeps until t_k - E and polls the clock for the rest (at most E per
//    period): on a VM whose timer wake-ups come tens of microseconds late, that is what lets a 38
//    us period keep time.
//  - A spinning loop (RtRequest::spinner, PeriodicClock::Wait::spin), as a loop on an isolated core
//    polls in place of an interrupt: it never sleeps, so it pays no timer wake-up, and it runs at
//    SCHED_OTHER, nice -20, on a CPU that nothing else is placed on. A poll at SCHED_FIFO would
//    count every microsecond against the kernel's real-time budget (950 ms per second) and be
//    throttled; at SCHED_OTHER only the processes above it (a SCHED_FIFO controller on the same
//    CPU) count. README, "Wake-up strategy", has the measurements that chose it for the 26.4 kHz
//    plant.
// Nothing here allocates after construction.
#include <cstdint>
#include <ctime>
#include <string>

namespace hddservo {

inline int64_t monotonic_ns() noexcept {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// The nice level of a spinning loop: the highest, so that the load balancer sees its CPU as full
// (weight 88,761 against 1,024 for a nice-0 task) and a task that does land there gets about 1 % of
// it.
inline constexpr int kSpinnerNice = -20;

struct RtRequest {
  int priority = 0;         // SCHED_FIFO 1..98; 0 leaves the scheduler as it is
  int cpu = -1;             // pin the calling thread to this CPU; -1: any
  bool lock_memory = true;  // mlockall
  size_t prefault_stack_bytes = 512 * 1024;
  bool spinner = false;  // instead of SCHED_FIFO: SCHED_OTHER at kSpinnerNice (needs cpu >= 0)
};

struct RtStatus {
  bool fifo = false, memory_locked = false, pinned = false;
  bool spinner = false;  // SCHED_OTHER at kSpinnerNice, pinned to its one CPU (RtRequest::spinner)
  std::string problems;  // what did not take effect and how to fix it
  // Real-time: memory locked, and either SCHED_FIFO or a spinner that has a CPU of its own.
  bool realtime() const { return memory_locked && (fifo || (spinner && pinned)); }
  std::string banner(const std::string& process) const;  // "" when real-time
};

// Applies to the calling thread (and threads it creates afterwards, which inherit the policy).
// Under a launch's CPU shield (kShieldCpuEnv set) a thread that pins itself to the loop CPU first
// joins the loop's cpuset, one that pins itself elsewhere the system's: a cpuset bounds
// sched_setaffinity.
RtStatus enter_realtime(const RtRequest& request);

// The CPU shield of a real-time launch (launch/cpu_shield.hpp): while it holds, the loop CPU is a
// cpuset of its own and every other task is in the system cpuset, which lacks that CPU, so that a
// thread's pin to the loop CPU is refused (EINVAL) unless the thread is in the loop cpuset. The
// launcher exports the loop CPU and the two cpusets' `tasks` files (cgroup v1: one thread id per
// write) to every process it starts; the thread that pins itself moves itself, so that only the
// loop's threads are in the loop cpuset.
inline constexpr const char* kShieldCpuEnv = "HDDSERVO_SHIELD_CPU";
inline constexpr const char* kShieldLoopTasksEnv = "HDDSERVO_SHIELD_LOOP_TASKS";
inline constexpr const char* kShieldSystemTasksEnv = "HDDSERVO_SHIELD_SYSTEM_TASKS";

// Under a CPU shield: moves the calling thread into the loop's cpuset when `cpu` is the loop CPU,
// else into the system's. Returns 0, or the errno of the refused write; 0 and nothing done without
// a shield.
int join_shield_cpuset_for(int cpu) noexcept;

class PeriodicClock {
 public:
  struct Tick {
    int64_t index = 0;        // period number k since start: the sample index for the plant
    int64_t intended_ns = 0;  // t_0 + k T
    int64_t woke_ns = 0;      // when the thread actually ran
    int64_t skipped = 0;      // periods skipped because the wake-up came after their deadline
    int64_t late_ns = 0;      // woke_ns minus the wake time the thread asked for (before any skip):
                              // the honest wake-up latency, even when it spans several periods
  };

  // How the loop waits for t_k: sleep (clock_nanosleep, then the early wake's poll) or spin (poll
  // the clock the whole way, no system call: for a spinner, RtRequest::spinner, on a CPU of its
  // own).
  enum class Wait { sleep, spin };

  // early_wake_ns: sleep until t_k - early_wake_ns, then poll the clock until t_k (0: sleep until
  // t_k). The poll is bounded by early_wake_ns per period, so the loop's share of its CPU stays at
  // most (exec + early_wake_ns) / T: keep that under the kernel's real-time budget (950 ms per
  // second). Wait::spin ignores early_wake_ns.
  PeriodicClock(int64_t period_ns, int64_t start_ns, int64_t early_wake_ns = 0,
                Wait wait = Wait::sleep)
      : period_ns_(period_ns), start_ns_(start_ns), early_wake_ns_(early_wake_ns), wait_(wait) {}

  // Sleeps until the next period and returns it. If the thread woke after the deadline of one or
  // more later periods, those are skipped (index jumps) and counted.
  Tick wait_next() noexcept;
  int64_t period_ns() const noexcept { return period_ns_; }
  int64_t overruns() const noexcept { return overruns_; }
  int64_t deadline(int64_t index) const noexcept { return start_ns_ + index * period_ns_; }

 private:
  int64_t period_ns_;
  int64_t start_ns_;
  int64_t early_wake_ns_;
  Wait wait_;
  int64_t next_index_ = 0;
  int64_t overruns_ = 0;
};

// For a helper thread that a real-time loop created (and so inherited its SCHED_FIFO priority or a
// spinner's nice, and its one CPU): back to SCHED_OTHER at nice 0, and, when it runs on one CPU,
// onto the other CPUs this process's loops could run on before enter_realtime pinned them (none: it
// stays; in a launch that reserves the plant's CPU no other process's helper goes there). Returns
// false if any call was refused. At the loop's own priority a helper is never preempted by the
// loop: the timing reporter folds a second's 26,400 samples into its histograms while the 26.4 kHz
// plant would wait. Under a CPU shield it also leaves the loop's cpuset for the system's.
bool leave_loop_cpu_and_priority() noexcept;

// clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME) until t_ns (at once if it has passed), through
// EINTR.
void sleep_until_ns(int64_t t_ns) noexcept;

// Counts heap allocations (operator new) made by threads that opted in: the measurement behind "the
// real-time loop never allocates after start-up". Every process links it; it counts only while
// armed.
namespace alloc_counter {
void arm_this_thread() noexcept;  // start counting allocations of the calling thread
void disarm_this_thread() noexcept;
int64_t this_thread_count() noexcept;
bool armed_this_thread() noexcept;  // counting now (a law plugin's adapter counts its calls only if
                                    // not)
void note_allocation() noexcept;    // called by the global operator new
}  // namespace alloc_counter

}  // namespace hddservo
