// The CPU shield on this machine's cgroup v1 cpusets, for about a second (ctest label "root";
// skipped unless root, with a cpuset hierarchy, two CPUs, no shield in place and no real-time loop
// pinned to CPU 1 by another run). Applies a shield on CPU 1, checks that a child placed in the
// loop cpuset runs on CPU 1 only, that no user task is left in the root cpuset and that no IRQ that
// can move is left on CPU 1; restores, and checks that every task that was in the root cpuset
// before and still lives is in it again, and that every IRQ mask, the workqueues' cpumask and the
// root's load balancing are as before.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <map>
#include <set>
#include <thread>

#include "launch/cpu_shield.hpp"

using namespace hddservo::launch;
namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}
std::set<pid_t> tasks_of(const fs::path& tasks_file) {
  std::set<pid_t> t;
  std::ifstream in(tasks_file);
  for (long long x; in >> x;) t.insert(static_cast<pid_t>(x));
  return t;
}
// Field 9 of /proc/TID/stat, the flags; PF_KTHREAD = 0x00200000.
bool is_kernel_thread(pid_t tid) {
  const std::string stat = slurp("/proc/" + std::to_string(tid) + "/stat");
  const size_t close = stat.rfind(')');
  if (close == std::string::npos) return true;  // gone: not a user task left behind
  std::istringstream rest(stat.substr(close + 1));
  std::string f;
  for (int n = 3; rest >> f; ++n)
    if (n == 9) return (std::stoul(f) & 0x00200000UL) != 0;
  return true;
}
bool alive(pid_t tid) { return fs::exists("/proc/" + std::to_string(tid) + "/stat"); }
std::map<std::string, std::string> cpu_masks() {
  std::map<std::string, std::string> m;
  for (const auto& e : fs::directory_iterator("/proc/irq"))
    if (fs::exists(e.path() / "smp_affinity"))
      m[e.path().string()] = slurp(e.path() / "smp_affinity");
  m["default_smp_affinity"] = slurp("/proc/irq/default_smp_affinity");
  m["workqueue"] = slurp("/sys/devices/virtual/workqueue/cpumask");
  m["sched_load_balance"] = slurp("/sys/fs/cgroup/cpuset/cpuset.sched_load_balance");
  return m;
}
// A SCHED_FIFO/RR user thread whose only CPU is 1: another run's loop, which the shield would
// displace.
std::string foreign_loop_on_cpu1() {
  for (const auto& p : fs::directory_iterator("/proc")) {
    std::error_code ec;
    for (const auto& t : fs::directory_iterator(p.path() / "task", ec)) {
      const std::string status = slurp(t.path() / "status");
      if (status.find("Cpus_allowed_list:\t1\n") == std::string::npos) continue;
      const std::string stat = slurp(t.path() / "stat");
      const size_t close = stat.rfind(')');
      if (close == std::string::npos) continue;
      std::istringstream rest(stat.substr(close + 1));
      std::vector<std::string> f(3);
      for (std::string x; rest >> x;) f.push_back(x);
      if (f.size() > 41 && f[41] != "0" &&
          !is_kernel_thread(std::stoi(t.path().filename().string())))
        return stat.substr(0, close + 1);
    }
  }
  return "";
}

}  // namespace

TEST(CpuShieldOnThisMachine, AppliesOnCpu1ForASecondAndPutsEverythingBack) {
  const ShieldPaths paths;
  if (geteuid() != 0) GTEST_SKIP() << "needs root";
  if (!fs::exists(paths.cpuset_root / "cpuset.cpus"))
    GTEST_SKIP() << "no cgroup v1 cpuset at " << paths.cpuset_root;
  if (sysconf(_SC_NPROCESSORS_ONLN) < 2) GTEST_SKIP() << "one CPU";
  if (fs::exists(paths.state_file()))
    GTEST_SKIP() << "a shield is in place: " << shield_status(paths);
  if (const std::string loop = foreign_loop_on_cpu1(); !loop.empty())
    GTEST_SKIP() << "a real-time loop runs on CPU 1: " << loop;

  const std::set<pid_t> root_before = tasks_of(paths.cpuset_root / "tasks");
  const auto masks_before = cpu_masks();
  {
    CpuShield shield(1, paths);
    const ShieldReport& r = shield.apply();
    ASSERT_TRUE(r.applied);
    EXPECT_GT(r.tasks_moved, 0);
    EXPECT_EQ(slurp("/proc/self/cpuset"), "/hddservo_system\n");
    // Left in the root cpuset: kernel threads only (per-CPU, or unbound workqueue workers).
    for (pid_t t : tasks_of(paths.cpuset_root / "tasks"))
      EXPECT_TRUE(is_kernel_thread(t)) << "user task " << t << " left in the root";
    // Every IRQ off CPU 1 but the ones the kernel refused.
    size_t irqs_on_1 = 0;
    for (const auto& e : fs::directory_iterator("/proc/irq"))
      if (fs::exists(e.path() / "smp_affinity")) {
        const auto cpus = parse_cpu_mask(slurp(e.path() / "smp_affinity"));
        irqs_on_1 += std::count(cpus.begin(), cpus.end(), 1);
      }
    EXPECT_EQ(irqs_on_1, r.irqs_unmovable.size());
    // A process placed in the loop cpuset runs on CPU 1, and only there.
    const pid_t child = fork();
    if (child == 0) {
      std::ofstream(shield.loop_tasks_file()) << getpid() << "\n";
      const bool ok =
          slurp("/proc/self/cpuset") == "/hddservo_loop\n" &&
          slurp("/proc/self/status").find("Cpus_allowed_list:\t1\n") != std::string::npos;
      _exit(ok ? 0 : 1);
    }
    int st = 0;
    waitpid(child, &st, 0);
    EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0)
        << "the child was not in hddservo_loop on CPU 1";
    std::this_thread::sleep_for(std::chrono::seconds(1));
    const RestoreReport back = shield.restore();
    EXPECT_TRUE(back.complete()) << back.text();
    std::cout << "tasks moved " << r.tasks_moved << ", unmovable on CPU 1 "
              << r.tasks_unmovable.size() << ", IRQs moved " << r.irqs_moved << ", unmovable "
              << r.irqs_unmovable.size() << "; " << back.text() << "\n";
  }
  const std::set<pid_t> root_after = tasks_of(paths.cpuset_root / "tasks");
  for (pid_t t : root_before) {
    if (alive(t)) {
      EXPECT_TRUE(root_after.count(t)) << "task " << t << " is not back in the root cpuset";
    }
  }
  EXPECT_FALSE(fs::exists(paths.cpuset_root / kShieldLoopCpuset));
  EXPECT_FALSE(fs::exists(paths.cpuset_root / kShieldSystemCpuset));
  EXPECT_FALSE(fs::exists(paths.state_file()));
  EXPECT_EQ(cpu_masks(), masks_before);
  EXPECT_EQ(slurp("/proc/self/cpuset"), "/\n");
}
