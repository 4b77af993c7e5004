#pragma once
// The CPU shield of a real-time launch: for the run, the loop CPU (the plant's reserved CPU)
// belongs to the loop. With cgroup v1 cpusets (/sys/fs/cgroup/cpuset) it creates two children of
// the root cpuset,
//   hddservo_system   every other CPU, cpu_exclusive: every movable task of the root cpuset goes
//   here hddservo_loop     the loop CPU, cpu_exclusive, sched_load_balance 0: only the loop's
//   threads
// (they join it themselves when they pin to the loop CPU: common/rt_loop.hpp, kShieldCpuEnv), turns
// off the root's load balancing (so the two are separate scheduling domains and the balancer never
// pulls a task onto the loop CPU), and takes the loop CPU out of every IRQ's smp_affinity, of
// /proc/irq/default_smp_affinity and of the unbound workqueues' cpumask (their kworkers refuse
// cpusets). What cannot move stays and is recorded: per-CPU kernel threads (the kernel refuses them
// with EINVAL: PF_NO_SETAFFINITY), IRQs whose affinity the kernel manages (EIO).
//
// Never left confined: the state file (STATE_DIR/shield.json, default /run/hddservo) is written,
// atomically, before any change and before each later batch of changes: what is to move, from
// where, each task's affinity and each IRQ's old mask. restore() puts everything back from it and
// is idempotent (every task of both cpusets back into the root, the recorded affinities and IRQ
// masks back, the cpusets removed, the state file deleted last). A launch calls recover_if_stale()
// first, which restores a state file whose owner is dead (a launcher that was SIGKILLed or crashed
// before its own restore); `servo shield --reset` does the same by hand. The launcher also starts a
// guardian
// (`hddservo_shield --guard`) that restores its shield as soon as the launcher is gone, however it
// ended.
//
// Writes the cgroup files itself, with no dependency on cset (cpuset package, Python) or tuna: the
// launcher and its guardian need only this library, state and restore are in one format we own, and
// the moves are per thread with their errors recorded one by one (README, "CPU shield").
#include <sys/types.h>
#include <unistd.h>

#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace hddservo::launch {

inline constexpr const char* kShieldSystemCpuset = "hddservo_system";
inline constexpr const char* kShieldLoopCpuset = "hddservo_loop";

// Where the shield reads and writes; tests point them at a fake tree in a temporary folder.
struct ShieldPaths {
  std::filesystem::path cpuset_root = "/sys/fs/cgroup/cpuset";
  std::filesystem::path proc = "/proc";
  std::filesystem::path state_dir = "/run/hddservo";
  // The CPUs of unbound workqueues' kworkers (hex mask), which refuse a cpuset (PF_NO_SETAFFINITY).
  std::filesystem::path workqueue_cpumask = "/sys/devices/virtual/workqueue/cpumask";
  std::filesystem::path state_file() const { return state_dir / "shield.json"; }
};

// The kernel calls the shield makes, each returning 0 or an errno; tests replace them with a model
// of the kernel's behaviour (moves between `tasks` files, refusals). real() is the machine.
struct KernelOps {
  std::function<int(const std::filesystem::path& file, const std::string& text)>
      write;  // one write(2)
  std::function<int(const std::filesystem::path& dir)> make_dir;
  std::function<int(const std::filesystem::path& dir)> remove_dir;
  std::function<int(pid_t tid, const std::string& cpu_list)> set_affinity;  // sched_setaffinity
  static KernelOps real();
};

class ShieldError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// CPU lists ("0-2,5", as in cpuset.cpus and Cpus_allowed_list) and IRQ masks (hex, 32-bit groups
// separated by commas, as in smp_affinity) as sets of CPU numbers.
std::vector<int> parse_cpu_list(const std::string& text);  // throws ShieldError
std::string format_cpu_list(const std::vector<int>& cpus);
std::vector<int> parse_cpu_mask(const std::string& text);   // throws ShieldError
std::string format_cpu_mask(const std::vector<int>& cpus);  // hex, comma every 32 CPUs

