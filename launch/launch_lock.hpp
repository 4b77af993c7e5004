#pragma once
// Launch hygiene: one `servo launch` per real-time CPU and per output folder at a time.
//
// Two launches whose SCHED_FIFO processes are pinned to the same CPU take turns on it: each one's
// loop waits for the other's, both miss deadlines and both runs fail, with nothing saying why
// (seen: two demos, both plants on CPU 1 at priority 80). Two launches writing into one folder
// overwrite each other's summary and log. So the launcher takes, before it creates anything, an
// exclusive flock(2) on
//   LOCK_DIR/cpu<N>.lock          for every CPU a real-time process of the scenario is pinned to,
//   LOCK_DIR/out-<hash>.lock      for the output folder (FNV-1a of its absolute path),
// and holds them until it exits; the kernel drops them when it dies, so a crash leaves no stale
// lock. Each file holds its owner's pid, output folder and scenario, which the refusal names.
// Whatever the priorities, one CPU is one launch's: a lower-priority loop on a taken CPU would be
// starved instead. LOCK_DIR: $HDDSERVO_LOCK_DIR, else /run/hddservo (shared by every network
// namespace, which is why the locks are files and not sockets), else /tmp/hddservo-locks when /run
// is not writable.
// --no-rt and --lockstep launches run at SCHED_OTHER: they claim their output folder only.
#include <stdexcept>
#include <string>
#include <vector>

#include "scenario/scenario.hpp"

namespace hddservo::launch {

// A real-time process of the scenario and where it runs.
struct RtClaim {
  std::string process;
  int cpu = -1;      // -1: not pinned (claims no CPU)
  int priority = 0;  // SCHED_FIFO priority (0: not real-time, claims no CPU)
};

// Another launch holds a lock this one needs; what() names it and what to do.
class LaunchBusy : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::string default_lock_dir();

// The real-time processes of `spec` (plant, controller, refgen, monitor, and the relay of a --split
// launch) with their CPU and priority.
std::vector<RtClaim> rt_claims(const scenario::ScenarioSpec& spec, bool split = false);

// Holds the locks; movable, released on destruction (or when the process ends, however it ends).
class LaunchLocks {
 public:
  // Takes every lock or none: throws LaunchBusy on the first one held by another launch (releasing
  // the ones taken), std::runtime_error when the lock folder cannot be used.
  LaunchLocks(const std::vector<RtClaim>& claims, const std::string& out_dir,
              const std::string& scenario, const std::string& lock_dir = default_lock_dir());
  LaunchLocks(LaunchLocks&& other) noexcept : fds_(std::move(other.fds_)) { other.fds_.clear(); }
  LaunchLocks(const LaunchLocks&) = delete;
  LaunchLocks& operator=(const LaunchLocks&) = delete;
  LaunchLocks& operator=(LaunchLocks&&) = delete;
  ~LaunchLocks();
  size_t count() const { return fds_.size(); }

 private:
  void release() noexcept;
  std::vector<int> fds_;
};

// For the launcher's main: the locks for `spec` (CPUs only when `realtime`), or, when another
// launch holds one, the refusal on stderr and exit status 3 before anything was created.
LaunchLocks launch_locks_or_exit(const scenario::ScenarioSpec& spec, const std::string& out_dir,
                                 const std::string& scenario_path, bool realtime,
                                 bool split = false);

}  // namespace hddservo::launch
