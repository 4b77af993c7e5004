#include "common/rt_loop.hpp"

#include <fcntl.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <new>

namespace hddservo {
namespace {

// Touch a stack region so its pages are resident before the loop (page faults there would be
// latency the loop never budgets for). noinline so the array is really on the stack.
__attribute__((noinline)) void prefault_stack(size_t bytes) {
  volatile unsigned char* buf = static_cast<volatile unsigned char*>(__builtin_alloca(bytes));
  for (size_t i = 0; i < bytes; i += 4096) buf[i] = 0;
}

// The loop CPU of the launch's CPU shield, -1 without one.
int shield_cpu() noexcept {
  const char* text = std::getenv(kShieldCpuEnv);
  if (text == nullptr || *text == '\0') return -1;
  char* end = nullptr;
  const long cpu = std::strtol(text, &end, 10);
  return *end == '\0' && cpu >= 0 && cpu < CPU_SETSIZE ? static_cast<int>(cpu) : -1;
}

// Writes the calling thread's id into a cpuset's `tasks` file (cgroup v1 moves that one thread).
int join_cpuset(const char* tasks_file) noexcept {
  if (tasks_file == nullptr || *tasks_file == '\0') return ENOENT;
  const int fd = ::open(tasks_file, O_WRONLY | O_CLOEXEC);
  if (fd < 0) return errno;
  char tid[24];
  const int n = std::snprintf(tid, sizeof tid, "%d\n", static_cast<int>(gettid()));
  const int err = ::write(fd, tid, static_cast<size_t>(n)) == n ? 0 : errno;
  ::close(fd);
  return err;
}

// The CPUs this process's loops could run on before each pinned itself (enter_realtime), united:
// where their helpers go (leave_loop_cpu_and_priority). A launch that reserves the plant's CPU
// starts every other process without it, so a refgen pinned to CPU 0 has no other CPU to leave its
// helpers on, and must not hand them the plant's. Written and read at start-up only.
std::mutex g_unpinned_mutex;
cpu_set_t g_unpinned_cpus;
bool g_a_loop_pinned = false;

void note_cpus_before_pin() noexcept {
  cpu_set_t now;
  CPU_ZERO(&now);
  if (sched_getaffinity(0, sizeof now, &now) != 0) return;
  std::lock_guard lock(g_unpinned_mutex);
  if (!g_a_loop_pinned) CPU_ZERO(&g_unpinned_cpus);
  CPU_OR(&g_unpinned_cpus, &g_unpinned_cpus, &now);
  g_a_loop_pinned = true;
}

}  // namespace

int join_shield_cpuset_for(int cpu) noexcept {
  const int loop_cpu = shield_cpu();
  if (loop_cpu < 0 || cpu < 0) return 0;
  return join_cpuset(std::getenv(cpu == loop_cpu ? kShieldLoopTasksEnv : kShieldSystemTasksEnv));
}

std::string RtStatus::banner(const std::string& process) const {
  if (realtime()) return "";
  return "*** " + process + ": NOT REAL-TIME: " + problems +
         " -- timing numbers from this run do not show what the machine can do (\"rt\": false in "
         "summary.json) ***";
}

RtStatus enter_realtime(const RtRequest& r) {
  RtStatus s;
  if (r.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      s.memory_locked = true;
    } else {
      s.problems += std::string("mlockall failed (") + std::strerror(errno) +
                    "; needs root or CAP_IPC_LOCK and a large enough RLIMIT_MEMLOCK); ";
    }
  } else {
    s.problems += "memory locking disabled by configuration; ";
  }
  prefault_stack(r.prefault_stack_bytes);
  if (r.cpu >= 0) {
    note_cpus_before_pin();  // before the cpuset, which bounds the affinity, changes
    if (const int err = join_shield_cpuset_for(r.cpu); err != 0)
      s.problems += "could not join the CPU shield's cpuset for CPU " + std::to_string(r.cpu) +
                    " (" + std::strerror(err) + "); ";
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(r.cpu, &set);
    cpu_set_t got;
    CPU_ZERO(&got);
    if (sched_setaffinity(0, sizeof set, &set) == 0 &&
        sched_getaffinity(0, sizeof got, &got) == 0 && CPU_EQUAL(&set, &got))
      s.pinned = true;
    else
      s.problems +=
          "could not pin to CPU " + std::to_string(r.cpu) + " (" + std::strerror(errno) + "); ";
  } else {
    s.pinned = true;
  }
  if (r.spinner) {
    // SCHED_OTHER at the highest nice (rt_loop.hpp says why a poll must not be SCHED_FIFO). Only a
    // pinned spinner is real-time: one that shares its CPU would take it from whatever else runs
    // there.
    sched_param p{};
    errno = 0;
    if (sched_setscheduler(0, SCHED_OTHER, &p) == 0 &&
        setpriority(PRIO_PROCESS, 0, kSpinnerNice) == 0 &&
        getpriority(PRIO_PROCESS, 0) == kSpinnerNice && errno == 0)
      s.spinner = true;
    else
      s.problems += std::string("nice ") + std::to_string(kSpinnerNice) +
                    " for a spinning loop refused (" + std::strerror(errno) +
                    "; needs root or CAP_SYS_NICE); ";
    if (r.cpu < 0) {
      s.pinned = false;
      s.problems += "a spinning loop needs a CPU of its own, and none was configured; ";
    }
  } else if (r.priority > 0) {
    sched_param p{};
    p.sched_priority = r.priority;
    if (sched_setscheduler(0, SCHED_FIFO, &p) == 0 && sched_getscheduler(0) == SCHED_FIFO) {
      s.fifo = true;
    } else {
      s.problems += std::string("SCHED_FIFO priority ") + std::to_string(r.priority) +
                    " refused (" + std::strerror(errno) +
                    "; needs root or CAP_SYS_NICE and an RLIMIT_RTPRIO that allows it); ";
    }
  } else {
    s.problems += "no SCHED_FIFO priority configured; ";
  }
  return s;
}

