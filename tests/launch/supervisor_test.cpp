// The launcher's supervisor (launch/supervisor.hpp) on small system commands: /bin/true,
// /bin/false, sleep and sh. Every wait is bounded; no test sleeps for a fixed time to let a child
// get somewhere.
#include "launch/supervisor.hpp"

#include <gtest/gtest.h>
#include <sched.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>

#include "common/rt_loop.hpp"

namespace hddservo::launch {
namespace {

double seconds_since(int64_t t0_ns) { return static_cast<double>(monotonic_ns() - t0_ns) * 1e-9; }

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Waits (at most 5 s) until the child has exec'ed `comm`: from then on its signal dispositions are
// the ones that program keeps.
bool wait_until_running(pid_t pid, const std::string& comm) {
  const int64_t until = monotonic_ns() + 5'000'000'000;
  while (monotonic_ns() < until) {
    if (read_file("/proc/" + std::to_string(pid) + "/comm") == comm + "\n") return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return false;
}

TEST(Supervisor, TrueExitsZeroAndIsNamedByItsExitStatus) {
  Supervisor s;
  s.start("t", {"/bin/true"});
  ASSERT_TRUE(s.reap("t", true));
  const Child& c = s["t"];
  EXPECT_TRUE(c.exited);
  EXPECT_EQ(c.exit_code(), 0);
  EXPECT_FALSE(c.signal().has_value());
  EXPECT_TRUE(c.exited_zero());
  EXPECT_FALSE(c.stop_sent);
  EXPECT_EQ(describe_exit(c), "exit status 0");
  EXPECT_GE(c.cpu_s, 0.0);
}

TEST(Supervisor, FalseExitsOneAndIsNotACleanEnd) {
  Supervisor s;
  s.start("f", {"/bin/false"});
  ASSERT_TRUE(s.reap("f", true));
  EXPECT_EQ(s["f"].exit_code(), 1);
  EXPECT_FALSE(s["f"].exited_zero());
  EXPECT_EQ(describe_exit(s["f"]), "exit status 1");
}

TEST(Supervisor, ACommandThatCannotStartEndsWithStatus127AndSaysWhyInItsLog) {
  const std::string log = std::filesystem::temp_directory_path() /
                          ("supervisor_127_" + std::to_string(getpid()) + ".log");
  Supervisor s;
  s.start("x", {"/nonexistent/hddservo_nothing"}, {.log_path = log});
  ASSERT_TRUE(s.reap("x", true));
  EXPECT_EQ(s["x"].exit_code(), 127);
  EXPECT_NE(read_file(log).find("cannot start /nonexistent/hddservo_nothing"), std::string::npos)
      << read_file(log);
  std::filesystem::remove(log);
}

TEST(Supervisor, AChildsOutputGoesToItsLog) {
  const std::string log = std::filesystem::temp_directory_path() /
                          ("supervisor_log_" + std::to_string(getpid()) + ".log");
  Supervisor s;
  s.start("echo", {"sh", "-c", "echo out; echo err >&2"}, {.log_path = log});
  ASSERT_TRUE(s.reap("echo", true));
  EXPECT_EQ(read_file(log), "out\nerr\n");
  std::filesystem::remove(log);
}

TEST(Supervisor, SleepRunsUntilItsTimeAndIsReapedOnlyThen) {
  Supervisor s;
  const int64_t t0 = monotonic_ns();
  const Child& c = s.start("sleep", {"sleep", "0.3"});
  EXPECT_FALSE(s.reap("sleep"));  // running: not reaped yet
  EXPECT_EQ(s.running_pid("sleep"), c.pid);
  ASSERT_TRUE(s.wait_exit("sleep", 10.0));
  // sleep 0.3 ends no earlier than 0.3 s after it was started (10 ms for the clock's and exec's
  // rounding).
  EXPECT_GE(seconds_since(t0), 0.29);
  EXPECT_GE(static_cast<double>(c.ended_ns - t0) * 1e-9, 0.29);
  EXPECT_EQ(c.exit_code(), 0);
  EXPECT_EQ(s.running_pid("sleep"), -1);
  EXPECT_EQ(s.running_pid("nobody"), -1);
}

TEST(Supervisor, AChildKilledBySigkillIsNamedBySignal) {
  Supervisor s;
  const Child& c = s.start("victim", {"sleep", "30"});
  ASSERT_EQ(kill(c.pid, SIGKILL), 0);
  ASSERT_TRUE(s.reap("victim", true));
  EXPECT_EQ(c.signal(), SIGKILL);
  EXPECT_FALSE(c.exit_code().has_value());
  EXPECT_EQ(signal_name(*c.signal()), "SIGKILL");
  EXPECT_EQ(describe_exit(c), std::string("killed by signal ") + strsignal(SIGKILL));
  EXPECT_FALSE(c.stop_sent);  // killed by someone else, not stopped by the launcher
}

TEST(Supervisor, StopWithSigtermEndsASleepAtOnceAndMarksItStoppedByTheLauncher) {
  Supervisor s;
  s.start("sleep", {"sleep", "30"});
  ASSERT_TRUE(wait_until_running(s["sleep"].pid, "sleep"));
  const int64_t t0 = monotonic_ns();
  s.stop("sleep", SIGTERM, 5.0);
  EXPECT_LT(seconds_since(t0), 4.0);  // it ended on SIGTERM, long before the 5 s grace
  const Child& c = s["sleep"];
  EXPECT_TRUE(c.exited);
  EXPECT_EQ(c.signal(), SIGTERM);
  EXPECT_EQ(signal_name(SIGTERM), "SIGTERM");
  EXPECT_TRUE(c.stop_sent);
}

TEST(Supervisor, AChildThatIgnoresSigtermIsKilledAfterTheGracePeriod) {
  Supervisor s;
  // An ignored signal stays ignored across exec: this sleep ignores SIGTERM.
  s.start("stubborn", {"sh", "-c", "trap '' TERM; exec sleep 30"});
  ASSERT_TRUE(wait_until_running(s["stubborn"].pid, "sleep"));
  testing::internal::CaptureStderr();
  const int64_t t0 = monotonic_ns();
  s.stop("stubborn", SIGTERM, 0.3);
  const double took = seconds_since(t0);
  const std::string said = testing::internal::GetCapturedStderr();
  const Child& c = s["stubborn"];
  EXPECT_TRUE(c.exited);
  EXPECT_EQ(c.signal(), SIGKILL);  // SIGTERM did nothing; the escalation ended it
  EXPECT_TRUE(c.stop_sent);
  EXPECT_GE(took, 0.3);  // the whole grace period was given
  EXPECT_LT(took, 4.0);
  EXPECT_EQ(said, "launch: stubborn did not stop within 0.3 s; killing it\n");
}

TEST(Supervisor, StopSendsNothingToAChildThatHasEnded) {
  Supervisor s;
  s.start("t", {"/bin/true"});
  ASSERT_TRUE(s.wait_exit("t", 10.0));
  s.stop("t", SIGTERM, 1.0);
  EXPECT_FALSE(s["t"].stop_sent);
  EXPECT_EQ(s["t"].exit_code(), 0);
}

TEST(Supervisor, AnAdoptedChildIsReapedLikeTheOthers) {
  const pid_t pid = spawn({"/bin/false"});
  Supervisor s;
  s.adopt("roudi", pid);
  ASSERT_TRUE(s.reap("roudi", true));
  EXPECT_EQ(s["roudi"].pid, pid);
  EXPECT_EQ(s["roudi"].exit_code(), 1);
}

TEST(Supervisor, SignalNamesAreTheAbbreviationsAUserLooksUp) {
  EXPECT_EQ(signal_name(SIGSEGV), "SIGSEGV");
  EXPECT_EQ(signal_name(SIGABRT), "SIGABRT");
  EXPECT_EQ(signal_name(1000), "signal 1000");
}

// A /proc/PID/task/TID/stat line: "PID (COMM) STATE" then fields 4..52, with nice (19), rt_priority
// (40) and policy (41) set; the command holds a space and a closing parenthesis.
std::string stat_line(int nice, int rt_priority, int policy) {
  std::string s = "4242 (odd) name) S";
  for (int field = 4; field <= 52; ++field) {
    const int v = field == 19   ? nice
                  : field == 40 ? rt_priority
                  : field == 41 ? policy
                                : 1000 + field;
    s += ' ';
    s += std::to_string(
        v);  // not " " + to_string(v): g++ 12's -Wrestrict false positive (GCC bug 105329)
  }
  return s + "\n";
}

TEST(ProcParsing, TaskStatFieldsCountFromTheCommandsLastParenthesis) {
  const auto t = parse_task_stat(stat_line(-20, 81, SCHED_FIFO));
  ASSERT_TRUE(t.has_value());
  EXPECT_EQ(t->nice, -20);
  EXPECT_EQ(t->rt_priority, 81);
  EXPECT_EQ(t->policy, SCHED_FIFO);
  EXPECT_FALSE(parse_task_stat("4242 (cut) S 1 2 3").has_value());
  EXPECT_FALSE(parse_task_stat("no parenthesis").has_value());
}

TEST(ProcParsing, SchedulingKindsAreCountedMostUrgentFirst) {
  const std::vector<ThreadScheduling> threads{{SCHED_OTHER, 0, 0}, {SCHED_FIFO, 81, 0},
                                              {SCHED_OTHER, 0, 0}, {SCHED_OTHER, 0, -20},
                                              {SCHED_FIFO, 90, 0}, {SCHED_RR, 5, 0}};
  EXPECT_EQ(describe_scheduling(threads),
            "SCHED_FIFO 90 x1, SCHED_FIFO 81 x1, SCHED_RR 5 x1, SCHED_OTHER nice -20 x1, "
            "SCHED_OTHER nice 0 x2");
  EXPECT_EQ(describe_scheduling(std::vector<ThreadScheduling>{}), "");
}

TEST(ProcParsing, ThisProcessIsDescribedByItsOwnNiceAndCpus) {
  if (sched_getscheduler(0) != SCHED_OTHER)
    GTEST_SKIP() << "the test runs under a real-time policy";
  // One thread (gtest runs the tests in the main thread), at the nice value getpriority(2) gives.
  const int nice = getpriority(PRIO_PROCESS, 0);
  EXPECT_EQ(describe_scheduling(getpid()),
            std::string("SCHED_OTHER nice ") + std::to_string(nice) + " x1");
  // Cpus_allowed_list as ranges of the affinity mask sched_getaffinity(2) gives.
  cpu_set_t set;
  ASSERT_EQ(sched_getaffinity(0, sizeof set, &set), 0);
  std::string expected;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu) {
    if (!CPU_ISSET(cpu, &set)) continue;
    int last = cpu;
    while (last + 1 < CPU_SETSIZE && CPU_ISSET(last + 1, &set)) ++last;
    if (!expected.empty()) expected += ',';
    expected += std::to_string(cpu);
    if (last > cpu) {
      expected += '-';
      expected += std::to_string(last);
    }
    cpu = last;
  }
  EXPECT_EQ(cpus_allowed_list(getpid()), expected);
}

TEST(ProcParsing, AGoneProcessHasNoSchedulingAndNoCpus) {
  const pid_t pid = spawn({"/bin/true"});
  Supervisor s;
  s.adopt("t", pid);
  ASSERT_TRUE(s.reap("t", true));
  EXPECT_EQ(describe_scheduling(pid), "");
  EXPECT_EQ(cpus_allowed_list(pid), "");
}

}  // namespace
}  // namespace hddservo::launch
