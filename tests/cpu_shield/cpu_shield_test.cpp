// The CPU shield (launch/cpu_shield.hpp) on a fake cgroup v1 cpuset tree and a fake /proc in a
// temporary folder, with a model of the kernel (FakeKernel) behind KernelOps: a write of a thread
// id to a cpuset's `tasks` moves it there from wherever it was and sets its Cpus_allowed_list to
// the cpuset's CPUs (as cpuset_attach does), a kernel thread is refused with EINVAL, a managed IRQ
// with EIO, an exited thread with ESRCH, a cpuset with tasks cannot be removed (EBUSY). Nothing
// here touches the machine.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <set>

#include "launch/cpu_shield.hpp"

using namespace hddservo::launch;
namespace fs = std::filesystem;
using ::testing::HasSubstr;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
void put(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

std::vector<pid_t> tasks_of(const fs::path& tasks_file) {
  std::vector<pid_t> t;
  std::ifstream in(tasks_file);
  for (long long x; in >> x;) t.push_back(static_cast<pid_t>(x));
  return t;
}

// Every file of a tree and its contents: "the machine as it was" for an exact comparison. A `tasks`
// file is a set (the kernel lists a cpuset's tasks in no particular order): compared sorted.
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    std::string text = e.is_directory() ? "" : slurp(e.path());
    if (e.path().filename() == "tasks") {
      std::vector<pid_t> t = tasks_of(e.path());
      std::sort(t.begin(), t.end());
      text.clear();
      for (pid_t x : t) text += std::to_string(x) + " ";
    }
    files[fs::relative(e.path(), dir).string() + (e.is_directory() ? "/" : "")] = text;
  }
  return files;
}

struct FakeMachine {
  fs::path dir, cpusets, proc, state;
  std::set<pid_t> kernel_threads;  // refused with EINVAL (PF_NO_SETAFFINITY)
  std::set<int> managed_irqs;      // refused with EIO
  int writes = 0;                  // kernel writes made (cgroup, IRQ and affinity)
  int crash_at_write = -1;  // _exit(0) at this write: a launcher dying mid-apply (forked tests)

  FakeMachine() {
    char tmpl[] = "/tmp/hddservo-shield-test-XXXXXX";
    dir = mkdtemp(tmpl);
    cpusets = dir / "machine" / "cpuset";
    proc = dir / "machine" / "proc";
    state = dir / "run";
    put(cpusets / "cpuset.cpus", "0-3\n");
    put(cpusets / "cpuset.effective_cpus", "0-3\n");
    put(cpusets / "cpuset.mems", "0\n");
    put(cpusets / "cpuset.cpu_exclusive", "1\n");
    put(cpusets / "cpuset.sched_load_balance", "1\n");
    put(cpusets / "tasks", "");
    put(proc / "irq" / "default_smp_affinity", "f\n");
    put(dir / "machine" / "workqueue" / "cpumask", "f\n");
  }
  ~FakeMachine() { fs::remove_all(dir); }

  void add_task(pid_t tid, const std::string& comm, const std::string& cpus, long long start = 1000,
                bool kernel = false) {
    put(proc / std::to_string(tid) / "stat",
        std::to_string(tid) + " (" + comm + ") S 2 0 0 0 -1 " + (kernel ? "2129984" : "4194560") +
            " 0 0 0 0 0 0 0 0 20 0 1 0 " + std::to_string(start) + " 0 0\n");
    put(proc / std::to_string(tid) / "status",
        "Name:\t" + comm + "\nCpus_allowed_list:\t" + cpus + "\n");
    std::ofstream(cpusets / "tasks", std::ios::app) << tid << "\n";
    if (kernel) kernel_threads.insert(tid);
  }
  void end_task(pid_t tid) {
    fs::remove_all(proc / std::to_string(tid));
    for (const auto& e : fs::recursive_directory_iterator(cpusets))
      if (e.path().filename() == "tasks") remove_from(e.path(), tid);
  }
  void add_irq(int irq, const std::string& name, const std::string& mask, bool managed = false) {
    put(proc / "irq" / std::to_string(irq) / "smp_affinity", mask + "\n");
    fs::create_directories(proc / "irq" / std::to_string(irq) / name);
    if (managed) managed_irqs.insert(irq);
  }
  std::string cpus_allowed(pid_t tid) const {
    std::ifstream in(proc / std::to_string(tid) / "status");
    for (std::string line; std::getline(in, line);)
      if (line.rfind("Cpus_allowed_list:", 0) == 0) return line.substr(line.find('\t') + 1);
    return "";
  }
  void set_cpus_allowed(pid_t tid, const std::string& cpus) {
    std::string status = slurp(proc / std::to_string(tid) / "status");
    status =
        status.substr(0, status.find("Cpus_allowed_list:")) + "Cpus_allowed_list:\t" + cpus + "\n";
    put(proc / std::to_string(tid) / "status", status);
  }
  static void remove_from(const fs::path& tasks_file, pid_t tid) {
    std::string kept;
    for (pid_t t : tasks_of(tasks_file))
      if (t != tid) kept += std::to_string(t) + "\n";
    std::ofstream(tasks_file) << kept;
  }