// What one apply did; summary.json's `shield`.
struct ShieldReport {
  int cpu = -1;
  bool applied = false;  // the two cpusets were made and the tasks moved
  int tasks_moved = 0;   // threads moved from the root cpuset into hddservo_system
  std::vector<std::string> tasks_unmovable;  // "comm (tid): why", per-CPU kernel threads mostly
  int tasks_gone = 0;  // threads that exited between the listing and their move
  int irqs_moved = 0;  // IRQs whose affinity had the loop CPU and now does not
  std::vector<std::string> irqs_unmovable;  // "irq name: why"
  bool restored = false;                    // set by restore()
  double restored_at_s =
      -1.0;  // when the launch restored it, on the launch's clock (processes.*.ended_at_s); -1: not
  std::vector<std::string> problems;  // what went wrong on the way (empty when all went)
  nlohmann::json to_json() const;
};

// What one restore did (printed by `servo shield --reset`).
struct RestoreReport {
  bool had_state = false;       // a state file or a leftover cpuset was there
  int owner_pid = -1;           // the launch that applied it
  int tasks_returned = 0;       // threads moved back into the root cpuset
  int affinities_restored = 0;  // recorded affinities that had to be written back
  int irqs_restored = 0;  // masks written back: IRQs, default_smp_affinity, the workqueues' cpumask
  std::vector<std::string> problems;  // what could not be put back (the state file is then kept)
  bool complete() const { return problems.empty(); }
  std::string text() const;
};

class CpuShield {
 public:
  // owner_pid: the process whose death makes the shield stale (the launcher).
  CpuShield(int cpu, ShieldPaths paths = {}, KernelOps ops = KernelOps::real(),
            pid_t owner_pid = ::getpid());
  CpuShield(const CpuShield&) = delete;
  CpuShield& operator=(const CpuShield&) = delete;
  ~CpuShield();  // restores if applied and not yet restored

  // What apply would do, without a change: the cpusets' CPUs, the tasks and IRQs there now. Throws
  // ShieldError when it cannot apply (no cgroup v1 cpuset, the CPU not in the root's, no other CPU,
  // a shield already in place).
  std::string plan() const;
  // Throws ShieldError, with nothing changed, when plan() would; otherwise changes what it can and
  // records the rest in the report (a refused task or IRQ is not a failure).
  const ShieldReport& apply();
  // Idempotent; also called by the destructor. The report's `restored` tells whether all went back.
  RestoreReport restore();
  const ShieldReport& report() const { return report_; }
  bool applied() const { return applied_; }
  // The loop cpuset's and the system cpuset's `tasks` files (for kShieldLoopTasksEnv and the like).
  std::filesystem::path loop_tasks_file() const;
  std::filesystem::path system_tasks_file() const;

 private:
  void write_state(const nlohmann::json& state) const;
  int cpu_;
  ShieldPaths paths_;
  KernelOps ops_;
  pid_t owner_pid_;
  bool applied_ = false;
  ShieldReport report_;
};

// Restores from the state file (and removes leftover hddservo_* cpusets); idempotent: with nothing
// to restore it returns had_state false. Does not look at whether the owner is alive (`--reset` is
// the user's decision).
RestoreReport restore_shield(const ShieldPaths& paths = {},
                             const KernelOps& ops = KernelOps::real());

// Restores a shield whose owner is dead (its pid gone, or reused by another process); nullopt when
// there is no state file. Throws ShieldError when the owner is alive: the shield is another
// launch's.
std::optional<RestoreReport> recover_if_stale(const ShieldPaths& paths = {},
                                              const KernelOps& ops = KernelOps::real());

// `servo shield --status`: whether a shield is in place, whose, and what it moved.
std::string shield_status(const ShieldPaths& paths = {});

// The guardian: starts `shield_tool --guard PID` (hddservo_shield) in a session of its own (Ctrl-C
// does not reach it), its stdin a pipe whose write end only this process holds (close-on-exec, so
// no child inherits it). When this process ends, however it ends (SIGKILL, a crash), the guardian
// reads EOF and restores the shield if this process still owns it. Returns the guardian's pid;
// throws ShieldError.
pid_t start_shield_guardian(const std::filesystem::path& shield_tool);
// The guardian's side: blocks until EOF on `fd`, then restores the shield whose owner is `owner`
// (and nothing else). Returns the restore, or nullopt when there was nothing of owner's to restore.
std::optional<RestoreReport> guard_shield(int fd, pid_t owner, const ShieldPaths& paths = {},
                                          const KernelOps& ops = KernelOps::real());

// The start time (clock ticks since boot, field 22 of /proc/PID/stat) of a live task; nullopt if
// gone.
std::optional<long long> task_start_time(const ShieldPaths& paths, pid_t tid);

}  // namespace hddservo::launch
