// The across-papers table of `servo reproduce shim`: the same five seeks on vcm_emf with
// 2-DOF + Shim profile, PTOS and CNF (PTOS and CNF from config/controllers/ptos_vcm.yaml and cnf_vcm.yaml).
#include <gtest/gtest.h>

#include <filesystem>
#include <sstream>

#include "experiments/shim_experiment.hpp"

namespace hddservo::experiments {
using namespace hddservo::scenario;
namespace {

const std::string kRoot = HDD_SOURCE_DIR;
const std::string kScenario = kRoot + "/config/scenarios/shim_seek.yaml";

TEST(ShimExperiment, AcrossPapersEveryLawSettlesEverySeekWithinTheBand) {
  // Bound: overshoot <= the scenario's settle band (0.1 track). It is the scan's admissibility condition for
  // PTOS and CNF (a seek that overshoots past the band has to come back into it, which is what the settling
  // time is meant to exclude), and the 2-DOF law tracks a profile that ends at rest on the target.
  const std::string out = ::testing::TempDir() + "/shim_across";
  std::ostringstream log;
  const nlohmann::json j = run_shim_experiment(kScenario, out, log, /*with_scan=*/false);
  ASSERT_TRUE(j.contains("across_papers")) << log.str();
  const nlohmann::json& a = j.at("across_papers");
  const double band = a.at("settle_band_track").get<double>();
  EXPECT_DOUBLE_EQ(band, 0.1);
  const nlohmann::json& rows = a.at("rows");
  ASSERT_EQ(rows.size(), 3u);
  const std::vector<std::string> laws = {"two_dof+shim", "ptos", "cnf"};
  const std::vector<double> lengths = {1, 10, 100, 1000, 10000};
  for (size_t r = 0; r < rows.size(); ++r) {
    EXPECT_EQ(rows[r].at("law").get<std::string>(), laws[r]);
    ASSERT_TRUE(rows[r].at("seeks").is_array()) << laws[r] << ": " << rows[r].dump();
    const nlohmann::json& seeks = rows[r].at("seeks");
    ASSERT_EQ(seeks.size(), lengths.size()) << laws[r];
    for (size_t i = 0; i < seeks.size(); ++i) {
      const nlohmann::json& s = seeks[i];
      EXPECT_DOUBLE_EQ(s.at("seek_tracks").get<double>(), lengths[i]);
      ASSERT_TRUE(s.at("settling_time_s").is_number()) << laws[r] << " " << lengths[i];
      ASSERT_TRUE(s.at("overshoot_track").is_number()) << laws[r] << " " << lengths[i];
      EXPECT_TRUE(s.at("settled").get<bool>()) << laws[r] << " " << lengths[i] << " tracks";
      EXPECT_GT(s.at("settling_time_s").get<double>(), 0.0) << laws[r] << " " << lengths[i];
      EXPECT_LE(s.at("overshoot_track").get<double>(), band) << laws[r] << " " << lengths[i] << " tracks";
      EXPECT_LE(s.at("peak_abs_u").get<double>(), 12.0) << laws[r] << " " << lengths[i];
    }
  }
  // The same profile structure on ieej_v1 (config/scenarios/shim_seek_ieej.yaml): every seek settles inside
  // the band and within the 1 A amplifier limit.
  ASSERT_TRUE(j.contains("closed_loop_ieej")) << log.str();
  const nlohmann::json& ieej = j.at("closed_loop_ieej").at("seeks");
  ASSERT_EQ(ieej.size(), lengths.size());
  for (size_t i = 0; i < ieej.size(); ++i) {
    EXPECT_DOUBLE_EQ(ieej[i].at("seek_tracks").get<double>(), lengths[i]);
    EXPECT_TRUE(ieej[i].at("settled").get<bool>()) << lengths[i];
    EXPECT_LE(ieej[i].at("overshoot_track").get<double>(), 0.1) << lengths[i];
    EXPECT_LE(ieej[i].at("peak_abs_u").get<double>(), 1.0) << lengths[i];
    EXPECT_EQ(ieej[i].at("input_unit").get<std::string>(), "A");
  }
}

TEST(ShimExperiment, ConfiguredPtosAndCnfAreTheScanPicks) {
  // The config files say they hold the scan's picks; this keeps them so when a law, the plant or the
  // scenario changes (rerun `servo reproduce shim` and copy the printed pick into the file).
  const ScenarioSpec spec = load_scenario(kScenario);
  for (const std::string name : {"ptos", "cnf"}) {
    const Config law = Config::load_file(kRoot + "/config/controllers/" + name + "_vcm.yaml");
    const AcrossScan scan = name == "ptos" ? scan_ptos(spec, law) : scan_cnf(spec, law);
    ASSERT_GE(scan.pick, 0) << name << ": no admissible design";
    const AcrossCandidate& p = scan.candidates[static_cast<size_t>(scan.pick)];
    for (const auto& [section, entries] : p.design.items())
      for (const auto& [key, value] : entries.items())
        EXPECT_DOUBLE_EQ(law.at(section).number(key), value.get<double>()) << name << ": " << section << "." << key;
    // The configured design, run alone, scores what the scan scored for it.
    const AcrossScore s = score_across(run_step_law_seeks(spec, law));
    EXPECT_DOUBLE_EQ(s.worst_settle_s, p.score.worst_settle_s) << name;
    EXPECT_DOUBLE_EQ(s.max_overshoot, p.score.max_overshoot) << name;
  }
}

TEST(ShimExperiment, AccelerationConstantOfTheConfigsIsVcmEmfsRestValue) {
  // a = (Kt Ra / J) ky / (Rc + Rs) [track/(s^2 V)]: the current per volt at rest (i = u / R) times the
  // acceleration per ampere, in tracks (ky = tpi / 0.0254 track/m).
  const Config p = Config::load_file(kRoot + "/config/plants/vcm_emf.yaml");
  const double a = p.number("torque_constant_nm_per_a") * p.number("arm_length_m") / p.number("inertia_kg_m2") *
                   (p.number("tpi") / 0.0254) / (p.number("coil_resistance_ohm") + p.number("sense_resistance_ohm"));
  for (const std::string name : {"ptos", "cnf"}) {
    const Config law = Config::load_file(kRoot + "/config/controllers/" + name + "_vcm.yaml");
    EXPECT_NEAR(law.number("acceleration_constant") / a, 1.0, 1e-9) << name;
    EXPECT_DOUBLE_EQ(law.number("u_max"), p.number("input_limit")) << name;
  }
}

TEST(ShimExperiment, DesignRuleOnKnownScores) {
  const double Ts = 1e-4;
  monitor::SeekMetrics ok{1e-3, true, 0.05, 1.0}, slow{2e-3, true, 0.0, 1.0};
  const AcrossScore s = score_across({ok, slow});
  EXPECT_TRUE(s.all_settled);
  EXPECT_DOUBLE_EQ(s.worst_settle_s, 2e-3);
  EXPECT_DOUBLE_EQ(s.mean_settle_s, 1.5e-3);
  EXPECT_DOUBLE_EQ(s.max_overshoot, 0.05);
  EXPECT_TRUE(across_admissible(s, 0.1));
  EXPECT_FALSE(across_admissible(s, 0.04));  // overshoot past the band
  monitor::SeekMetrics never = ok;
  never.settled = false;
  EXPECT_FALSE(across_admissible(score_across({ok, never}), 0.1));
  EXPECT_FALSE(across_admissible(score_across({}), 0.1));
  // Worst settling time first; within half a sample the mean decides.
  AcrossScore a = s, b = s;
  b.worst_settle_s += Ts;
  EXPECT_TRUE(across_better(a, b, Ts));
  EXPECT_FALSE(across_better(b, a, Ts));
  b.worst_settle_s = a.worst_settle_s + 0.4 * Ts;
  b.mean_settle_s = a.mean_settle_s - 1e-4;
  EXPECT_TRUE(across_better(b, a, Ts));
  EXPECT_FALSE(across_better(a, b, Ts));
}

}  // namespace
}  // namespace hddservo::experiments