  void count_write() {
    if (++writes == crash_at_write) _exit(0);
  }
  KernelOps ops() {
    KernelOps k;
    k.write = [this](const fs::path& file, const std::string& text) {
      count_write();
      if (!fs::exists(file.parent_path())) return ENOENT;
      if (file.filename() == "tasks") {
        const pid_t tid = static_cast<pid_t>(std::stoll(text));
        if (!fs::exists(proc / std::to_string(tid))) return ESRCH;
        if (kernel_threads.count(tid)) return EINVAL;
        for (const auto& e : fs::recursive_directory_iterator(cpusets))
          if (e.path().filename() == "tasks") remove_from(e.path(), tid);
        std::ofstream(file, std::ios::app) << tid << "\n";
        set_cpus_allowed(tid, slurp(file.parent_path() / "cpuset.cpus")
                                  .substr(0, slurp(file.parent_path() / "cpuset.cpus").find('\n')));
        return 0;
      }
      if (file.filename() == "smp_affinity" &&
          managed_irqs.count(std::stoi(file.parent_path().filename().string())))
        return EIO;
      std::ofstream(file) << text << "\n";
      return 0;
    };
    k.make_dir = [this](const fs::path& d) {
      count_write();
      if (!fs::create_directory(d)) return EEXIST;
      std::ofstream(d / "tasks");  // cgroupfs makes a cpuset's files with it
      return 0;
    };
    k.remove_dir = [this](const fs::path& d) {
      count_write();
      if (!fs::exists(d)) return ENOENT;
      if (!tasks_of(d / "tasks").empty()) return EBUSY;
      fs::remove_all(d);
      return 0;
    };
    k.set_affinity = [this](pid_t tid, const std::string& cpus) {
      count_write();
      if (!fs::exists(proc / std::to_string(tid))) return ESRCH;
      set_cpus_allowed(tid, cpus);
      return 0;
    };
    return k;
  }
  ShieldPaths paths() const {
    return {cpusets, proc, state, dir / "machine" / "workqueue" / "cpumask"};
  }

  // A machine like this VM's, on 4 CPUs: user tasks, a movable kernel thread (kthreadd), per-CPU
  // kernel threads, IRQs on every CPU, one pinned to CPU 2 already, one the kernel manages; and the
  // launcher.
  static constexpr pid_t kLauncher = 4242;
  void populate() {
    add_task(1, "systemd", "0-3", 5);
    add_task(2, "kthreadd", "0-3", 5);
    add_task(15, "ksoftirqd/0", "0", 7, true);
    add_task(21, "ksoftirqd/1", "1", 7, true);
    add_task(22, "migration/1", "1", 7, true);
    add_task(300, "sshd", "0-3", 90);
    add_task(301, "make", "0,1", 95);  // a task with an affinity of its own
    add_task(kLauncher, "hddservo_launch", "0,2-3", 100);
    add_irq(24, "ACPI:Ged", "f");
    add_irq(26, "ttyS0", "2");
    add_irq(36, "virtio1-req.0", "2", false);
    add_irq(41, "virtio3-rx", "f", true);
    add_irq(50, "only-cpu-1", "2");
  }
};