bool leave_loop_cpu_and_priority() noexcept {
  sched_param p{};
  bool ok = sched_setscheduler(0, SCHED_OTHER, &p) == 0;
  ok = setpriority(PRIO_PROCESS, 0, 0) == 0 &&
       ok;  // a spinner's helper: back from nice -20 (per thread on Linux)
  cpu_set_t set;
  CPU_ZERO(&set);
  cpu_set_t others;  // the loops' CPUs before their pins, less this one's
  CPU_ZERO(&others);
  {
    std::lock_guard lock(g_unpinned_mutex);
    if (g_a_loop_pinned) others = g_unpinned_cpus;
  }
  if (sched_getaffinity(0, sizeof set, &set) == 0 && CPU_COUNT(&set) == 1) {
    for (int c = 0; c < CPU_SETSIZE; ++c)
      if (CPU_ISSET(c, &set)) CPU_CLR(c, &others);
    if (CPU_COUNT(&others) == 0)
      return ok;  // none: stays (a process no loop pinned keeps its CPUs)
    // Under a CPU shield a helper of a loop on the loop CPU is in the loop's cpuset, which has no
    // other CPU.
    const int loop_cpu = shield_cpu();
    if (loop_cpu >= 0 && CPU_ISSET(loop_cpu, &set))
      ok = join_cpuset(std::getenv(kShieldSystemTasksEnv)) == 0 && ok;
    ok = sched_setaffinity(0, sizeof others, &others) == 0 && ok;
  }
  return ok;
}

void sleep_until_ns(int64_t t_ns) noexcept {
  const timespec ts{static_cast<time_t>(t_ns / 1'000'000'000),
                    static_cast<long>(t_ns % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

PeriodicClock::Tick PeriodicClock::wait_next() noexcept {
  Tick t;
  const int64_t target = start_ns_ + next_index_ * period_ns_;
  if (wait_ == Wait::sleep) sleep_until_ns(target - early_wake_ns_);
  t.woke_ns = monotonic_ns();
  // The poll: the early wake's (at most early_wake_ns_, since the sleep ended at or after
  // target - early_wake_ns_), or a spinner's whole wait (vDSO clock reads, no system call).
  while (t.woke_ns < target) t.woke_ns = monotonic_ns();
  t.late_ns = t.woke_ns - target;
  // Skip every period whose deadline (its successor's start) has already passed.
  while (t.woke_ns >= start_ns_ + (next_index_ + 1) * period_ns_) {
    ++next_index_;
    ++t.skipped;
  }
  overruns_ += t.skipped;
  t.index = next_index_;
  t.intended_ns = start_ns_ + next_index_ * period_ns_;
  ++next_index_;
  return t;
}

namespace alloc_counter {
namespace {
thread_local bool armed = false;
thread_local int64_t count = 0;
}  // namespace
void arm_this_thread() noexcept {
  count = 0;
  armed = true;
}
void disarm_this_thread() noexcept { armed = false; }
int64_t this_thread_count() noexcept { return count; }
bool armed_this_thread() noexcept { return armed; }
void note_allocation() noexcept {
  if (armed) ++count;
}
}  // namespace alloc_counter

}  // namespace hddservo

// Global operator new replacements: count, then allocate as usual. Defined in the library every
// process links, so the count covers all C++ allocations made by an armed thread (liblcm is C and
// allocates with malloc directly: it is covered by the heaptrack measurement in the README
// instead).
void* operator new(size_t n) {
  hddservo::alloc_counter::note_allocation();
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
void* operator new[](size_t n) { return ::operator new(n); }
void* operator new(size_t n, const std::nothrow_t&) noexcept {
  hddservo::alloc_counter::note_allocation();
  return std::malloc(n == 0 ? 1 : n);
}
void* operator new[](size_t n, const std::nothrow_t& t) noexcept { return ::operator new(n, t); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, size_t) noexcept { std::free(p); }
void operator delete[](void* p, size_t) noexcept { std::free(p); }
