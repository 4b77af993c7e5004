#include "scenario/scenario.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <fstream>

#include "scenario/run.hpp"

namespace hddservo::scenario {
namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;

const std::string kDemo = std::string(HDD_SOURCE_DIR) + "/config/scenarios/demo.yaml";

// Writes a scenario next to the real ones (so relative plant/controller paths resolve) and removes it.
struct TempScenario {
  std::string path;
  explicit TempScenario(const std::string& text, const std::string& name = "tmp_test") {
    path = std::string(HDD_SOURCE_DIR) + "/config/scenarios/." + name + "_" + std::to_string(::getpid()) + ".yaml";
    std::ofstream(path) << text;
  }
  ~TempScenario() { fs::remove(path); }
};

std::string base_text() {
  return "plant: ../plants/skeleton_double_integrator.yaml\n"
         "controller: ../controllers/pd_lead_skeleton.yaml\n"
         "refgen: { profile: min_jerk, max_acceleration: 5.0e7, acceleration_constant: 3.7449e9 }\n"
         "disturbances: { sensor_noise_sigma: 0.015, force_noise_sigma: 1.0e-4 }\n"
         "duration_s: 0.2\n";
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Scenario, DemoLoads) {
  const ScenarioSpec s = load_scenario(kDemo);
  EXPECT_EQ(s.name, "demo");
  EXPECT_DOUBLE_EQ(s.sample_time_s, 2e-4);
  ASSERT_EQ(s.seeks.size(), 2u);
  EXPECT_EQ(s.seeks[0].start_seq, 2500);  // 0.5 s at 5 kHz
  EXPECT_EQ(s.samples(), 50000);
}

TEST(Scenario, SameSeedSameNumbersBitForBit) {
  Overrides o;
  o.duration_s = 1.0;
  const SimResult a = simulate(load_scenario(kDemo, o));
  const SimResult b = simulate(load_scenario(kDemo, o));
  EXPECT_EQ(a.trace.measured, b.trace.measured);  // exact equality of doubles
  EXPECT_EQ(a.trace.u, b.trace.u);
  EXPECT_EQ(a.summary["digest"], b.summary["digest"]);
  o.seed = 8;
  const SimResult c = simulate(load_scenario(kDemo, o));
  EXPECT_NE(a.summary["digest"], c.summary["digest"]) << "another seed must change the noise";
}

TEST(Scenario, DemoSeeksSettleWithFeedforward) {
  const SimResult r = simulate(load_scenario(kDemo));
  ASSERT_EQ(r.summary["seeks"].size(), 2u);
  for (const auto& s : r.summary["seeks"]) {
    EXPECT_TRUE(s["settled"].get<bool>());
    // A 200-track min-jerk profile lasts 4.8 ms; with the velocity-exact feed-forward the head is within
    // the 0.3-track band by the profile's end plus a few samples.
    EXPECT_LT(s["settling_time_s"].get<double>(), 0.0060);
    EXPECT_LT(s["overshoot"].get<double>(), 0.3);
  }
  EXPECT_TRUE(r.summary["passed"].get<bool>()) << r.summary["failures"].dump();
}

TEST(Scenario, SeekBeyondTheLastTrackIsRefused) {
  TempScenario t(base_text() + "seeks:\n  - { at_s: 0.05, target: 250000 }\n");
  const std::string msg = error_of([&] { load_scenario(t.path); });
  EXPECT_THAT(msg, HasSubstr(t.path + ":7: seeks[0].target: seek beyond the plant's stroke"));
  EXPECT_THAT(msg, HasSubstr("expected a target in [0, 100000]"));
}

// The stroke [0, last_track] at its edges: -1, just below 0, 0, the last track, just past it, NaN, +-inf.
TEST(Scenario, CheckSeekTargetAtTheEdgesOfTheStroke) {
  plant::PlantInfo info;
  info.name = "edge";
  info.output_unit = "track";
  info.last_track = 100000.0;
  EXPECT_EQ(refgen::check_seek_target(info, 0.0), "");
  EXPECT_EQ(refgen::check_seek_target(info, 100000.0), "");
  EXPECT_EQ(refgen::check_seek_target(info, 50000.5), "");
  EXPECT_THAT(refgen::check_seek_target(info, -1.0), HasSubstr("target -1 track is outside the stroke [0, 100000] of plant edge"));
  EXPECT_THAT(refgen::check_seek_target(info, -1e-300), HasSubstr("outside the stroke"));
  EXPECT_THAT(refgen::check_seek_target(info, 100001.0), HasSubstr("target 100001 track is outside the stroke"));
  EXPECT_THAT(refgen::check_seek_target(info, std::nextafter(100000.0, 1e6)), HasSubstr("outside the stroke"));
  for (double bad : {std::nan(""), std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()})
    EXPECT_EQ(refgen::check_seek_target(info, bad), "the target is not a finite number") << bad;
}

TEST(Scenario, SeekTargetsAndInitialPositionAtTheEdgesOfTheStroke) {
  // The skeleton plant's last_track is 100000.
  auto load_with = [](const std::string& extra) {
    TempScenario t(base_text() + extra);
    return std::make_pair(t.path, error_of([&] { load_scenario(t.path); }));
  };
  for (const char* ok : {"0", "100000", "99999.999"}) {
    EXPECT_EQ(load_with(std::string("seeks:\n  - { at_s: 0.05, target: ") + ok + " }\n").second, "(no error)") << ok;
    EXPECT_EQ(load_with(std::string("initial_position: ") + ok + "\n").second, "(no error)") << ok;
  }
  for (const char* bad : {"-1", "-0.001", "100000.001", "100001"}) {
    const auto [path, msg] = load_with(std::string("seeks:\n  - { at_s: 0.05, target: ") + bad + " }\n");
    EXPECT_THAT(msg, HasSubstr(path + ":7: seeks[0].target: seek beyond the plant's stroke")) << bad;
    EXPECT_THAT(msg, HasSubstr(std::string("got ") + bad)) << bad;
    const auto [ipath, imsg] = load_with(std::string("initial_position: ") + bad + "\n");
    EXPECT_THAT(imsg, HasSubstr(ipath + ":6: initial_position: expected a position in [0, 100000]")) << bad;
  }
  for (const char* bad : {".nan", ".inf", "-.inf"}) {
    const auto [path, msg] = load_with(std::string("seeks:\n  - { at_s: 0.05, target: ") + bad + " }\n");
    EXPECT_THAT(msg, HasSubstr(path + ":7: seeks[0].target: expected a number, got \"" + bad + "\"")) << bad;
    const auto [ipath, imsg] = load_with(std::string("initial_position: ") + bad + "\n");
    EXPECT_THAT(imsg, HasSubstr(ipath + ":6: initial_position: expected a number, got \"" + bad + "\"")) << bad;
  }
}

TEST(Scenario, MisspeltKeyIsRefused) {
  TempScenario t(base_text() + "sedd: 3\n");
  EXPECT_THAT(error_of([&] { load_scenario(t.path); }), HasSubstr("sedd: unknown key"));
}

// The wake-up keys (README, "Wake-up strategy"): read as given, defaults when absent, and a value out of
// range names the file, the line and the key.
TEST(Scenario, WakeUpKeysAreReadAndCheckedAtTheirLine) {
  {
    const ScenarioSpec d = load_scenario(kDemo);
    EXPECT_EQ(d.realtime.early_wake_us, 0.0);
    EXPECT_FALSE(d.realtime.controller_wake_us.has_value()) << "a futex wake unless asked";
    EXPECT_FALSE(d.realtime.reserve_plant_cpu);
  }
  {
    TempScenario t(base_text() + "realtime: { early_wake_us: 12.5, controller_wake_us: -4, reserve_plant_cpu: true }\n");
    const ScenarioSpec s = load_scenario(t.path);
    EXPECT_EQ(s.realtime.early_wake_us, 12.5);
    ASSERT_TRUE(s.realtime.controller_wake_us.has_value());
    EXPECT_EQ(*s.realtime.controller_wake_us, -4.0);
    EXPECT_TRUE(s.realtime.reserve_plant_cpu);
    Overrides o;
    o.early_wake_us = 3.0;
    EXPECT_EQ(load_scenario(t.path, o).realtime.early_wake_us, 3.0) << "--early-wake-us wins";
    o.early_wake_us = -1.0;
    EXPECT_THAT(error_of([&] { load_scenario(t.path, o); }), HasSubstr("--early-wake-us: expected 0 .. 1000 us"));
  }
  {
    TempScenario t(base_text() + "realtime:\n  early_wake_us: -1\n");
    EXPECT_THAT(error_of([&] { load_scenario(t.path); }), HasSubstr(t.path + ":7: realtime.early_wake_us"));
  }
  {
    TempScenario t(base_text() + "realtime:\n  reserve_plant_cpu: 3\n");
    EXPECT_THAT(error_of([&] { load_scenario(t.path); }), HasSubstr(":7: realtime.reserve_plant_cpu"));
  }
  // realtime.plant_clock: sleep unless asked; spin only on a reserved, configured CPU and with no early
  // wake, from the file or --early-wake-us; each refusal names the file, the line and the key.
  {
    EXPECT_EQ(load_scenario(kDemo).realtime.plant_clock, "sleep");
    EXPECT_EQ(load_scenario(std::string(HDD_SOURCE_DIR) + "/config/scenarios/ieej_follow.yaml").realtime.plant_clock, "spin");
    TempScenario ok(base_text() + "realtime:\n  plant_clock: spin\n  reserve_plant_cpu: true\n");
    EXPECT_EQ(load_scenario(ok.path).realtime.plant_clock, "spin");
    Overrides o;
    o.early_wake_us = 10.0;
    EXPECT_THAT(error_of([&] { load_scenario(ok.path, o); }),
                HasSubstr(ok.path + ":7: realtime.plant_clock: spin polls the clock the whole period, so early_wake_us must be 0"));
    TempScenario unreserved(base_text() + "realtime:\n  plant_clock: spin\n");
    EXPECT_THAT(error_of([&] { load_scenario(unreserved.path); }),
                HasSubstr(unreserved.path + ":7: realtime.plant_clock: spin needs reserve_plant_cpu: true and a plant.cpu"));
    TempScenario anywhere(base_text() + "realtime:\n  plant_clock: spin\n  reserve_plant_cpu: true\n  plant: { priority: 80, cpu: -1 }\n");
    EXPECT_THAT(error_of([&] { load_scenario(anywhere.path); }), HasSubstr("needs reserve_plant_cpu: true and a plant.cpu"));
    TempScenario woken(base_text() + "realtime:\n  plant_clock: spin\n  reserve_plant_cpu: true\n  early_wake_us: 10\n");
    EXPECT_THAT(error_of([&] { load_scenario(woken.path); }), HasSubstr("early_wake_us must be 0 (got 10"));
    TempScenario misspelt(base_text() + "realtime:\n  plant_clock: spinning\n");
    EXPECT_THAT(error_of([&] { load_scenario(misspelt.path); }), HasSubstr(":7: realtime.plant_clock"));
  }
  // The monitor's intake thread: SCHED_FIFO 1 on the monitor's CPUs unless placed; placed, as given.
  {
    const ScenarioSpec d = load_scenario(kDemo);
    EXPECT_EQ(d.realtime.intake.priority, 1);
    EXPECT_EQ(d.realtime.intake.cpu, -1);
    TempScenario t(base_text() + "realtime:\n  intake: { priority: 2, cpu: 1 }\n");
    const ScenarioSpec s = load_scenario(t.path);
    EXPECT_EQ(s.realtime.intake.priority, 2);
    EXPECT_EQ(s.realtime.intake.cpu, 1);
    TempScenario bad(base_text() + "realtime:\n  intake: { priority: 2, cpux: 1 }\n");
    EXPECT_THAT(error_of([&] { load_scenario(bad.path); }), HasSubstr(":7: realtime.intake.cpux: unknown key"));
  }
  // Every 26.4 kHz scenario runs at its real rate, with the measured placement.
  for (const char* name : {"ieej_follow", "ieej_v2_follow", "fssmc_follow", "shim_seek_ieej", "shim_seek"}) {
    const ScenarioSpec s = load_scenario(std::string(HDD_SOURCE_DIR) + "/config/scenarios/" + name + ".yaml");
    EXPECT_EQ(s.realtime.time_scale, 1.0) << name;
    EXPECT_NEAR(1.0 / s.sample_time_s, 26400.0, 1e-6) << name;
    EXPECT_EQ(s.realtime.controller.cpu, s.realtime.plant.cpu) << name;
    EXPECT_GT(s.realtime.controller.priority, s.realtime.plant.priority) << name;
    EXPECT_TRUE(s.realtime.reserve_plant_cpu) << name;
  }
}

TEST(Scenario, MissingPlantFileIsNamed) {
  TempScenario t("plant: ../plants/nope.yaml\ncontroller: ../controllers/pd_lead_skeleton.yaml\nrefgen: { profile: step }\nduration_s: 1\n");
  const std::string msg = error_of([&] { load_scenario(t.path); });
  EXPECT_THAT(msg, HasSubstr("plant: cannot load the file it names"));
  EXPECT_THAT(msg, HasSubstr("nope.yaml: cannot open the file"));
}

TEST(Scenario, BadLawParameterFailsAtBuildWithTheControllerFile) {
  TempScenario t("plant: ../plants/skeleton_double_integrator.yaml\ncontroller: { law: pd_lead, kp: -1, kd: 0 }\n"
                 "refgen: { profile: step }\nduration_s: 1\n");
  const ScenarioSpec s = load_scenario(t.path);
  EXPECT_THAT(error_of([&] { build_parts(s); }), HasSubstr("controller.kp: expected a number >= 0, got -1"));
}

// Every error names the line of the key in the file that holds it, at each level of inclusion: the scenario
// itself, the plant, controller and refgen files it names (relative paths), an inline plant section, and a
// plant file under plant_overrides. (A YAML::Clone of the plant section once made every plant error line 1.)
class IncludedFileLines : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("hdd_lines_" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "plants");
    fs::create_directories(dir_ / "scenarios");
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& rel, const std::string& text) {
    const fs::path p = dir_ / rel;
    std::ofstream(p) << text;
    return p.string();
  }
  // The skeleton plant with `line6` as its sixth line (sample_time_s there in the real file).
  std::string plant(const std::string& line6, const std::string& extra = "") {
    return write("plants/p.yaml", "# a plant\nmodel: double_integrator\nname: p\n\n# the period:\n" + line6 +
                                      "\nkv: 951.2\nky: 3.937e6\ninput_limit: 0.5\nlast_track: 100000\n" + extra);
  }
  std::string scenario(const std::string& plant_entry, const std::string& extra = "") {
    return write("scenarios/s.yaml", "name: s\nplant: " + plant_entry + "\ncontroller: " + kSrc +
                                         "/config/controllers/pd_lead_skeleton.yaml\n"
                                         "refgen: { profile: min_jerk, max_acceleration: 5.0e7, "
                                         "acceleration_constant: 3.7449e9 }\nduration_s: 0.2\n" + extra);
  }
  const std::string kSrc = HDD_SOURCE_DIR;
  fs::path dir_;
};