// Runs body in a child process (a launcher that may die at any point) and waits for it.
template <class Body>
void in_child(Body body) {
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    body();
    _exit(0);
  }
  int st = 0;
  waitpid(pid, &st, 0);
  ASSERT_TRUE(WIFEXITED(st)) << "the child died by a signal";
}

}  // namespace

TEST(CpuMasks, ListsAndHexMasksRoundTrip) {
  EXPECT_EQ(parse_cpu_list("0-2,5\n"), (std::vector<int>{0, 1, 2, 5}));
  EXPECT_EQ(format_cpu_list({0, 1, 2, 5, 7, 8}), "0-2,5,7-8");
  EXPECT_EQ(parse_cpu_mask("3"), (std::vector<int>{0, 1}));
  EXPECT_EQ(parse_cpu_mask("00000001,80000000"), (std::vector<int>{31, 32}));
  EXPECT_EQ(format_cpu_mask({31, 32}), "1,80000000");
  EXPECT_EQ(format_cpu_mask({0}), "1");
  EXPECT_THROW(parse_cpu_list("0-x"), ShieldError);
  EXPECT_THROW(parse_cpu_mask("3g"), ShieldError);
}

TEST(CpuShield, ApplyMovesEveryMovableTaskAndRecordsTheOnesTheKernelRefuses) {
  FakeMachine m;
  m.populate();
  CpuShield shield(1, m.paths(), m.ops(), FakeMachine::kLauncher);
  const ShieldReport& r = shield.apply();
  EXPECT_TRUE(r.applied);
  // 8 tasks: 3 per-CPU kernel threads stay, 5 move.
  EXPECT_EQ(r.tasks_moved, 5);
  EXPECT_EQ(tasks_of(m.cpusets / "tasks"), (std::vector<pid_t>{15, 21, 22}));
  EXPECT_EQ(tasks_of(m.cpusets / "hddservo_system" / "tasks"),
            (std::vector<pid_t>{1, 2, 300, 301, FakeMachine::kLauncher}));
  EXPECT_TRUE(tasks_of(m.cpusets / "hddservo_loop" / "tasks").empty());
  // Only the ones that can run on the loop CPU are listed: ksoftirqd/0 is on CPU 0 anyway.
  ASSERT_EQ(r.tasks_unmovable.size(), 2u);
  EXPECT_THAT(r.tasks_unmovable[0], HasSubstr("ksoftirqd/1 (21): Invalid argument"));
  EXPECT_THAT(r.tasks_unmovable[1], HasSubstr("migration/1 (22)"));
  EXPECT_EQ(m.cpus_allowed(300), "0,2-3")
      << "the kernel sets a moved task's affinity to its cpuset's CPUs";
  EXPECT_EQ(slurp(m.cpusets / "hddservo_loop" / "cpuset.cpus"), "1\n");
  EXPECT_EQ(slurp(m.cpusets / "hddservo_loop" / "cpuset.cpu_exclusive"), "1\n");
  EXPECT_EQ(slurp(m.cpusets / "hddservo_system" / "cpuset.cpus"), "0,2-3\n");
  EXPECT_EQ(slurp(m.cpusets / "cpuset.sched_load_balance"), "0\n");
  const nlohmann::json j = r.to_json();
  EXPECT_EQ(j["cpu"], 1);
  EXPECT_EQ(j["tasks_moved"], 5);
  EXPECT_EQ(j["tasks_unmovable"].size(), 2u);
  EXPECT_EQ(j["restored"], false);
}

