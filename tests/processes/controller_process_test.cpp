// The controller process's pieces (processes/controller_process.hpp): its command line, its loop
// counters from the node's counts, and the events of its loop's end, on the demo scenario's law.
#include "processes/controller_process.hpp"

#include <gtest/gtest.h>

namespace hddservo {
namespace {

const std::string kDemo = std::string(HDD_SOURCE_DIR) + "/config/scenarios/demo.yaml";

TEST(ControllerOptions, TakesTheFlagsTheLauncherPasses) {
  CLI::App app;
  ControllerOptions o;
  o.add_to(app);
  const char* argv[] = {"controller", "run/scenario.yaml", "--lockstep", "--hold-on-miss",
                        "--fault",    "dup:control:0.1",   "--no-rt",    "--inject-delay-every",
                        "7",          "--inject-delay-us", "30"};
  app.parse(static_cast<int>(std::size(argv)), argv);
  EXPECT_TRUE(o.lockstep);
  EXPECT_TRUE(o.hold_on_miss);
  EXPECT_TRUE(o.no_rt);
  EXPECT_EQ(o.process.scenario_path, "run/scenario.yaml");
  EXPECT_EQ(o.inject_delay.every, 7);
  EXPECT_EQ(o.inject_delay.us, 30);
  ASSERT_EQ(o.faults.parse("controller").size(), 1u);
}

TEST(ControllerLoopCounts, EachCounterComesFromItsNodeCount) {
  controller::ControllerNodeCounts c;
  c.answered = 11;
  c.late = 2;
  c.missing_references = 3;
  c.bad_inputs = 4;
  c.superseded = 5;
  c.position_old = 6;
  c.reference_bad_range = 7;
  const LoopCounters::Snapshot s = controller_loop_counts(c, 42);
  EXPECT_EQ(s.cycles, 11);
  EXPECT_EQ(s.deadline_misses, 2);
  EXPECT_EQ(s.missing_inputs, 3);
  EXPECT_EQ(s.bad_inputs, 4);
  EXPECT_EQ(s.skipped_inputs, 5);
  EXPECT_EQ(s.refused_inputs, 6 + 7);  // refused positions and references
  EXPECT_EQ(s.last_seq, 42);
  EXPECT_EQ(s.overruns, 0);
}

struct ControllerParts {
  scenario::ScenarioSpec spec = scenario::load_scenario(kDemo);
  PlantDesignModel design = scenario::build_design_model(spec);
  std::unique_ptr<controller::ControlLaw> law = scenario::build_law(spec, design);
  controller::ControllerNode node{*law, scenario::controller_node_config(spec, false, true)};
};

TEST(ControllerEndEvents, CountsThenStoppedWithoutFaults) {
  ControllerParts p;
  const transport::ControlFaultInjector none({}, 100);
  const std::vector<ProcessEvent> e = controller_end_events(p.node, 3, "", none);
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[0].kind, "counts");
  EXPECT_EQ(e[0].text, controller::counts_json(p.node.counts(), 3));
  EXPECT_EQ(e[0].seq, p.node.last_answered());
  EXPECT_EQ(e[1].kind, "stopped");
  EXPECT_EQ(e[1].text, controller::describe(p.node.counts()) + ", wrong-type messages 3");
  EXPECT_EQ(e[1].seq, p.node.last_answered());
}

TEST(ControllerEndEvents, TheFaultStagesAndTheCorruptersCountsComeBeforeStopped) {
  ControllerParts p;
  const transport::ControlFaultInjector corrupt(transport::parse_faults({"nan-control:every=5"}),
                                                100);
  const std::vector<ProcessEvent> e =
      controller_end_events(p.node, 0, R"({"injector":"controller"})", corrupt);
  ASSERT_EQ(e.size(), 4u);
  EXPECT_EQ(e[1].kind, "fault_counts");
  EXPECT_EQ(e[1].text, R"({"injector":"controller"})");
  EXPECT_EQ(e[1].seq, -1);
  EXPECT_EQ(e[2].kind, "fault_counts");
  EXPECT_EQ(e[2].text, corrupt.counts_json());
  EXPECT_EQ(e[3].kind, "stopped");
}

}  // namespace
}  // namespace hddservo
