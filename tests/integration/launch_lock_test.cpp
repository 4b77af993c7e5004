// Launch hygiene (launch/launch_lock.hpp): a second `servo launch` on the CPUs of a running one, or
// into its output folder, is refused before it creates anything, with the other launch's pid and
// folder and exit status 3; the first one runs on undisturbed and its locks go with it.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "run_support.hpp"

namespace {

using namespace hddservo::integration;

namespace fs = std::filesystem;
const std::string kDemo = kSrc + "/config/scenarios/demo.yaml";

// Starts `cmd` in the background; netns_run, unshare and bash all exec, so the pid is the
// launcher's.
pid_t start(const std::string& cmd, const std::string& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", ("exec " + cmd + " >" + log + " 2>&1").c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

// Processes whose command line mentions `needle` (other than this test).
int processes_mentioning(const std::string& needle) {
  int n = 0;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos || std::stoi(name) == getpid())
      continue;
    std::string cmdline = slurp(e.path().string() + "/cmdline");
    for (char& c : cmdline)
      if (c == '\0') c = ' ';
    if (cmdline.find(needle) != std::string::npos) ++n;
  }
  return n;
}

// Every lock in `dir` can be taken now (nobody holds one).
bool all_free(const std::string& dir) {
  for (const auto& e : fs::directory_iterator(dir)) {
    const int fd = open(e.path().c_str(), O_RDWR);
    const bool free = fd >= 0 && flock(fd, LOCK_EX | LOCK_NB) == 0;
    if (fd >= 0) close(fd);
    if (!free) return false;
  }
  return true;
}

class LaunchLock : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = std::string(HDD_BINARY_DIR) + "/test_out/launch_lock";
    fs::remove_all(root_);
    fs::create_directories(root_ + "/locks");
    // A private lock folder: launches of other checkouts on this machine neither block nor see
    // these.
    setenv("HDDSERVO_LOCK_DIR", (root_ + "/locks").c_str(), 1);
  }
  void TearDown() override { unsetenv("HDDSERVO_LOCK_DIR"); }
  std::string launch(const std::string& out, const std::string& extra = "") const {
    return kSrc + "/tools/netns_run " + kBin + "/hddservo_launch " + kDemo +
           " --quiet --no-report " + extra + " --out " + out;
  }
  std::string root_;
};

TEST_F(LaunchLock, SecondLaunchOnTheSameCpusOrFolderIsRefusedAndTheFirstRunsOn) {
  const std::string first = root_ + "/first", second = root_ + "/second";
  const pid_t pid = start(launch(first, "--duration 2"), root_ + "/first.txt");
  ASSERT_GT(pid, 0);
  // The first launch holds CPU 1's lock once the file names it.
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (slurp(root_ + "/locks/cpu1.lock").find("pid " + std::to_string(pid)) ==
             std::string::npos &&
         std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_NE(slurp(root_ + "/locks/cpu1.lock").find("pid " + std::to_string(pid)), std::string::npos)
      << slurp(root_ + "/first.txt");

  // Same scenario, same CPUs (controller and refgen on 0, plant on 1), another folder.
  EXPECT_EQ(run(launch(second), root_ + "/second.txt"), 3);
  const std::string text = slurp(root_ + "/second.txt");
  EXPECT_NE(text.find("servo launch: refused: CPU 0 is taken by another launch: pid " +
                      std::to_string(pid) + ", output " + first),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("controller at SCHED_FIFO 79, refgen at SCHED_FIFO 70"), std::string::npos)
      << text;
  EXPECT_FALSE(fs::exists(second)) << "the refused launch created its output folder";
  EXPECT_EQ(processes_mentioning(second), 0) << "the refused launch left processes behind";

  // Not real-time, so no CPU claimed, but the same folder: refused too, and the folder left as it
  // is.
  EXPECT_EQ(run(launch(first, "--no-rt"), root_ + "/third.txt"), 3);
  const std::string third = slurp(root_ + "/third.txt");
  EXPECT_NE(third.find("refused: the output folder " + first + " is taken by another launch: pid " +
                       std::to_string(pid)),
            std::string::npos)
      << third;

  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  std::ifstream in(first + "/summary.json");
  ASSERT_TRUE(in.good()) << slurp(root_ + "/first.txt");
  const nlohmann::json summary = nlohmann::json::parse(in);
  // It ran to the end: every process stayed up until the plant's last sample (the launcher names
  // any that stopped early or was killed), and the plant's own count, when its report reached the
  // monitor (a monitor starved by a loaded machine loses messages), is 2 s at 5 kHz.
  const std::string first_text = slurp(root_ + "/first.txt");
  EXPECT_NE(first_text.find("summary: " + first + "/summary.json"), std::string::npos)
      << first_text;
  for (const char* early :
       {"stopped during the run", "did not finish in time", "killed by signal", "did not start"})
    EXPECT_EQ(first_text.find(early), std::string::npos) << first_text;
  if (summary["timing"].contains("plant")) {
    const auto& plant = summary["timing"]["plant"];
    EXPECT_EQ(plant["cycles"].get<int64_t>() + plant["overruns"].get<int64_t>(), 10000)
        << first_text;
  }
  EXPECT_TRUE(fs::exists(first + "/run.lcmlog"));
  EXPECT_TRUE(all_free(root_ + "/locks")) << "the first launch's locks outlived it";
}

// A lock held by something else (here this test, as a launch would hold it) is named in the
// refusal; nothing of the refused launch is left.
TEST_F(LaunchLock, RefusalNamesTheHolderFromItsLockFile) {
  const std::string lock = root_ + "/locks/cpu1.lock";
  const int fd = open(lock.c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(flock(fd, LOCK_EX | LOCK_NB), 0);
  const std::string record = "pid 4242\nout /somewhere/else\nscenario /x/y.yaml\n";
  ASSERT_EQ(write(fd, record.data(), record.size()), static_cast<ssize_t>(record.size()));
  const std::string out = root_ + "/refused";
  EXPECT_EQ(run(launch(out), root_ + "/refused.txt"), 3);
  const std::string text = slurp(root_ + "/refused.txt");
  EXPECT_NE(
      text.find(
          "CPU 1 is taken by another launch: pid 4242, output /somewhere/else, scenario /x/y.yaml"),
      std::string::npos)
      << text;
  EXPECT_NE(text.find("plant at SCHED_FIFO 80"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(out));
  // It took CPU 0's lock before it found CPU 1 taken; it gave it back.
  close(fd);
  EXPECT_TRUE(all_free(root_ + "/locks"));
}

// A split launch's relay runs at SCHED_FIFO on CPU 0 beside the controller (realtime.relay): its
// CPU is claimed with theirs, so a launch that holds CPU 0 refuses it, naming the relay.
TEST_F(LaunchLock, ASplitLaunchClaimsTheRelaysCpuWithTheControllers) {
  const std::string lock = root_ + "/locks/cpu0.lock";
  const int fd = open(lock.c_str(), O_RDWR | O_CREAT, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(flock(fd, LOCK_EX | LOCK_NB), 0);
  const std::string out = root_ + "/split_refused";
  EXPECT_EQ(run(launch(out, "--split"), root_ + "/split_refused.txt"), 3);
  const std::string text = slurp(root_ + "/split_refused.txt");
  EXPECT_NE(text.find("CPU 0 is taken by another launch"), std::string::npos) << text;
  EXPECT_NE(
      text.find("controller at SCHED_FIFO 79, refgen at SCHED_FIFO 70, relay at SCHED_FIFO 82"),
      std::string::npos)
      << text;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(processes_mentioning(out), 0);
  close(fd);
}

}  // namespace
