// law: state_space on the IEEJ benchmark: followdemo.m's example law (PID-like C(z) + four notches,
// config/controllers/ieej_baseline.yaml) written as ONE lifted state-space realization, computed in
// the test from the law file's transfer function and sections
// (tests/controller/ieej_as_state_space.hpp), scores as ieej_baseline on all 30 variation cases of
// ieej_v1 over the scenario's full 1001 revolutions.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "experiments/ieej_batch.hpp"
#include "scenario/run.hpp"
#include "tests/controller/ieej_as_state_space.hpp"

namespace hddservo::experiments {
using namespace hddservo::scenario;
namespace {

const std::string kScenario = std::string(HDD_SOURCE_DIR) + "/config/scenarios/ieej_follow.yaml";

// NRPE 3 sigma and RPEpp of every case agree to 1e-9 % TP (the two realizations round differently;
// the measured difference is printed).
TEST(StateSpaceIeej, TheExampleAsOneRealizationScoresAsIeejBaselineOnAll30Cases) {
  const ScenarioSpec spec = load_scenario(kScenario, Overrides{});
  std::vector<int> all;
  for (int c = 1; c <= 30; ++c) all.push_back(c);
  const IeejBatch baseline(spec, all);
  const DisturbanceRecord record = baseline.record();
  const BatchResult b = baseline.run(record);

  // A scenario of its own: a Config copy shares its YAML node, and assigning one writes through it.
  ScenarioSpec ss_spec = load_scenario(kScenario, Overrides{});
  const double Ts = 60.0 / 7200.0 / 220.0;
  ss_spec.controller_config = Config::parse(
      test::ieej_example_state_space_yaml(
          Config::load_file(std::string(HDD_SOURCE_DIR) + "/config/controllers/ieej_baseline.yaml"),
          Ts),
      "ieej_example_state_space.yaml");
  const IeejBatch ss(ss_spec, all);
  const BatchResult s = ss.run(record, {.threads = 2});
  ASSERT_EQ(b.metrics.size(), 30u);
  ASSERT_EQ(s.metrics.size(), 30u);
  double worst_nrpe = 0.0, worst_rpe = 0.0, mean_nrpe = 0.0;
  for (size_t i = 0; i < 30; ++i) {
    worst_nrpe = std::max(
        worst_nrpe, std::abs(b.metrics[i].nrpe_3sigma_pct_tp - s.metrics[i].nrpe_3sigma_pct_tp));
    worst_rpe =
        std::max(worst_rpe, std::abs(b.metrics[i].rpe_pp_pct_tp - s.metrics[i].rpe_pp_pct_tp));
    mean_nrpe += b.metrics[i].nrpe_3sigma_pct_tp / 30.0;
    EXPECT_NEAR(s.metrics[i].nrpe_3sigma_pct_tp, b.metrics[i].nrpe_3sigma_pct_tp, 1e-9)
        << "case " << all[i];
    EXPECT_NEAR(s.metrics[i].rpe_pp_pct_tp, b.metrics[i].rpe_pp_pct_tp, 1e-9) << "case " << all[i];
  }
  EXPECT_GT(mean_nrpe, 1.0);  // a real score (about 8 % TP), not two empty runs
  std::printf("30 cases: mean NRPE 3sigma %.6f %% TP; worst |diff| NRPE %.3g, RPEpp %.3g %% TP\n",
              mean_nrpe, worst_nrpe, worst_rpe);
}

}  // namespace
}  // namespace hddservo::experiments
