// `servo reproduce fssmc` pieces: FSSMC lowers the total PES 3-sigma against SMC (same parameters) on ieej_v1
// under the audio-vibration sets, and the reproduce JSON has the issue's shape.
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>

#include "scenario/fssmc_experiment.hpp"
#include "scenario/scenario.hpp"

namespace hddservo::scenario {
namespace {

const std::string kRoot = HDD_SOURCE_DIR;

Config fssmc_at(double hz) {
  const Config base = Config::load_file(kRoot + "/config/controllers/fssmc.yaml");
  YAML::Node n = YAML::Clone(base.node());
  YAML::Node list(YAML::NodeType::Sequence);
  list.push_back(hz);
  n["peak_filter"]["peaks_hz"] = list;
  return Config(n, base.file(), base.path());
}

TEST(FssmcExperiment, FssmcLowersTotalPes3SigmaOnVibrationSets1And2) {
  // Set 3 (main peak 2500 Hz, above the ~1 kHz crossover) is NOT improved by our design: see the report.
  const Config plant = Config::load_file(kRoot + "/config/plants/ieej_v1.yaml");
  const Config smc = Config::load_file(kRoot + "/config/controllers/smc.yaml");
  for (int v : {1, 2}) {
    FollowOptions o;
    o.vibration = v;
    o.duration_s = 0.3;
    const FollowResult a = run_follow(plant, smc, o);
    const FollowResult b = run_follow(plant, fssmc_at(vibration_main_peak_hz(v)), o);
    ASSERT_TRUE(a.finite && b.finite);
    // At least a 10 % reduction (measured 18.5 % and 20.5 % over 2 s by `servo reproduce fssmc`).
    EXPECT_LT(b.total_3sigma, 0.9 * a.total_3sigma) << "vibration " << v;
    // And the PES really is vibration-dominated (not a run where both are at the noise floor).
    EXPECT_GT(a.total_3sigma, 0.2) << "vibration " << v;
  }
}

TEST(FssmcExperiment, WritesTheIssuesJson) {
  const std::string out = (std::filesystem::temp_directory_path() / "hddservo_fssmc_test").string();
  std::ostringstream log;
  const nlohmann::json j = run_fssmc_experiment(kRoot, out, log);
  ASSERT_TRUE(std::filesystem::exists(out + "/reproduce_fssmc.json"));
  ASSERT_EQ(j["rows"].size(), 3u);
  for (int v = 1; v <= 3; ++v) {
    const auto& r = j["rows"][v - 1];
    EXPECT_EQ(r["vibration"], v);
    for (const char* k : {"smc_3sigma_track", "fssmc_3sigma_track", "reduction_pct", "peak_reduction_pct"})
      EXPECT_TRUE(r[k].is_number()) << k;
    // reduction_pct is computed from the two 3-sigma values.
    EXPECT_NEAR(r["reduction_pct"].get<double>(),
                100.0 * (1.0 - r["fssmc_3sigma_track"].get<double>() / r["smc_3sigma_track"].get<double>()), 1e-9);
  }
  for (int f = 6; f <= 8; ++f)
    EXPECT_TRUE(std::filesystem::exists(out + "/fig" + std::to_string(f) + "_pes_spectrum_vib" + std::to_string(f - 5) + ".svg"));
  EXPECT_TRUE(std::filesystem::exists(out + "/fig9_sensitivity_vib3.svg"));
  // The paper's three-peak filter is refused at configure time by the surface check.
  EXPECT_NE(j["paper_filter"]["a0.03_b3_check"].get<std::string>().find("unstable sliding surface"), std::string::npos);
}

TEST(FssmcExperiment, FollowScenarioLoadsAndBuilds) {
  const ScenarioSpec spec = load_scenario(kRoot + "/config/scenarios/fssmc_follow.yaml");
  const ScenarioParts parts = build_parts(spec);
  EXPECT_EQ(parts.law->name(), "fssmc");
  EXPECT_EQ(parts.plant->info().control_substeps, 2);
}

}  // namespace
}  // namespace hddservo::scenario