TEST(CpuShield, IrqMasksLoseTheLoopCpuAndComeBackExactly) {
  FakeMachine m;
  m.populate();
  const auto before = snapshot(m.dir / "machine");
  CpuShield shield(1, m.paths(), m.ops(), FakeMachine::kLauncher);
  const ShieldReport& r = shield.apply();
  // f -> d (CPUs 0,2,3); 2 (only CPU 1) -> the system's CPUs d; the managed one is refused.
  EXPECT_EQ(slurp(m.proc / "irq" / "24" / "smp_affinity"), "d\n");
  EXPECT_EQ(slurp(m.proc / "irq" / "26" / "smp_affinity"), "d\n");
  EXPECT_EQ(slurp(m.proc / "irq" / "50" / "smp_affinity"), "d\n");
  EXPECT_EQ(slurp(m.proc / "irq" / "41" / "smp_affinity"), "f\n");
  EXPECT_EQ(slurp(m.proc / "irq" / "default_smp_affinity"), "d\n");
  EXPECT_EQ(slurp(m.dir / "machine" / "workqueue" / "cpumask"), "d\n")
      << "the unbound kworkers' CPUs";
  EXPECT_EQ(r.irqs_moved, 4);
  ASSERT_EQ(r.irqs_unmovable.size(), 1u);
  EXPECT_THAT(r.irqs_unmovable[0], HasSubstr("41 virtio3-rx: Input/output error"));
  const RestoreReport back = shield.restore();
  EXPECT_TRUE(back.complete()) << back.text();
  EXPECT_EQ(back.irqs_restored, 6) << "4 IRQs, default_smp_affinity and the workqueues' cpumask";
  EXPECT_EQ(snapshot(m.dir / "machine"), before) << "every file of the machine as it was";
  EXPECT_TRUE(shield.report().restored);
  EXPECT_FALSE(fs::exists(m.paths().state_file()));
}

TEST(CpuShield, RestorePutsEveryTaskBackWithItsAffinityAndIsIdempotent) {
  FakeMachine m;
  m.populate();
  const auto before = snapshot(m.dir / "machine");
  CpuShield shield(1, m.paths(), m.ops(), FakeMachine::kLauncher);
  shield.apply();
  EXPECT_EQ(m.cpus_allowed(301), "0,2-3");
  // During the run: a task forks in the system cpuset, one ends, the plant's loop thread joins the
  // loop's.
  m.add_task(500, "cc1plus", "0,2-3", 200);
  FakeMachine::remove_from(m.cpusets / "tasks", 500);
  std::ofstream(m.cpusets / "hddservo_system" / "tasks", std::ios::app) << 500 << "\n";
  m.add_task(600, "hddservo_plant", "1", 210);
  FakeMachine::remove_from(m.cpusets / "tasks", 600);
  std::ofstream(m.cpusets / "hddservo_loop" / "tasks", std::ios::app) << 600 << "\n";
  m.end_task(300);
  const RestoreReport r = shield.restore();
  EXPECT_TRUE(r.complete()) << r.text();
  EXPECT_EQ(r.tasks_returned, 6) << "1, 2, 301, the launcher, 500 and 600";
  EXPECT_EQ(m.cpus_allowed(301), "0,1") << "its own affinity back";
  EXPECT_EQ(m.cpus_allowed(1), "0-3");
  EXPECT_FALSE(fs::exists(m.cpusets / "hddservo_loop"));
  EXPECT_FALSE(fs::exists(m.cpusets / "hddservo_system"));
  std::set<pid_t> in_root;
  for (pid_t t : tasks_of(m.cpusets / "tasks")) in_root.insert(t);
  EXPECT_EQ(in_root, (std::set<pid_t>{1, 2, 15, 21, 22, 301, FakeMachine::kLauncher, 500, 600}));
  // Again, and through the free function: nothing to do, nothing changed.
  const auto after = snapshot(m.dir / "machine");
  const int writes = m.writes;
  EXPECT_TRUE(shield.restore().complete());
  const RestoreReport again = restore_shield(m.paths(), m.ops());
  EXPECT_FALSE(again.had_state);
  EXPECT_EQ(again.text(), "no CPU shield in place: nothing to restore");
  EXPECT_EQ(m.writes, writes);
  EXPECT_EQ(snapshot(m.dir / "machine"), after);
  // And the machine as before, but for the tasks that came (500, 600) and went (300) meanwhile.
  m.end_task(500);
  m.end_task(600);
  m.add_task(300, "sshd", "0-3", 90);
  EXPECT_EQ(snapshot(m.dir / "machine"), before);
}

