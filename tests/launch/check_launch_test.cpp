// What the launcher checks before anything starts (launch/launcher.hpp check_launch): a split
// launch's transport, the fault specs against the launch, the scenario's overrides applied; and
// HDDSERVO_PLANT_WRAPPER's words (plant_wrapper_words).
#include <gtest/gtest.h>

#include <string>

#include "launch/launcher.hpp"

namespace hddservo::launch {
namespace {

const std::string kDemo = std::string(HDD_SOURCE_DIR) + "/config/scenarios/demo.yaml";

std::string refusal(const scenario::Overrides& overrides, const std::vector<std::string>& faults,
                    const LaunchOptions& o) {
  try {
    (void)check_launch(kDemo, overrides, faults, o);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(CheckLaunch, ASplitLaunchPutsTheHotChannelsOnLcmAndRefusesAnotherTransport) {
  LaunchOptions split;
  split.split = true;
  scenario::Overrides none;
  EXPECT_EQ(check_launch(kDemo, none, {}, split).spec.realtime.transport, TransportKind::lcm);
  scenario::Overrides shm;
  shm.transport = "shm";
  EXPECT_EQ(refusal(shm, {}, split),
            "--split: the link between the drive and the host is LCM udpm; expected --transport "
            "lcm or none, got --transport shm");
  EXPECT_EQ(check_launch(kDemo, shm, {}, LaunchOptions{}).spec.realtime.transport,
            TransportKind::shm);  // not split: as asked
}

TEST(CheckLaunch, AppliesTheOverridesAndParsesTheFaults) {
  scenario::Overrides o;
  o.duration_s = 0.25;
  const CheckedLaunch c = check_launch(kDemo, o, {"drop:position:0.1"}, LaunchOptions{});
  EXPECT_DOUBLE_EQ(c.spec.duration_s, 0.25);
  ASSERT_EQ(c.faults.size(), 1u);
  EXPECT_EQ(c.faults[0].process, "plant");
}

TEST(CheckLaunch, RefusesAFaultInLockstepAndAFaultThatDoesNotParse) {
  LaunchOptions lockstep;
  lockstep.lockstep = true;
  EXPECT_EQ(refusal({}, {"drop:position:0.1"}, lockstep),
            "--fault: expected a clocked launch, not --lockstep");
  EXPECT_EQ(refusal({}, {}, lockstep), "");
  EXPECT_NE(refusal({}, {"melt:plant"}, LaunchOptions{}).find("melt:plant"), std::string::npos);
}

TEST(PlantWrapperWords, SplitsOnBlanksAndGivesNoneWithoutAValue) {
  EXPECT_TRUE(plant_wrapper_words(nullptr).empty());
  EXPECT_TRUE(plant_wrapper_words("  ").empty());
  EXPECT_EQ(plant_wrapper_words(" heaptrack  -o /tmp/plant "),
            (std::vector<std::string>{"heaptrack", "-o", "/tmp/plant"}));
}

}  // namespace
}  // namespace hddservo::launch
