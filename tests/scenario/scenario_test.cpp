#include "scenario/scenario.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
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

TEST(Scenario, MisspeltKeyIsRefused) {
  TempScenario t(base_text() + "sedd: 3\n");
  EXPECT_THAT(error_of([&] { load_scenario(t.path); }), HasSubstr("sedd: unknown key"));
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

}  // namespace
}  // namespace hddservo::scenario
