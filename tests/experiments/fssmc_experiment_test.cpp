// `servo reproduce fssmc` pieces: FSSMC lowers the total PES 3-sigma against SMC (same parameters) on ieej_v1
// under each audio-vibration set, the paper's peak form (20) does not above crossover, and the reproduce
// JSON has the documented shape (rows, paper columns, design scan, figures).
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>

#include "experiments/fssmc_experiment.hpp"
#include "scenario/scenario.hpp"

namespace hddservo::experiments {
using namespace hddservo::scenario;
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

TEST(FssmcExperiment, FssmcLowersTotalPes3SigmaOnEachVibrationSet) {
  // config/controllers/fssmc.yaml (the phase-rotated peak) against SMC with the same parameters.
  const Config plant = Config::load_file(kRoot + "/config/plants/ieej_v1.yaml");
  const Config smc = Config::load_file(kRoot + "/config/controllers/smc.yaml");
  // Measured over 2 s by `servo reproduce fssmc`: 69.5 %, 47.8 %, 38.8 %. Asserted: at least 20 %
  // (the paper's own reductions are about 20, 26 and 13 %), over 0.3 s (3-sigma within a few %).
  for (int v : {1, 2, 3}) {
    FollowOptions o;
    o.vibration = v;
    o.duration_s = 0.3;
    const FollowResult a = run_follow(plant, smc, o);
    const FollowResult b = run_follow(plant, fssmc_at(vibration_main_peak_hz(v)), o);
    ASSERT_TRUE(a.finite && b.finite);
    EXPECT_LT(b.total_3sigma, 0.8 * a.total_3sigma) << "vibration " << v;
    // And the PES really is vibration-dominated (not a run where both are at the noise floor).
    EXPECT_GT(a.total_3sigma, 0.2) << "vibration " << v;
  }
}

TEST(FssmcExperiment, PapersPeakFormRaisesThePesAboveCrossoverAndThePhaseRotationFixesIt) {
  // Vibration set 3 (2500 Hz, above the ~1 kHz crossover): eq. (20) as printed (phase 0, b/a = 2) raises
  // the PES (measured -18.8 %); the same peak rotated by 120 deg lowers it.
  const Config plant = Config::load_file(kRoot + "/config/plants/ieej_v1.yaml");
  const Config smc = Config::load_file(kRoot + "/config/controllers/smc.yaml");
  auto at = [&](double b, double phase) {
    YAML::Node n = YAML::Clone(fssmc_at(2500.0).node());
    n["peak_filter"]["b"] = b;
    n["peak_filter"]["phase_deg"] = phase;
    return Config(n, "fssmc variant", "");
  };
  FollowOptions o;
  o.vibration = 3;
  o.duration_s = 0.3;
  const double s = run_follow(plant, smc, o).total_3sigma;
  EXPECT_GT(run_follow(plant, at(0.2, 0.0), o).total_3sigma, 1.05 * s);
  EXPECT_LT(run_follow(plant, at(0.2, 120.0), o).total_3sigma, 0.97 * s);
}

TEST(FssmcExperiment, PhaseRotatedPeakLowersThePeakSensitivityWhereThePapersFormRaisesIt) {
  // Measured max |S| (white sensor noise through the loop): SMC 10.3 dB; one peak at 1200 Hz with
  // b/a = 2: eq. (20) 15.4 dB, rotated by 120 deg 9.6 dB (design scan of `servo reproduce fssmc`).
  const Config plant = Config::load_file(kRoot + "/config/plants/ieej_v1.yaml");
  const Config smc = Config::load_file(kRoot + "/config/controllers/smc.yaml");
  auto at = [&](double phase) {
    YAML::Node n = YAML::Clone(fssmc_at(1200.0).node());
    n["peak_filter"]["b"] = 0.2;
    n["peak_filter"]["phase_deg"] = phase;
    return Config(n, "fssmc variant", "");
  };
  const double smc_db = measure_peak_sensitivity(plant, smc).db();
  EXPECT_GT(smc_db, 6.0);
  EXPECT_LT(smc_db, 14.0);
  EXPECT_GT(measure_peak_sensitivity(plant, at(0.0)).db(), smc_db + 2.0);
  EXPECT_LT(measure_peak_sensitivity(plant, at(120.0)).db(), smc_db);
}

TEST(FssmcExperiment, WritesTheReproductionJsonAndFigures) {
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
  // The design scan's pick is the configured design.
  const Config fssmc = Config::load_file(kRoot + "/config/controllers/fssmc.yaml");
  EXPECT_EQ(j["design_scan"]["pick"]["b"].get<double>(), fssmc.at("peak_filter").number("b"));
  EXPECT_EQ(j["design_scan"]["pick"]["phase_deg"].get<double>(), fssmc.at("peak_filter").number("phase_deg"));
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
}  // namespace hddservo::experiments
