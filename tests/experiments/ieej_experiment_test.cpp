// `servo reproduce ieej` pieces: the mean / worst summary over the 30 cases (a diverged case is the
// worst and voids the mean), and one scored case equal to `servo sim` of the same variation with
// the same controller.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "experiments/ieej_experiment.hpp"
#include "scenario/run.hpp"
#include "scenario/scenario.hpp"

namespace hddservo::experiments {
using namespace hddservo::scenario;
namespace {

const std::string kRoot = HDD_SOURCE_DIR;

TEST(IeejExperiment, SummaryTakesMeanAndNamesWorstCase) {
  IeejLawScores s;
  for (int c = 1; c <= 30; ++c) {
    // NRPE peaks at case 14, RPEpp at case 3, total at case 30; means are the arithmetic means.
    IeejScore x;
    x.nrpe_3sigma = 8.0 + (c == 14 ? 1.5 : 0.01 * c);
    x.rpe_pp = 10.0 + (c == 3 ? 2.0 : 0.0);
    x.total_3sigma = 9.0 + 0.1 * c;
    s.cases.push_back(x);
  }
  summarize_ieej_cases(s);
  EXPECT_EQ(s.worst_nrpe_case, 14);
  EXPECT_EQ(s.worst_rpe_pp_case, 3);
  EXPECT_EQ(s.worst_total_case, 30);
  EXPECT_DOUBLE_EQ(s.worst.nrpe_3sigma, 9.5);
  double nrpe_mean = 0.0;
  for (int c = 1; c <= 30; ++c) nrpe_mean += (8.0 + (c == 14 ? 1.5 : 0.01 * c)) / 30.0;
  EXPECT_NEAR(s.mean.nrpe_3sigma, nrpe_mean, 1e-12);
  EXPECT_NEAR(s.mean.rpe_pp, 10.0 + 2.0 / 30.0, 1e-12);
  EXPECT_NEAR(s.mean.total_3sigma, 9.0 + 0.1 * 15.5, 1e-12);
  EXPECT_TRUE(s.mean.finite);
  // A diverged case (NaN metrics) is the worst of every metric and leaves no mean.
  s.cases[20].nrpe_3sigma = s.cases[20].rpe_pp = s.cases[20].total_3sigma =
      std::numeric_limits<double>::quiet_NaN();
  s.cases[20].finite = false;
  summarize_ieej_cases(s);
  EXPECT_EQ(s.worst_nrpe_case, 21);
  EXPECT_EQ(s.worst_rpe_pp_case, 21);
  EXPECT_FALSE(s.mean.finite);
  EXPECT_TRUE(std::isnan(s.mean.nrpe_3sigma));
  EXPECT_EQ(s.diverged, 1);
}

// score_ieej_case(case 14, the Tustin baseline) is `servo sim` of ieej_follow with that controller
// and plant_overrides.variation_case 14, to the last bit (0.2 s: 20 revolutions).
TEST(IeejExperiment, ScoredCaseIsServoSimOfThatVariation) {
  const std::string scenario = kRoot + "/config/scenarios/ieej_follow.yaml";
  const Config tustin = Config::load_file(kRoot + "/config/controllers/ieej_baseline_tustin.yaml");
  IeejRunOptions o;
  o.duration_s = 0.2;
  const IeejScore x = score_ieej_case(scenario, tustin, 14, o);
  Overrides ov;
  ov.duration_s = 0.2;
  ov.variation_case = 14;
  ScenarioSpec spec = load_scenario(scenario, ov);
  spec.controller_config = tustin;
  const nlohmann::json pes = simulate(spec).summary.as_json()["pes"];
  EXPECT_EQ(x.nrpe_3sigma, pes["nrpe_3sigma_pct_tp"].get<double>());
  EXPECT_EQ(x.rpe_pp, pes["rpe_pp_pct_tp"].get<double>());
  EXPECT_EQ(x.total_3sigma, pes["total_3sigma_pct_tp"].get<double>());
  // ... and not the nominal plant's.
  ov.variation_case = 0;
  ScenarioSpec nominal_spec = load_scenario(scenario, ov);
  nominal_spec.controller_config = tustin;
  const nlohmann::json nominal = simulate(nominal_spec).summary.as_json()["pes"];
  EXPECT_NE(x.nrpe_3sigma, nominal["nrpe_3sigma_pct_tp"].get<double>());
}

// The table's fast path (score_ieej_cases_fast) against the `servo sim` path (score_ieej_case),
// case by case, for a batched law (the example, on both plants) and a law run through its nodes
// (SMC), with RRO phases other than the preset's: scores equal to 1e-9 relative (the plant's sums
// are ordered differently, so rounding differs at 1e-15 track), the same cases diverging (the
// Tustin notches on ieej_v2).
TEST(IeejExperiment, FastScoresEqualServoSimScores) {
  IeejRunOptions o;
  o.duration_s = 0.1;
  o.rro_phases = std::vector<double>{0.5, 1.5, 2.5};
  struct Run {
    const char* scenario;
    const char* controller;
    std::vector<int> cases;
  };
  const Run runs[] = {{"ieej_follow", "ieej_baseline", {1, 14, 27, 30}},
                      {"ieej_v2_follow", "ieej_baseline", {1, 47, 54}},
                      {"ieej_v2_follow", "ieej_baseline_tustin", {1, 2}},
                      {"ieej_follow", "smc", {1, 17}}};
  for (const Run& run : runs) {
    const std::string scenario = kRoot + "/config/scenarios/" + run.scenario + ".yaml";
    const Config controller =
        Config::load_file(kRoot + "/config/controllers/" + run.controller + ".yaml");
    const std::vector<IeejScore> fast = score_ieej_cases_fast(scenario, controller, run.cases, o);
    ASSERT_EQ(fast.size(), run.cases.size());
    for (size_t i = 0; i < run.cases.size(); ++i) {
      const IeejScore slow = score_ieej_case(scenario, controller, run.cases[i], o);
      const std::string where = std::string(run.scenario) + " " + run.controller + " case " +
                                std::to_string(run.cases[i]);
      EXPECT_EQ(fast[i].finite, slow.finite) << where;
      if (!slow.finite) continue;
      EXPECT_NEAR(fast[i].nrpe_3sigma, slow.nrpe_3sigma, 1e-9 * slow.nrpe_3sigma) << where;
      EXPECT_NEAR(fast[i].rpe_pp, slow.rpe_pp, 1e-9 * slow.rpe_pp) << where;
      EXPECT_NEAR(fast[i].total_3sigma, slow.total_3sigma, 1e-9 * slow.total_3sigma) << where;
    }
  }
}

}  // namespace
}  // namespace hddservo::experiments