TEST_F(IncludedFileLines, KeyInTheScenarioItself) {
  plant("sample_time_s: 2.0e-4");
  const std::string s = scenario("../plants/p.yaml", "\nsettle_band: -3\n");  // line 7
  EXPECT_THAT(error_of([&] { load_scenario(s); }), HasSubstr(s + ":7: settle_band: expected a number > 0, got -3"));
}

TEST_F(IncludedFileLines, KeyInAnIncludedPlantFileAtLoad) {
  const std::string p = plant("sample_time_s: 5.0");
  const std::string s = scenario("../plants/p.yaml");
  const std::string msg = error_of([&] { load_scenario(s); });
  EXPECT_THAT(msg, HasSubstr(fs::path(p).lexically_normal().string() + ":6: sample_time_s: expected a number in"))
      << msg;
}

TEST_F(IncludedFileLines, KeyInAnIncludedPlantFileAtBuild) {
  // Line 12: the sixth line is fine, the error is further down.
  const std::string p = plant("sample_time_s: 2.0e-4", "\ninput_delay_s: 7\n");
  const std::string s = scenario("../plants/p.yaml");
  const ScenarioSpec spec = load_scenario(s);
  const std::string msg = error_of([&] { build_parts(spec); });
  EXPECT_THAT(msg, HasSubstr(fs::path(p).lexically_normal().string() + ":12: input_delay_s: expected a number in [0, "))
      << msg;
}