TEST(CpuShield, ARestoreNeverSetsTheAffinityOfAThreadIdTakenByAnotherTask) {
  FakeMachine m;
  m.populate();
  CpuShield shield(1, m.paths(), m.ops(), FakeMachine::kLauncher);
  shield.apply();
  m.end_task(301);  // "make" (affinity 0,1) ends; a new task gets its id
  m.add_task(301, "newcomer", "0-3", 999);
  FakeMachine::remove_from(m.cpusets / "tasks", 301);
  std::ofstream(m.cpusets / "hddservo_system" / "tasks", std::ios::app) << 301 << "\n";
  m.set_cpus_allowed(301, "0,2-3");
  EXPECT_TRUE(shield.restore().complete());
  EXPECT_EQ(m.cpus_allowed(301), "0-3") << "the root's CPUs (set by the kernel), not make's 0,1";
}

TEST(CpuShield, ApplyRefusesWithNothingChangedWhenItCannot) {
  FakeMachine m;
  m.populate();
  const auto before = snapshot(m.dir / "machine");
  EXPECT_THAT(
      [&] {
        try {
          CpuShield(7, m.paths(), m.ops()).apply();
        } catch (const ShieldError& e) {
          return std::string(e.what());
        }
        return std::string();
      }(),
      HasSubstr("CPU 7 is not in the root cpuset's CPUs (0-3)"));
  // Another run's loop pinned to CPU 1 (a user task, not a per-CPU kernel thread): refused, named.
  m.add_task(777, "hddservo_plant", "1", 300);
  try {
    CpuShield(1, m.paths(), m.ops()).apply();
    ADD_FAILURE() << "applied over another run's loop";
  } catch (const ShieldError& e) {
    EXPECT_THAT(e.what(), HasSubstr("CPU 1 is taken: hddservo_plant (777) is pinned to it alone"));
  }
  EXPECT_EQ(snapshot(m.dir / "machine").size(), before.size() + 3) << "only the new task's files";
  m.end_task(777);
  ShieldPaths no_cpuset = m.paths();
  no_cpuset.cpuset_root = m.dir / "nowhere";
  EXPECT_THROW(CpuShield(1, no_cpuset, m.ops()).plan(), ShieldError);
  EXPECT_EQ(snapshot(m.dir / "machine"), before);
  EXPECT_FALSE(fs::exists(m.paths().state_file()));
  // A shield in place: a second one is refused, naming the state file and what to do.
  CpuShield first(1, m.paths(), m.ops(), FakeMachine::kLauncher);
  first.apply();
  try {
    CpuShield(1, m.paths(), m.ops()).apply();
    ADD_FAILURE() << "a second shield was applied";
  } catch (const ShieldError& e) {
    EXPECT_THAT(e.what(),
                HasSubstr("already in place (" + m.paths().state_file().string() + ", pid 4242)"));
    EXPECT_THAT(e.what(), HasSubstr("servo shield --reset"));
  }
}

