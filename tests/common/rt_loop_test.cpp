#include "common/rt_loop.hpp"

#include <gtest/gtest.h>

#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>
#include <algorithm>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "common/histogram.hpp"
#include "common/spsc_ring.hpp"

namespace hddservo {
namespace {

// A step that starts at t_2 and takes 3.5 periods ends at t_5.5: the deadlines of periods 3 (t_4)
// and 4 (t_5) have passed, so both are skipped and counted; period 5 runs late (its deadline t_6 is
// still ahead) and later periods run on the original grid. The early wake (realtime.early_wake_us):
// it sleeps to t_k - E and polls the clock up to t_k, so the thread spends CPU time in the poll
// (about E per period, less the wake-up latency), yet never returns before t_k. Without it the same
// loop uses almost none. CPU time, not wall time: a loaded VM may preempt the poll, so the bound
// asks for a quarter of E per period only.
TEST(PeriodicClock, AnEarlyWakePollsUpToTheDeadlineAndNeverReturnsBeforeIt) {
  auto cpu_ns = [] {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
  };
  const int64_t period = 4'000'000, early = 2'000'000;  // 4 ms, 2 ms
  const int n = 25;
  auto run = [&](int64_t early_wake) {
    PeriodicClock clock(period, monotonic_ns() + period, early_wake);
    const int64_t cpu0 = cpu_ns();
    for (int i = 0; i < n; ++i) {
      const PeriodicClock::Tick t = clock.wait_next();
      EXPECT_GE(t.woke_ns, t.intended_ns);
      EXPECT_GE(t.late_ns, 0);
    }
    return cpu_ns() - cpu0;
  };
  const int64_t polled = run(early), slept = run(0);
  EXPECT_GE(polled, n * early / 4) << "the early wake polls";
  EXPECT_LE(polled, n * (early + period / 4)) << "at most E per period, and the bookkeeping";
  EXPECT_LT(slept, polled / 4);
}

// A spinning clock (realtime.plant_clock: spin) never sleeps: over 20 periods of 2 ms the thread
// gives up its CPU no time of its own accord (voluntary context switches, getrusage RUSAGE_THREAD),
// where the sleeping clock does once per period; and it keeps the same grid, never returning before
// t_k. A preempted spinner is an involuntary switch, so a loaded machine cannot fail the first
// bound.
TEST(PeriodicClock, ASpinningClockKeepsTheGridWithoutEverSleeping) {
  auto voluntary_switches = [] {
    rusage u{};
    getrusage(RUSAGE_THREAD, &u);
    return u.ru_nvcsw;
  };
  const int64_t period = 2'000'000;
  const int n = 20;
  auto run = [&](PeriodicClock::Wait wait) {
    const int64_t start = monotonic_ns() + period;
    PeriodicClock clock(period, start, 0, wait);
    const long before = voluntary_switches();
    for (int i = 0; i < n; ++i) {
      const PeriodicClock::Tick t = clock.wait_next();
      EXPECT_GE(t.woke_ns, t.intended_ns);
      EXPECT_EQ(t.intended_ns, start + t.index * period);
    }
    return voluntary_switches() - before;
  };
  EXPECT_EQ(run(PeriodicClock::Wait::spin), 0) << "a spinner polls the clock; it never sleeps";
  EXPECT_GE(run(PeriodicClock::Wait::sleep), n / 2)
      << "the sleeping clock gives the CPU up every period";
}

// enter_realtime's spinner: SCHED_OTHER at nice -20 on its one CPU, real-time only when pinned; and
// a helper it creates goes back to nice 0 (nice is per thread on Linux) with
// leave_loop_cpu_and_priority.
TEST(EnterRealtime, ASpinnerIsSchedOtherAtNiceMinus20PinnedAndItsHelperGoesBackToNice0) {
  if (sysconf(_SC_NPROCESSORS_ONLN) < 2) GTEST_SKIP() << "one CPU";
  RtStatus pinned, unpinned;
  int policy = -1, nice = 0, helper_nice = -20;
  std::thread t([&] {
    unpinned = enter_realtime({.priority = 50, .cpu = -1, .lock_memory = false, .spinner = true});
    pinned = enter_realtime({.priority = 50, .cpu = 1, .lock_memory = false, .spinner = true});
    policy = sched_getscheduler(0);
    errno = 0;
    nice = getpriority(PRIO_PROCESS, 0);
    std::thread helper([&] {
      leave_loop_cpu_and_priority();
      helper_nice = getpriority(PRIO_PROCESS, 0);
    });
    helper.join();
  });
  t.join();
  if (!pinned.spinner) GTEST_SKIP() << "nice -20 refused here: " << pinned.problems;
  EXPECT_EQ(policy, SCHED_OTHER) << "the priority is unused: a spinner must not poll at SCHED_FIFO";
  EXPECT_EQ(nice, kSpinnerNice);
  EXPECT_TRUE(pinned.pinned);
  EXPECT_FALSE(pinned.fifo);
  EXPECT_NE(unpinned.problems.find("a spinning loop needs a CPU of its own"), std::string::npos)
      << unpinned.problems;
  EXPECT_EQ(helper_nice, 0);
  // Memory was not locked here (lock_memory false), so neither reports real time; the rule itself:
  RtStatus s;
  s.memory_locked = s.spinner = true;
  EXPECT_FALSE(s.realtime()) << "an unpinned spinner is not real-time";
  s.pinned = true;
  EXPECT_TRUE(s.realtime());
}

// A loop's helper thread leaves the loop's CPU and priority: made SCHED_FIFO on CPU 1 as a loop
// would be, it is SCHED_OTHER on every other CPU afterwards.
TEST(LeaveLoopCpu, AHelperCreatedByAPinnedFifoLoopLeavesItsCpuAndPriority) {
  if (sysconf(_SC_NPROCESSORS_ONLN) < 2) GTEST_SKIP() << "one CPU";
  int policy_after = -1;
  bool on_cpu1_after = true, fifo_before = false;
  std::thread t([&] {
    const RtStatus loop = enter_realtime({.priority = 10, .cpu = 1, .lock_memory = false});
    fifo_before = loop.pinned && loop.fifo;
    if (!fifo_before) return;
    EXPECT_TRUE(leave_loop_cpu_and_priority());
    policy_after = sched_getscheduler(0);
    cpu_set_t now;
    CPU_ZERO(&now);
    sched_getaffinity(0, sizeof now, &now);
    on_cpu1_after = CPU_ISSET(1, &now);
    EXPECT_TRUE(CPU_ISSET(0, &now));
  });
  t.join();
  if (!fifo_before) GTEST_SKIP() << "SCHED_FIFO or CPU 1 refused here";
  EXPECT_EQ(policy_after, SCHED_OTHER);
  EXPECT_FALSE(on_cpu1_after);
}

// A process started on CPU 0 alone, where (loop_pins) a loop pins itself to CPU 0 first, creates a
// helper that leaves the loop's CPU and priority: exits 0 when the helper is on CPU 0 alone
// afterwards, 1 when it is elsewhere, 3 when CPU 0 alone or the pin was refused.
[[noreturn]] void helper_of_a_process_on_cpu0(bool loop_pins) {
  cpu_set_t zero;
  CPU_ZERO(&zero);
  CPU_SET(0, &zero);
  if (sched_setaffinity(0, sizeof zero, &zero) != 0) _exit(3);
  if (loop_pins && !enter_realtime({.priority = 0, .cpu = 0, .lock_memory = false}).pinned)
    _exit(3);
  cpu_set_t after;
  CPU_ZERO(&after);
  std::thread([&] {
    (void)leave_loop_cpu_and_priority();
    sched_getaffinity(0, sizeof after, &after);
  }).join();
  _exit(CPU_COUNT(&after) == 1 && CPU_ISSET(0, &after) ? 0 : 1);
}

// In a launch that reserves the plant's CPU 1, every other process starts on CPU 0 alone: a loop
// there (the refgen) pinned to CPU 0 leaves its helper on CPU 0, and a helper in a process no loop
// pinned (the bridge's timing reporter) keeps its CPU; neither goes to the plant's CPU 1. Each in a
// process of its own, started afresh (death-test style "threadsafe" re-executes the test binary),
// so that no other test's pins count among the CPUs its loops had.
TEST(LeaveLoopCpu, WithThePlantsCpuReservedNoHelperGoesToIt) {
  if (sysconf(_SC_NPROCESSORS_ONLN) < 2) GTEST_SKIP() << "one CPU";
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(helper_of_a_process_on_cpu0(false), testing::ExitedWithCode(0), "")
      << "the helper of a process no loop pinned left its CPU 0 for the reserved CPU";
  EXPECT_EXIT(helper_of_a_process_on_cpu0(true), testing::ExitedWithCode(0), "")
      << "the helper of a loop pinned to CPU 0 went to the reserved CPU";
}

// Under a launch's CPU shield (kShieldCpuEnv), a thread that pins itself to the loop CPU writes its
// own thread id into the loop cpuset's tasks file, one that pins elsewhere into the system's, and a
// loop's helper leaving the loop CPU into the system's; without the shield nothing is written. The
// tasks files are plain files here: what is checked is which thread asked to join which cpuset.
TEST(ShieldCpuset, EachThreadJoinsTheCpusetOfTheCpuItPinsItselfTo) {
  if (sysconf(_SC_NPROCESSORS_ONLN) < 2) GTEST_SKIP() << "one CPU";
  char dir_template[] = "/tmp/hddservo-shield-env-XXXXXX";
  const std::string dir = mkdtemp(dir_template);
  const std::string loop_tasks = dir + "/loop_tasks", system_tasks = dir + "/system_tasks";
  auto text_of = [](const std::string& path) {
    FILE* f = std::fopen(path.c_str(), "r");
    char buf[64] = {0};
    if (f != nullptr) {
      (void)!std::fread(buf, 1, sizeof buf - 1, f);
      std::fclose(f);
    }
    return std::string(buf);
  };
  auto reset_files = [&] {
    for (const auto& p : {loop_tasks, system_tasks}) std::fclose(std::fopen(p.c_str(), "w"));
  };
  reset_files();
  // Without a shield: no write, and the pin works as ever.
  std::thread([&] { EXPECT_EQ(join_shield_cpuset_for(1), 0); }).join();
  EXPECT_EQ(text_of(loop_tasks) + text_of(system_tasks), "");

  setenv(kShieldCpuEnv, "1", 1);
  setenv(kShieldLoopTasksEnv, loop_tasks.c_str(), 1);
  setenv(kShieldSystemTasksEnv, system_tasks.c_str(), 1);
  pid_t loop_tid = -1, helper_tid = -1, other_tid = -1;
  bool pinned = false;
  std::thread([&] {
    loop_tid = gettid();
    pinned = enter_realtime({.priority = 0, .cpu = 1, .lock_memory = false}).pinned;
    std::thread([&] {
      helper_tid = gettid();
      EXPECT_TRUE(leave_loop_cpu_and_priority());
    }).join();
  }).join();
  EXPECT_TRUE(pinned);
  EXPECT_EQ(text_of(loop_tasks), std::to_string(loop_tid) + "\n");
  EXPECT_EQ(text_of(system_tasks), std::to_string(helper_tid) + "\n")
      << "the helper leaves the loop's cpuset";
  reset_files();
  std::thread([&] {
    other_tid = gettid();
    EXPECT_TRUE(enter_realtime({.priority = 0, .cpu = 0, .lock_memory = false}).pinned);
  }).join();
  EXPECT_EQ(text_of(loop_tasks), "");
  EXPECT_EQ(text_of(system_tasks), std::to_string(other_tid) + "\n");
  // A tasks file that cannot be written is named among the problems.
  setenv(kShieldLoopTasksEnv, (dir + "/absent/tasks").c_str(), 1);
  std::string problems;
  std::thread([&] {
    problems = enter_realtime({.priority = 0, .cpu = 1, .lock_memory = false}).problems;
  }).join();
  EXPECT_NE(
      problems.find("could not join the CPU shield's cpuset for CPU 1 (No such file or directory)"),
      std::string::npos)
      << problems;
  for (const char* v : {kShieldCpuEnv, kShieldLoopTasksEnv, kShieldSystemTasksEnv}) unsetenv(v);
  std::remove(loop_tasks.c_str());
  std::remove(system_tasks.c_str());
  rmdir(dir.c_str());
}

TEST(PeriodicClock, InjectedSlowStepSkipsAndCountsTheMissedPeriods) {
  const int64_t period = 20'000'000;  // 20 ms: coarse enough for a loaded VM's timer noise
  PeriodicClock clock(period, monotonic_ns() + period);
  std::vector<PeriodicClock::Tick> ticks;
  for (int i = 0; i < 6; ++i) {
    ticks.push_back(clock.wait_next());
    if (i == 2) std::this_thread::sleep_for(std::chrono::nanoseconds(period * 7 / 2));
  }
  EXPECT_EQ(ticks[0].index, 0);
  EXPECT_EQ(ticks[1].index, 1);
  EXPECT_EQ(ticks[2].index, 2);
  EXPECT_EQ(ticks[3].index, 5) << "woke in period 5 after a 3.5-period step started in period 2";
  EXPECT_EQ(ticks[3].skipped, 2);
  EXPECT_GE(ticks[3].late_ns, 2 * period)
      << "the latency is measured against the wake time asked for";
  EXPECT_EQ(ticks[4].index, 6);
  EXPECT_EQ(ticks[4].skipped, 0);
  EXPECT_EQ(clock.overruns(), 2);
  for (const auto& t : ticks) {
    EXPECT_EQ(t.intended_ns, clock.deadline(t.index));
    EXPECT_GE(t.woke_ns, t.intended_ns);
  }
}

TEST(LatencyHistogram, QuantilesOverflowAndOutlier) {
  LatencyHistogram h(1000);
  for (int i = 0; i < 1000; ++i) h.record(500 + (i % 10) * 1000, i);  // bins 0..9, 100 each
  h.record(5'000'000, 4242);                                          // past the last bin
  EXPECT_EQ(h.count(), 1001);
  EXPECT_EQ(h.overflow(), 1);
  EXPECT_EQ(h.max_ns(), 5'000'000);
  EXPECT_EQ(h.max_seq(), 4242);
  EXPECT_EQ(h.quantile_ns(0.5),
            6000);  // bins 0..4 hold 500 values: the 501st lies in bin 5, [5000, 6000)
  EXPECT_EQ(h.quantile_ns(0.99), 10000);  // bin 9
  EXPECT_EQ(h.quantile_ns(1.0), 5'000'000);
}

// The quantile is the rank-th smallest value, rank = floor(q (n - 1)) + 1, resolved to the upper
// edge of its bin: checked against the sorted values themselves for every q on a fine grid, with
// bins that end exactly on a rank (two values per bin), where the next bin would be one rank too
// far.
TEST(LatencyHistogram, TheQuantileIsTheBinOfTheRankthSmallestValue) {
  LatencyHistogram h(1000);
  std::vector<int64_t> values;
  for (int i = 0; i < 20; ++i)
    values.push_back(1000 * (i / 2) + 100 + 37 * (i % 2));  // 2 per bin, bins 0..9
  for (size_t i = 0; i < values.size(); ++i) h.record(values[i], static_cast<int64_t>(i));
  std::vector<int64_t> sorted = values;
  std::sort(sorted.begin(), sorted.end());
  for (int j = 0; j <= 100; ++j) {
    const double q = j / 100.0;
    const auto rank = static_cast<int64_t>(q * static_cast<double>(sorted.size() - 1)) + 1;
    const int64_t v = sorted[static_cast<size_t>(rank - 1)];
    EXPECT_EQ(h.quantile_ns(q), std::min<int64_t>((v / 1000 + 1) * 1000, h.max_ns())) << q;
  }
}

// An early wake-up (a negative latency) counts as zero latency: bin 0, never the bin of its
// magnitude.
TEST(LatencyHistogram, AnEarlyWakeCountsAsZeroLatency) {
  LatencyHistogram h(1000);
  h.record(-2500, 0);
  h.record(3500, 1);
  EXPECT_EQ(h.bins()[0], 1);
  EXPECT_EQ(h.bins()[2], 0);
  EXPECT_EQ(h.bins()[3], 1);
  EXPECT_EQ(h.count(), 2);
  EXPECT_EQ(h.quantile_ns(0.0), 1000);
}

TEST(SpscRing, PreservesOrderAcrossThreadsAndRefusesWhenFull) {
  SpscRing<int64_t, 8> small;
  for (int i = 0; i < 8; ++i) EXPECT_TRUE(small.try_push(i));
  EXPECT_FALSE(small.try_push(8));
  SpscRing<int64_t, 1024> ring;
  constexpr int64_t n = 200000;
  std::thread producer([&] {
    for (int64_t i = 0; i < n;)
      if (ring.try_push(i)) ++i;
  });
  int64_t expected = 0, v = 0;
  while (expected < n)
    if (ring.try_pop(v)) {
      ASSERT_EQ(v, expected++);
    }
  producer.join();
}

TEST(AllocCounter, CountsOnlyArmedThreadAllocations) {
  std::atomic<bool> go{false}, done{false};
  std::thread other([&] {  // created before arming: std::thread allocates its state in this thread
    while (!go.load()) std::this_thread::yield();
    std::vector<int> v(1000);
    (void)v;
    done = true;
  });
  alloc_counter::arm_this_thread();
  auto* p = new std::vector<int>(100);
  const int64_t after_new = alloc_counter::this_thread_count();
  delete p;
  go = true;
  while (!done.load()) std::this_thread::yield();
  const int64_t after_other = alloc_counter::this_thread_count();
  alloc_counter::disarm_this_thread();
  other.join();
  EXPECT_EQ(after_new, 2);  // the vector object and its buffer
  EXPECT_EQ(after_other, after_new) << "another thread's allocations are not counted";
}

}  // namespace
}  // namespace hddservo
