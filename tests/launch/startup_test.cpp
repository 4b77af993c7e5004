// The start-up sequence (launch/startup.hpp): its steps run in order, one whose awaited event never
// comes stops it (the later steps never start), and the plan gives each process the argv the
// launcher always gave it.
#include "launch/startup.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <set>

#include "launch/launcher.hpp"

namespace hddservo::launch {
namespace {

namespace fs = std::filesystem;

// A launch stand-in: records every call; an awaited event "came" when it is in `arriving`.
class RecordingHost : public StartupHost {
 public:
  std::set<std::pair<std::string, std::string>> arriving;
  std::vector<std::string> calls;
  void before(const Step& s) override { calls.push_back("before " + s.name); }
  void start(const Step& s) override { calls.push_back("start " + s.name); }
  std::optional<std::string> await(const Step& s) override {
    if (!s.await.any()) return std::nullopt;
    calls.push_back("await " + s.await.process + " " + s.await.kind);
    if (arriving.count({s.await.process, s.await.kind})) return std::nullopt;
    return s.fails_with;
  }
};

Step step(const std::string& name, const std::string& awaited_kind, const std::string& fails_with) {
  Step s;
  s.name = name;
  if (!awaited_kind.empty()) s.await = Await{name, awaited_kind};
  s.fails_with = fails_with;
  return s;
}

TEST(Startup, StepsRunInOrderEachStartedOnlyAfterTheOneBeforeItCame) {
  RecordingHost host;
  host.arriving = {{"monitor", "ready"}, {"controller", "ready"}};
  const auto failure = run_startup(
      {step("monitor", "ready", "m"), step("controller", "ready", "c"), step("plant", "", "")},
      host);
  EXPECT_FALSE(failure.has_value());
  EXPECT_EQ(host.calls,
            (std::vector<std::string>{"before monitor", "start monitor", "await monitor ready",
                                      "before controller", "start controller",
                                      "await controller ready", "before plant", "start plant"}));
}

TEST(Startup, AStepWhoseEventNeverCameStopsTheSequenceWithItsFailure) {
  RecordingHost host;
  host.arriving = {{"monitor", "ready"}};  // the controller never announces itself
  const auto failure = run_startup({step("monitor", "ready", "the monitor did not start"),
                                    step("controller", "ready", "the controller did not start"),
                                    step("refgen", "ready", "r"), step("plant", "", "")},
                                   host);
  ASSERT_TRUE(failure.has_value());
  EXPECT_EQ(*failure, "the controller did not start");
  EXPECT_EQ(host.calls, (std::vector<std::string>{"before monitor", "start monitor",
                                                  "await monitor ready", "before controller",
                                                  "start controller", "await controller ready"}));
}

// The demo scenario (its first seek at 0.5 s) with every override the processes are given, so that
// the expected argv below are literal text.
scenario::ScenarioSpec demo(const std::string& transport) {
  scenario::Overrides o;
  o.transport = transport;
  o.spin_us = 5.0;
  o.early_wake_us = 30.0;
  o.time_scale = 2.0;
  o.duration_s = 1.0;
  return scenario::load_scenario(std::string(HDD_SOURCE_DIR) + "/config/scenarios/demo.yaml", o);
}

LaunchOptions options() {
  LaunchOptions o;
  o.scenario_abs = "/s/demo.yaml";
  o.out_dir = "/o";
  o.bin_dir = "/b";
  o.tools_dir = "/b/tools";
  o.log_level = "debug";
  return o;
}

std::vector<std::string> names(const std::vector<Step>& steps) {
  std::vector<std::string> n;
  for (const Step& s : steps) n.push_back(s.name);
  return n;
}

const Step& named(const std::vector<Step>& steps, const std::string& name) {
  for (const Step& s : steps)
    if (s.name == name) return s;
  throw std::runtime_error("no step " + name);
}

// Every process's scenario is the launch's resolved DIR/scenario.yaml, the overrides in it: none on
// its command line.
const std::string kResolved = "/o/scenario.yaml";
const std::vector<std::string> kHot{"--log-level", "debug"};

std::vector<std::string> cat(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

TEST(StartupPlan, OverLcmTheMonitorComesFirstAndThePlantLast) {
  const auto steps = startup_plan(demo("lcm"), options(), {});
  EXPECT_EQ(names(steps),
            (std::vector<std::string>{"monitor", "controller", "refgen", "seeks", "go", "plant"}));
  EXPECT_EQ(named(steps, "monitor").await.kind, "ready");
  EXPECT_EQ(named(steps, "monitor").fails_with, "the monitor did not start");
  EXPECT_FALSE(named(steps, "monitor").own_log);  // its status line is the launcher's
  EXPECT_EQ(named(steps, "go").await.process, "refgen");
  EXPECT_EQ(named(steps, "go").await.kind, "streaming");
  EXPECT_FALSE(named(steps, "plant").await.any());
}

TEST(StartupPlan, OverShmRoudiStartsFirstAndTheBridgeAfterTheMonitor) {
  const auto steps = startup_plan(demo("shm"), options(), {});
  EXPECT_EQ(names(steps), (std::vector<std::string>{"roudi", "monitor", "bridge", "controller",
                                                    "refgen", "seeks", "go", "plant"}));
  EXPECT_EQ(named(steps, "roudi").kind, StepKind::roudi);
  EXPECT_EQ(named(steps, "roudi").fails_with, "iceoryx RouDi did not start (see /o/roudi.log)");
}

// --spy-every N (and --spy-full, N = 1) reaches the bridge; without it the bridge picks its default
// by rate.
TEST(StartupPlan, TheLiveViewsDecimationIsPassedToTheBridgeOnlyWhenAsked) {
  const auto count = [](const std::vector<std::string>& argv, const std::string& word) {
    return std::count(argv.begin(), argv.end(), word);
  };
  const auto plain = startup_plan(demo("shm"), options(), {});
  EXPECT_EQ(count(named(plain, "bridge").argv, "--spy-every"), 0);
  LaunchOptions o = options();
  o.spy_every = 7;
  const std::vector<std::string> argv = named(startup_plan(demo("shm"), o, {}), "bridge").argv;
  const auto at = std::find(argv.begin(), argv.end(), "--spy-every");
  ASSERT_NE(at, argv.end());
  ASSERT_NE(at + 1, argv.end());
  EXPECT_EQ(*(at + 1), "7");
  EXPECT_EQ(count(named(startup_plan(demo("shm"), o, {}), "monitor").argv, "--spy-every"), 0)
      << "the log is the monitor's: complete";
}

TEST(StartupPlan, SplitStartsTheRelayAfterTheMonitorAndThePlantInTheDrivesNamespace) {
  LaunchOptions o = options();
  o.split = true;
  o.stress_args = "--cpu 2";
  const auto steps = startup_plan(demo("lcm"), o, {});
  EXPECT_EQ(names(steps), (std::vector<std::string>{"stress", "monitor", "relay", "controller",
                                                    "refgen", "seeks", "go", "plant"}));
  EXPECT_TRUE(named(steps, "relay").hosts_the_drive);
  EXPECT_TRUE(named(steps, "plant").in_drive_namespace);
  EXPECT_FALSE(named(steps, "controller").in_drive_namespace);
  // duration 1 s at time scale 2: 2 s of wall time, and 30 s more.
  EXPECT_EQ(named(steps, "stress").argv,
            (std::vector<std::string>{"stress-ng", "--cpu", "2", "--timeout", "32"}));
  EXPECT_EQ(named(steps, "relay").argv, cat({"/b/hddservo_relay", kResolved}, kHot));
}

TEST(StartupPlan, EachProcessGetsTheArgvTheLauncherGivesIt) {
  LaunchOptions o = options();
  o.quiet = true;
  o.plots = true;
  o.inject_delay_every = 100;
  o.inject_delay_us = 250;
  o.hold_on_miss = true;
  o.plant_wrapper = {"heaptrack", "-o", "/tmp/plant"};
  const auto faults =
      transport::parse_faults({"kill:refgen@0.2", "drop:position:0.1", "nan-control:every=50"});
  const auto steps = startup_plan(demo("lcm"), o, faults);
  EXPECT_EQ(named(steps, "monitor").argv,
            cat({"/b/hddservo_monitor", kResolved, "--out", "/o", "--mode", "launch", "--log",
                 "/o/run.lcmlog", "--quiet", "--plots"},
                kHot));
  std::vector<std::string> controller = cat({"/b/hddservo_controller", kResolved}, kHot);
  controller = cat(controller, {"--inject-delay-every", "100", "--inject-delay-us", "250",
                                "--hold-on-miss", "--fault", "nan-control:every=50"});
  EXPECT_EQ(named(steps, "controller").argv, controller);
  std::vector<std::string> plant =
      cat({"heaptrack", "-o", "/tmp/plant", "/b/hddservo_plant", kResolved}, kHot);
  plant = cat(plant, {"--fault", "drop:position:0.1"});
  EXPECT_EQ(named(steps, "plant").argv, plant);
  // Real-time: each loop's placement is its scenario's realtime.<process> (defaults: plant 80 on
  // CPU 1).
  EXPECT_EQ(named(steps, "plant").placement.cpu, 1);
  EXPECT_EQ(named(steps, "plant").placement.priority, 80);
}

TEST(StartupPlan, LockstepRunsEveryProcessWithoutRealTimeAndNoPlacement) {
  LaunchOptions o = options();
  o.lockstep = true;
  const auto steps = startup_plan(demo("lcm"), o, {});
  EXPECT_EQ(named(steps, "refgen").argv,
            cat({"/b/hddservo_refgen", kResolved, "--lockstep", "--no-rt"}, kHot));
  EXPECT_EQ(named(steps, "monitor").argv,
            cat({"/b/hddservo_monitor", kResolved, "--out", "/o", "--mode", "lockstep", "--log",
                 "/o/run.lcmlog", "--no-rt"},
                kHot));
  EXPECT_EQ(named(steps, "plant").placement.cpu, -1);
  EXPECT_EQ(named(steps, "plant").placement.priority, 0);
}

TEST(StartupPlan, ARogueStartsBeforeGoAndOutsideTheLaunchWhenItStandsForAStranger) {
  const auto spec = demo("lcm");
  const auto faults = transport::parse_faults({"rogue:control:count=5:kind=mixed@0.3"});
  const auto steps = startup_plan(spec, options(), faults);
  EXPECT_EQ(names(steps), (std::vector<std::string>{"monitor", "controller", "refgen", "seeks",
                                                    "rogue", "go", "plant"}));
  const Step& rogue = named(steps, "rogue");
  EXPECT_TRUE(rogue.without_launch_key);
  EXPECT_EQ(rogue.await.kind, "ready");
  // From sample 0.3 s / T.
  const std::string from = std::to_string(std::llround(0.3 / spec.sample_time_s));
  EXPECT_EQ(rogue.argv, cat({"/b/tools/hddservo_rogue", kResolved, "--count", "5", "--kind",
                             "mixed", "--from-sample", from},
                            kHot));
}

// One place applies the overrides: the launcher loads the scenario with them and writes the result
// as DIR/scenario.yaml (prepare_run_folder), and every process it starts is given that file and no
// override flag. Each child's file, loaded as the child loads it, holds the launcher's --duration,
// --transport,
// --time-scale, --spin-us and --early-wake-us, and so the launcher's samples.
TEST(StartupPlan, EveryProcessLoadsTheLaunchersOverridesFromTheResolvedScenario) {
  const fs::path dir = fs::temp_directory_path() / ("hdd_resolved_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  scenario::Overrides overrides;
  overrides.duration_s = 0.0375;
  overrides.transport = "lcm";
  overrides.time_scale = 3.0;
  overrides.spin_us = 7.5;
  overrides.early_wake_us = 12.0;
  const std::string demo_yaml = std::string(HDD_SOURCE_DIR) + "/config/scenarios/demo.yaml";
  const scenario::ScenarioSpec spec = scenario::load_scenario(demo_yaml, overrides);
  const scenario::ScenarioSpec file = scenario::load_scenario(demo_yaml);
  ASSERT_NE(file.duration_s, 0.0375);  // each override differs from the file's value
  ASSERT_NE(file.realtime.transport, TransportKind::lcm);
  ASSERT_NE(file.realtime.time_scale, 3.0);
  prepare_run_folder(dir.string(), spec);
  LaunchOptions o = options();
  o.out_dir = dir.string();
  o.split = true;  // the relay too
  o.stress_args = "--cpu 1";
  const auto faults = transport::parse_faults({"rogue:control:count=5:kind=mixed@0.01"});
  const auto steps = startup_plan(spec, o, faults);
  int processes = 0;
  for (const Step& step : steps) {
    if (step.argv.empty() || step.name == "stress") continue;
    ++processes;
    const std::string resolved = (dir / "scenario.yaml").string();
    ASSERT_GE(step.argv.size(), 2u) << step.name;
    EXPECT_EQ(step.argv[1], resolved) << step.name << " loads the launch's resolved scenario";
    for (const char* flag :
         {"--duration", "--transport", "--time-scale", "--spin-us", "--early-wake-us", "--shield"})
      EXPECT_EQ(std::count(step.argv.begin(), step.argv.end(), flag), 0)
          << step.name << " gets " << flag;
    const scenario::ScenarioSpec child = scenario::load_scenario(step.argv[1]);
    EXPECT_EQ(child.duration_s, 0.0375) << step.name;
    EXPECT_EQ(child.samples(), spec.samples()) << step.name;
    EXPECT_EQ(child.realtime.transport, TransportKind::lcm) << step.name;
    EXPECT_EQ(child.realtime.time_scale, 3.0) << step.name;
    EXPECT_EQ(child.realtime.spin_us, 7.5) << step.name;
    EXPECT_EQ(child.realtime.early_wake_us, 12.0) << step.name;
    EXPECT_EQ(scenario::wall_period_ns(child), scenario::wall_period_ns(spec)) << step.name;
  }
  // monitor, relay, controller, refgen, rogue, plant
  EXPECT_EQ(processes, 6);
  fs::remove_all(dir);
}

TEST(StartupPlan, ExactTextParsesBackToTheSameDouble) {
  for (double v : {0.1, 1.0 / 3.0, 2.5e-7, 123456.789}) EXPECT_EQ(std::stod(exact(v)), v);
  EXPECT_EQ(exact(5.0), "5");
}

}  // namespace
}  // namespace hddservo::launch
