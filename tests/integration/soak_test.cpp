// `servo soak` (tools/soak) on a short run: a 6 s launch at 10 kHz over shared memory whose log is
// then checked end to end. Nothing is lost in transport and the counts agree (the checks that a VM
// stall can break are reported but not required here), and the checks are the real ones: the same
// run with its log cut to a third fails them, naming what the replay no longer gives.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <string>

#include "run_support.hpp"

namespace hddservo::integration {
namespace {

TEST(Soak, ShortSoakAtTenKilohertzLosesNothingAndItsChecksCatchATruncatedLog) {
  const std::string dir = out_dir("soak");
  const int status =
      run(kSrc + "/tools/soak " + kBuild + " --minutes 0.1 --out " + dir, dir + "/soak.txt");
  const nlohmann::json soak = read_json(dir + "/soak.json");
  ASSERT_TRUE(soak.is_object()) << slurp(dir + "/soak.txt");
  EXPECT_TRUE(status == 0 || status == 1) << slurp(dir + "/soak.md");
  EXPECT_EQ(status == 0, soak["passed"].get<bool>()) << "the exit status says what soak.json says";
  EXPECT_EQ(soak["samples_expected"], 60000);  // 6 s at 10 kHz
  // A stall of this VM longer than the refgen's lead (6.4 ms) makes it skip samples, and one longer
  // than the watchdog's 5 ms past the control-ahead horizon latches a retract: real outcomes the
  // soak must report, but not this test's subject. Every other check (nothing lost in transport,
  // counts that agree, the replay) must hold whatever the timing.
  const std::set<std::string> depend_on_vm_stalls = {
      "every sample's reference is in the log (zero seq gaps)",
      "the head stayed in the stroke, no retract", "control misses = the plant's deadline misses"};
  std::set<std::string> names;
  for (const auto& c : soak["checks"]) {
    const std::string name = c["check"].get<std::string>();
    names.insert(name);
    if (depend_on_vm_stalls.count(name) == 0) {
      EXPECT_EQ(c["holds"], true) << name << ": " << c["detail"];
    }
  }
  for (const char* must :
       {"positions logged + positions from the truth = plant cycles",
        "controls logged = controller cycles", "control misses = the plant's deadline misses",
        "the monitor's intake lost nothing", "the bridge lost nothing",
        "replay gives the run's digest"})
    EXPECT_TRUE(names.count(must)) << "missing check: " << must;

  // The same run with its log cut to a third: the checks see it.
  const std::string cut = out_dir("soak_truncated");
  std::filesystem::copy(dir + "/launch", cut + "/launch", std::filesystem::copy_options::recursive);
  std::filesystem::copy_file(dir + "/soak.json", cut + "/soak.json");
  const auto log = cut + "/launch/run.lcmlog";
  std::filesystem::resize_file(log, std::filesystem::file_size(log) / 3);
  EXPECT_EQ(run(kSrc + "/tools/soak " + kBuild + " --check-only " + cut, cut + "/soak.txt"), 1)
      << slurp(cut + "/soak.txt");
  const nlohmann::json again = read_json(cut + "/soak.json");
  ASSERT_TRUE(again.is_object());
  EXPECT_FALSE(again["passed"].get<bool>());
  bool samples_check_failed = false;
  for (const auto& c : again["checks"])
    if (c["check"] == "replay gives the run's samples") samples_check_failed = c["holds"] == false;
  EXPECT_TRUE(samples_check_failed) << slurp(cut + "/soak.md");
}

}  // namespace
}  // namespace hddservo::integration
