// The launch lock (launch/launch_lock.hpp) within one process: flock(2) locks belong to an open
// file, so a second LaunchLocks on the same files is refused exactly as a second launcher would be.
#include "launch/launch_lock.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>

namespace hddservo::launch {
namespace {
namespace fs = std::filesystem;

class LaunchLockUnit : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("launch_lock_unit_" + std::to_string(getpid()));
    fs::remove_all(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string locks() const { return (dir_ / "locks").string(); }
  std::string out(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

const std::vector<RtClaim> kPlantOnCpu1{
    {"plant", 1, 80}, {"controller", 0, 79}, {"monitor", -1, 0}};

TEST_F(LaunchLockUnit, TakesOneLockPerRealTimeCpuAndOneForTheFolderAndRecordsItsOwner) {
  const LaunchLocks held(kPlantOnCpu1, out("a"), "demo.yaml", locks());
  EXPECT_EQ(held.count(),
            3u);  // CPU 0, CPU 1, the folder; the monitor (not real-time) claims no CPU
  std::ifstream in(locks() + "/cpu1.lock");
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  EXPECT_EQ(text, "pid " + std::to_string(getpid()) + "\nout " +
                      fs::weakly_canonical(out("a")).string() + "\nscenario demo.yaml\n");
}

TEST_F(LaunchLockUnit, ASecondLaunchOnATakenCpuIsRefusedNamingTheHolderAndTakesNothing) {
  const LaunchLocks first(kPlantOnCpu1, out("a"), "first.yaml", locks());
  try {
    LaunchLocks second({{"plant", 1, 60}}, out("b"), "second.yaml", locks());
    FAIL() << "the second launch was not refused";
  } catch (const LaunchBusy& e) {
    const std::string what = e.what();
    EXPECT_NE(
        what.find("CPU 1 is taken by another launch: pid " + std::to_string(getpid()) +
                  ", output " + fs::weakly_canonical(out("a")).string() + ", scenario first.yaml"),
        std::string::npos)
        << what;
    EXPECT_NE(what.find("This launch wants it for plant at SCHED_FIFO 60."), std::string::npos)
        << what;
  }
  // The refused launch released what it had taken: its folder is free.
  const LaunchLocks other_folder(std::vector<RtClaim>{}, out("b"), "third.yaml", locks());
  EXPECT_EQ(other_folder.count(), 1u);
}

TEST_F(LaunchLockUnit, TheSameFolderIsRefusedEvenWithoutRealTime) {
  const LaunchLocks first(std::vector<RtClaim>{}, out("a"), "first.yaml", locks());
  EXPECT_THROW(LaunchLocks(std::vector<RtClaim>{}, out("a"), "second.yaml", locks()), LaunchBusy);
}

TEST_F(LaunchLockUnit, LocksGoWithTheirHolder) {
  { const LaunchLocks first(kPlantOnCpu1, out("a"), "first.yaml", locks()); }
  const LaunchLocks again(kPlantOnCpu1, out("a"), "again.yaml", locks());
  EXPECT_EQ(again.count(), 3u);
}

TEST(LaunchLockClaims, ASplitLaunchAlsoClaimsTheRelaysCpu) {
  const auto spec =
      scenario::load_scenario(std::string(HDD_SOURCE_DIR) + "/config/scenarios/demo.yaml");
  std::vector<std::string> names;
  for (const auto& c : rt_claims(spec, true)) names.push_back(c.process);
  EXPECT_EQ(names, (std::vector<std::string>{"plant", "controller", "refgen", "monitor", "relay"}));
  EXPECT_EQ(rt_claims(spec, false).size(), 4u);
  EXPECT_EQ(rt_claims(spec, true).back().cpu, spec.realtime.relay.cpu);
}

}  // namespace
}  // namespace hddservo::launch