TEST_F(IncludedFileLines, KeyInAnIncludedControllerFile) {
  plant("sample_time_s: 2.0e-4");
  const std::string c = write("c.yaml", "law: pd_lead\n\nkp: 1\n# derivative\nkd: -2\n");
  const std::string s = scenario("../plants/p.yaml");
  std::string text = std::string(std::istreambuf_iterator<char>(std::ifstream(s).rdbuf()), {});
  const std::string from = kSrc + "/config/controllers/pd_lead_skeleton.yaml";
  text.replace(text.find(from), from.size(), "../c.yaml");
  write("scenarios/s.yaml", text);
  const ScenarioSpec spec = load_scenario(s);
  const std::string msg = error_of([&] { build_parts(spec); });
  EXPECT_THAT(msg, HasSubstr(fs::path(c).lexically_normal().string() + ":5: kd: expected a number >= 0, got -2"))
      << msg;
}

TEST_F(IncludedFileLines, KeyInAnInlinePlantSection) {
  const std::string s = write("scenarios/s.yaml",
                              "name: s\nplant:\n  model: double_integrator\n  sample_time_s: 2.0e-4\n  kv: 951.2\n"
                              "  ky: -1\ncontroller: " + kSrc + "/config/controllers/pd_lead_skeleton.yaml\n"
                              "refgen: { profile: step }\nduration_s: 0.2\n");
  const ScenarioSpec spec = load_scenario(s);
  const std::string msg = error_of([&] { build_parts(spec); });
  EXPECT_THAT(msg, HasSubstr(s + ":6: plant.ky: expected a number > 0, got -1")) << msg;
}

