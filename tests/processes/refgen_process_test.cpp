// The refgen process's pieces (processes/refgen_process.hpp): its command line and its loop
// counters from the node's counts.
#include "processes/refgen_process.hpp"

#include <gtest/gtest.h>

namespace hddservo {
namespace {

TEST(RefgenOptions, TakesTheFlagsTheLauncherPasses) {
  CLI::App app;
  RefgenOptions o;
  o.add_to(app);
  const char* argv[] = {"refgen",  "run/scenario.yaml",     "--lockstep",  "--no-rt",
                        "--fault", "reorder:reference:0.2", "--log-level", "debug"};
  app.parse(static_cast<int>(std::size(argv)), argv);
  EXPECT_TRUE(o.lockstep);
  EXPECT_TRUE(o.no_rt);
  EXPECT_EQ(o.process.scenario_path, "run/scenario.yaml");
  EXPECT_EQ(o.process.log_level, "debug");
  ASSERT_EQ(o.faults.parse("refgen").size(), 1u);
  EXPECT_THROW(o.faults.parse("plant"), transport::FaultSpecError);  // not the plant's fault
}

TEST(RefgenLoopCounts, ACycleIsAnAcceptedPositionAndEveryRefusalCauseCounts) {
  refgen::RefgenNodeCounts c;
  c.positions = 20;
  c.wrong_sender = 1;
  c.old = 2;
  c.future = 4;
  c.bad_key = 8;
  c.resumed_after_stall = 3;
  c.runs_sent = 99;  // not a loop counter
  const LoopCounters::Snapshot s = refgen_loop_counts(c, 17);
  EXPECT_EQ(s.cycles, 20);
  EXPECT_EQ(s.refused_inputs, 1 + 2 + 4 + 8);
  EXPECT_EQ(s.skipped_inputs, 3);
  EXPECT_EQ(s.last_seq, 17);
  EXPECT_EQ(s.deadline_misses, 0);
  EXPECT_EQ(s.missing_inputs, 0);
}

}  // namespace
}  // namespace hddservo