TEST(CpuShield, AStateFileOfADeadLauncherIsRecoveredByTheNextLaunch) {
  FakeMachine m;
  m.populate();
  const auto before = snapshot(m.dir / "machine");
  in_child([&] {  // the launcher applies and dies (SIGKILL: no destructor, no restore)
    auto* leaked = new CpuShield(1, m.paths(), m.ops(), FakeMachine::kLauncher);
    leaked->apply();
    _exit(0);
  });
  ASSERT_TRUE(fs::exists(m.paths().state_file()));
  ASSERT_TRUE(fs::exists(m.cpusets / "hddservo_loop"));
  // Its pid still runs the launcher: the shield is its, and recovery refuses.
  EXPECT_THROW(recover_if_stale(m.paths(), m.ops()), ShieldError);
  EXPECT_THAT(shield_status(m.paths()),
              HasSubstr("CPU shield on CPU 1 (applied) by pid 4242, running"));
  // A zombie (SIGKILLed, its parent has not waited for it yet) is dead.
  {
    const fs::path stat = m.proc / std::to_string(FakeMachine::kLauncher) / "stat";
    const std::string alive = slurp(stat);
    std::string zombie = alive;
    zombie[zombie.find(") S ") + 2] = 'Z';
    put(stat, zombie);
    EXPECT_THAT(shield_status(m.paths()), HasSubstr("which is gone"));
    put(stat, alive);
  }
  // The pid now belongs to another process (its start time differs): stale.
  m.end_task(FakeMachine::kLauncher);
  m.add_task(FakeMachine::kLauncher, "bash", "0-3", 777);  // forked in the system cpuset
  FakeMachine::remove_from(m.cpusets / "tasks", FakeMachine::kLauncher);
  std::ofstream(m.cpusets / "hddservo_system" / "tasks", std::ios::app)
      << FakeMachine::kLauncher << "\n";
  EXPECT_THAT(shield_status(m.paths()),
              HasSubstr("which is gone: `servo shield --reset` restores"));
  const auto r = recover_if_stale(m.paths(), m.ops());
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(r->complete()) << r->text();
  EXPECT_FALSE(fs::exists(m.paths().state_file()));
  EXPECT_FALSE(recover_if_stale(m.paths(), m.ops()).has_value()) << "nothing left";
  // The machine as before, once the reused pid is the launcher's again (bash is in the root cpuset
  // too).
  EXPECT_EQ(tasks_of(m.cpusets / "tasks").size(), 8u);
  m.end_task(FakeMachine::kLauncher);
  m.add_task(FakeMachine::kLauncher, "hddservo_launch", "0,2-3", 100);
  EXPECT_EQ(snapshot(m.dir / "machine"), before);
}

// A launcher that dies at any point of apply (after the state file, between any two kernel writes)
// leaves a state from which the next launch restores the machine exactly.
TEST(CpuShield, ALauncherDyingAtAnyPointOfApplyIsRecoveredExactly) {
  int total_writes = 0;
  {
    FakeMachine m;
    m.populate();
    CpuShield(1, m.paths(), m.ops(), FakeMachine::kLauncher).apply();
    total_writes = m.writes;  // apply's writes, then restore's (the destructor)
  }
  ASSERT_GT(total_writes, 15);
  for (int crash_at = 1; crash_at <= total_writes; ++crash_at) {
    FakeMachine m;
    m.populate();
    const auto before = snapshot(m.dir / "machine");
    m.crash_at_write = crash_at;
    in_child([&] {
      auto* leaked = new CpuShield(1, m.paths(), m.ops(), FakeMachine::kLauncher);
      leaked->apply();
      leaked->restore();
    });
    m.crash_at_write = -1;
    m.end_task(FakeMachine::kLauncher);  // the launcher is dead
    const auto r = recover_if_stale(m.paths(), m.ops());
    if (r) {
      EXPECT_TRUE(r->complete()) << "crash at write " << crash_at << ": " << r->text();
    }
    m.add_task(FakeMachine::kLauncher, "hddservo_launch", "0,2-3", 100);  // for the comparison
    EXPECT_EQ(snapshot(m.dir / "machine"), before) << "crash at write " << crash_at;
    EXPECT_FALSE(fs::exists(m.paths().state_file())) << "crash at write " << crash_at;
  }
}

TEST(CpuShield, TheGuardianRestoresOnlyItsOwnersShieldOnceThePipeCloses) {
  FakeMachine m;
  m.populate();
  const auto before = snapshot(m.dir / "machine");
  CpuShield* leaked = new CpuShield(1, m.paths(), m.ops(), FakeMachine::kLauncher);
  leaked->apply();
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  close(fds[1]);  // the owner is gone
  EXPECT_FALSE(guard_shield(fds[0], FakeMachine::kLauncher + 1, m.paths(), m.ops()).has_value())
      << "not its shield";
  EXPECT_TRUE(fs::exists(m.paths().state_file()));
  const auto r = guard_shield(fds[0], FakeMachine::kLauncher, m.paths(), m.ops());
  close(fds[0]);
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(r->complete());
  EXPECT_EQ(snapshot(m.dir / "machine"), before);
}