TEST_F(IncludedFileLines, KeyInAPlantFileUnderPlantOverrides) {
  const std::string p = plant("sample_time_s: 2.0e-4", "\ninput_delay_s: 7\n");
  const std::string s = scenario("../plants/p.yaml", "plant_overrides: { input_limit: 0.4 }\n");
  const ScenarioSpec spec = load_scenario(s);
  const std::string msg = error_of([&] { build_parts(spec); });
  EXPECT_THAT(msg, HasSubstr(":12: input_delay_s: expected a number in [0, ")) << msg;
  EXPECT_THAT(msg, HasSubstr(fs::path(p).lexically_normal().string())) << msg;
}

// Inputs the scenario fuzz target (tests/fuzz/scenario_fuzz.cpp) is about: whatever the YAML, the loader
// refuses it with a ConfigError naming file and line, and never with another exception.
TEST(ScenarioOddYaml, ANonScalarKeyIsAConfigError) {
  for (const char* text : {"{[1, 2]: 3}\n", "? [a, b]\n: 1\nduration_s: 1\n", "? {a: 1}\n: 2\n"}) {
    TempScenario t(text, "odd_key");
    try {
      load_scenario(t.path);
      ADD_FAILURE() << "loaded: " << text;
    } catch (const ConfigError& e) {
      EXPECT_THAT(e.what(), HasSubstr(t.path + ":1")) << text;
      EXPECT_THAT(e.what(), HasSubstr("expected a key")) << text;
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not a ConfigError for " << text << ": " << e.what();
    }
  }
}

}  // namespace
}  // namespace hddservo::scenario
