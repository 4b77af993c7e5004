// Two of the summary's rules that the launcher applies too (monitor/summary.hpp): a real-time
// loop's heap allocations fail the run, and the plant's safety report found elsewhere replaces the
// missing one.
#include <gtest/gtest.h>

#include "monitor/summary.hpp"

namespace hddservo::monitor {
namespace {

TEST(LoopAllocationsRule, AnyAllocationFailsAndNamesTheProcessAndAPluginLaw) {
  EXPECT_FALSE(loop_allocations_failure("relay", 0).has_value());
  EXPECT_EQ(loop_allocations_failure("relay", 3),
            "relay: 3 heap allocations in the real-time loop");
  EXPECT_EQ(loop_allocations_failure("controller", 1, "plugin:/tmp/law.so"),
            "controller: 1 heap allocations in the real-time loop (law plugin:/tmp/law.so)");
  // A built-in law's allocations are the controller's; a plugin law is named only for the
  // controller.
  EXPECT_EQ(loop_allocations_failure("controller", 2, "pd_lead"),
            "controller: 2 heap allocations in the real-time loop");
  EXPECT_EQ(loop_allocations_failure("plant", 2, "plugin:x"),
            "plant: 2 heap allocations in the real-time loop");
}

TEST(LoopAllocationsRule, AppliedToASummaryItFailsTheRunOnlyWhenTheLoopAllocated) {
  Summary s;
  judge_loop_allocations(s, "relay", 0);
  EXPECT_EQ(s.as_json(), nlohmann::json({{"passed", true}, {"failures", nlohmann::json::array()}}));
  judge_loop_allocations(s, "relay", 4);
  EXPECT_EQ(s.as_json(),
            nlohmann::json({{"passed", false},
                            {"failures", {"relay: 4 heap allocations in the real-time loop"}}}));
}

TEST(TakeSafetyReport, TheMissingReportsFailureIsWithdrawnAndTheFoundReportJudged) {
  Summary s;
  s.failures = {"seek 2 never settled", kNoSafetyReport};
  s.safety = nullptr;
  take_safety_report(s, {{"retracts", 0}, {"crash_stop_hits", 2}});
  EXPECT_EQ(
      s.as_json(),
      nlohmann::json(
          {{"passed", false},
           {"failures", {"seek 2 never settled", "plant: the head struck a crash stop 2 times"}},
           {"safety", {{"retracts", 0}, {"crash_stop_hits", 2}}}}));
  Summary clean;
  clean.failures = {kNoSafetyReport};
  clean.safety = nullptr;
  take_safety_report(clean, {{"retracts", 0}, {"crash_stop_hits", 0}});
  EXPECT_EQ(clean["failures"], nlohmann::json::array());
  EXPECT_EQ(clean["safety"], nlohmann::json({{"retracts", 0}, {"crash_stop_hits", 0}}));
}

}  // namespace
}  // namespace hddservo::monitor
