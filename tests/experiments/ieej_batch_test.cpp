// The fast IEEJ simulator (experiments/ieej_batch.hpp): the 30-case batch equals one case at a time
// bit for bit; against `servo sim` (the unbatched path: emulator + law, same disturbance numbers)
// the measured positions agree to 1e-12 track and the benchmark metrics to 1e-9 relative; its
// on-the-fly metrics equal monitor::pes_metrics on its own trace to 1e-9 relative (RPE sums
// exactly); other laws, run through the nodes one case at a time, agree with `servo sim` to the
// same tolerances.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "experiments/ieej_batch.hpp"
#include "fast_vs_nodes.hpp"
#include "monitor/pes_metrics.hpp"
#include "scenario/run.hpp"

namespace hddservo::experiments {
using namespace hddservo::scenario;
namespace {

const std::string kScenario = std::string(HDD_SOURCE_DIR) + "/config/scenarios/ieej_follow.yaml";

ScenarioSpec short_spec(double duration_s) {
  Overrides o;
  o.duration_s = duration_s;
  return load_scenario(kScenario, o);
}

TEST(IeejBatch, BatchOf30EqualsOneCaseAtATimeBitForBit) {
  const ScenarioSpec spec = short_spec(0.1);  // 10 revolutions
  std::vector<int> all;
  for (int c = 1; c <= 30; ++c) all.push_back(c);
  const IeejBatch batch(spec, all);
  EXPECT_EQ(batch.lanes(), 32u);
  const DisturbanceRecord d = batch.record();
  const BatchResult b = batch.run(d, {.keep_measured = true});
  ASSERT_EQ(b.metrics.size(), 30u);
  for (int c : {1, 2, 14, 17, 29, 30}) {
    const IeejBatch one(spec, {c});
    EXPECT_EQ(one.lanes(), 1u);
    const BatchResult s = one.run(one.record(), {.keep_measured = true});
    EXPECT_EQ(s.measured[0], b.measured[static_cast<size_t>(c - 1)]) << "case " << c;
    EXPECT_EQ(s.metrics[0].nrpe_3sigma, b.metrics[static_cast<size_t>(c - 1)].nrpe_3sigma)
        << "case " << c;
    EXPECT_EQ(s.metrics[0].rpe_pp, b.metrics[static_cast<size_t>(c - 1)].rpe_pp) << "case " << c;
    EXPECT_EQ(s.metrics[0].total_3sigma, b.metrics[static_cast<size_t>(c - 1)].total_3sigma)
        << "case " << c;
  }
  // Cases differ from each other (the lanes really carry their own plants).
  EXPECT_NE(b.measured[0], b.measured[13]);
}

TEST(IeejBatch, AgreesWithServoSim) {
  for (const double duration : {0.25}) {
    for (int c : {1, 14, 27}) {
      const FastAndNodes both = fast_and_nodes(kScenario, c, duration);
      const SimResult& sim = both.nodes;
      const BatchResult& r = both.fast;
      ASSERT_EQ(r.measured[0].size(), sim.trace.measured.size());
      const double worst = both.max_abs_diff;
      EXPECT_LT(worst, 1e-12) << "case " << c;
      std::printf("case %d: max |y_fast - y_sim| = %.3g track over %zu samples\n", c, worst,
                  r.measured[0].size());
      const nlohmann::json pes = sim.summary.as_json()["pes"];
      ASSERT_EQ(pes["benchmark"]["first_sample"].get<int>(), 0);
      EXPECT_NEAR(r.metrics[0].nrpe_3sigma_pct_tp, pes["nrpe_3sigma_pct_tp"].get<double>(),
                  1e-9 * pes["nrpe_3sigma_pct_tp"].get<double>());
      EXPECT_NEAR(r.metrics[0].rpe_pp_pct_tp, pes["rpe_pp_pct_tp"].get<double>(),
                  1e-9 * pes["rpe_pp_pct_tp"].get<double>());
      EXPECT_NEAR(r.metrics[0].total_3sigma_pct_tp, pes["total_3sigma_pct_tp"].get<double>(),
                  1e-9 * pes["total_3sigma_pct_tp"].get<double>());
      // Its own on-the-fly metrics against pes_metrics on its own trace.
      const monitor::PesMetrics m =
          monitor::pes_metrics(r.measured[0], sim.summary.sample_time_s.value(), 220, 0.01, 1.0);
      EXPECT_EQ(r.metrics[0].rpe_pp, m.rpe_pp);
      EXPECT_EQ(r.metrics[0].rms, m.rms);
      EXPECT_EQ(r.metrics[0].revolutions, m.revolutions);
      EXPECT_NEAR(r.metrics[0].nrpe_3sigma, m.nrpe_3sigma, 1e-9 * m.nrpe_3sigma);
      EXPECT_NEAR(r.metrics[0].total_3sigma, m.total_3sigma, 1e-9 * m.total_3sigma);
    }
  }
}

// Laws other than ieej_baseline run one case at a time through the controller and refgen nodes on
// the fast plant and disturbance record: against `servo sim` with the same controller, the same
// tolerances as above (the plant's sums are ordered differently; the laws' own arithmetic is the
// same code).
TEST(IeejBatch, AnyLawAgreesWithServoSim) {
  for (const char* file : {"smc", "fssmc", "fssmc_adaptive"}) {
    Overrides o;
    o.duration_s = 0.1;
    o.variation_case = 14;
    ScenarioSpec spec = load_scenario(kScenario, o);
    spec.controller_config =
        Config::load_file(std::string(HDD_SOURCE_DIR) + "/config/controllers/" + file + ".yaml");
    const SimResult sim = simulate(spec);
    ScenarioSpec fast_spec = short_spec(0.1);
    fast_spec.controller_config = spec.controller_config;
    const IeejBatch fast(fast_spec, {1, 14});
    EXPECT_EQ(fast.lanes(), 1u);
    const BatchResult r = fast.run(fast.record(), {.keep_measured = true});
    ASSERT_EQ(r.measured[1].size(), sim.trace.measured.size());
    double worst = 0.0;
    for (size_t k = 0; k < r.measured[1].size(); ++k)
      worst = std::max(worst, std::abs(r.measured[1][k] - sim.trace.measured[k]));
    EXPECT_LT(worst, 1e-12) << file;
    std::printf("%s, case 14: max |y_fast - y_sim| = %.3g track\n", file, worst);
    const nlohmann::json pes = sim.summary.as_json()["pes"];
    EXPECT_NEAR(r.metrics[1].nrpe_3sigma_pct_tp, pes["nrpe_3sigma_pct_tp"].get<double>(),
                1e-9 * pes["nrpe_3sigma_pct_tp"].get<double>())
        << file;
    EXPECT_NEAR(r.metrics[1].rpe_pp_pct_tp, pes["rpe_pp_pct_tp"].get<double>(),
                1e-9 * pes["rpe_pp_pct_tp"].get<double>())
        << file;
    EXPECT_NEAR(r.metrics[1].total_3sigma_pct_tp, pes["total_3sigma_pct_tp"].get<double>(),
                1e-9 * pes["total_3sigma_pct_tp"].get<double>())
        << file;
    EXPECT_NE(r.measured[0], r.measured[1]);  // each case its own plant
  }
}

// Threads for the laws run case by case change nothing: each case is one thread's, start to end.
TEST(IeejBatch, ThreadsGiveTheSameNumbers) {
  ScenarioSpec spec = short_spec(0.05);
  spec.controller_config =
      Config::load_file(std::string(HDD_SOURCE_DIR) + "/config/controllers/smc.yaml");
  const IeejBatch fast(spec, {1, 2, 3, 14, 30});
  const DisturbanceRecord d = fast.record();
  const BatchResult one = fast.run(d, {.keep_measured = true, .threads = 1});
  const BatchResult three = fast.run(d, {.keep_measured = true, .threads = 3});
  ASSERT_EQ(three.metrics.size(), 5u);
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_EQ(one.measured[i], three.measured[i]) << "case index " << i;
    EXPECT_EQ(one.metrics[i].nrpe_3sigma, three.metrics[i].nrpe_3sigma) << "case index " << i;
    EXPECT_EQ(one.metrics[i].rpe_pp, three.metrics[i].rpe_pp) << "case index " << i;
  }
  EXPECT_NE(one.measured[0], one.measured[4]);  // the cases kept their own order and plants
}

// Run-out compensation (controller/runout_compensator.hpp) in the batched kernel: the 30-case batch
// equals one case at a time bit for bit, and each case agrees with `servo sim` (the law wrapped in
// the controller node's path, emulator plant) to the tolerances above; the compensation changes the
// PES (it is really on).
const std::string kRroScenario =
    std::string(HDD_SOURCE_DIR) + "/config/scenarios/ieej_follow_rro.yaml";

TEST(IeejBatch, RunoutCompensationBatchEqualsOneCaseAtATimeBitForBit) {
  Overrides o;
  o.duration_s = 0.1;
  const ScenarioSpec spec = load_scenario(kRroScenario, o);
  std::vector<int> all;
  for (int c = 1; c <= 30; ++c) all.push_back(c);
  const IeejBatch batch(spec, all);
  EXPECT_EQ(batch.lanes(), 32u);
  const BatchResult b = batch.run(batch.record(), {.keep_measured = true});
  for (int c : {1, 17, 30}) {
    const IeejBatch one(spec, {c});
    const BatchResult s = one.run(one.record(), {.keep_measured = true});
    EXPECT_EQ(s.measured[0], b.measured[static_cast<size_t>(c - 1)]) << "case " << c;
    EXPECT_EQ(s.metrics[0].rpe_pp, b.metrics[static_cast<size_t>(c - 1)].rpe_pp) << "case " << c;
  }
  // Against the same cases without compensation: different positions.
  const IeejBatch plain(short_spec(0.1), {1});
  EXPECT_NE(plain.run(plain.record(), {.keep_measured = true}).measured[0], b.measured[0]);
}

TEST(IeejBatch, RunoutCompensationAgreesWithServoSim) {
  for (int c : {1, 27}) {
    const FastAndNodes both = fast_and_nodes(kRroScenario, c, 0.25);
    const SimResult& sim = both.nodes;
    const BatchResult& r = both.fast;
    ASSERT_EQ(r.measured[0].size(), sim.trace.measured.size());
    const double worst = both.max_abs_diff;
    EXPECT_LT(worst, 1e-12) << "case " << c;
    std::printf("run-out compensation, case %d: max |y_fast - y_sim| = %.3g track\n", c, worst);
    const nlohmann::json& pes = sim.summary["pes"];
    EXPECT_NEAR(r.metrics[0].nrpe_3sigma_pct_tp, pes["nrpe_3sigma_pct_tp"].get<double>(),
                1e-9 * pes["nrpe_3sigma_pct_tp"].get<double>());
    EXPECT_NEAR(r.metrics[0].rpe_pp_pct_tp, pes["rpe_pp_pct_tp"].get<double>(),
                1e-9 * pes["rpe_pp_pct_tp"].get<double>());
    EXPECT_NEAR(r.metrics[0].total_3sigma_pct_tp, pes["total_3sigma_pct_tp"].get<double>(),
                1e-9 * pes["total_3sigma_pct_tp"].get<double>());
  }
}

// With identified harmonics (config/scenarios/ieej_follow_best.yaml, controller/
// harmonic_identification.hpp): each lane identifies its own case's process sensitivity, and the
// 30-case batch still equals one case at a time bit for bit, estimates included.
TEST(IeejBatch, IdentifiedRunoutCompensationBatchEqualsOneCaseAtATimeBitForBit) {
  Overrides o;
  o.duration_s = 0.1;
  const ScenarioSpec spec =
      load_scenario(std::string(HDD_SOURCE_DIR) + "/config/scenarios/ieej_follow_best.yaml", o);
  std::vector<int> all;
  for (int c = 1; c <= 30; ++c) all.push_back(c);
  const IeejBatch batch(spec, all);
  const BatchResult b = batch.run(batch.record(), {.keep_measured = true});
  ASSERT_EQ(b.identified_ps.size(), 30u);
  ASSERT_FALSE(b.identified_ps[0].empty());
  for (int c : {1, 17, 27, 30}) {
    const IeejBatch one(spec, {c});
    const BatchResult s = one.run(one.record(), {.keep_measured = true});
    EXPECT_EQ(s.measured[0], b.measured[static_cast<size_t>(c - 1)]) << "case " << c;
    EXPECT_EQ(s.identified_ps[0], b.identified_ps[static_cast<size_t>(c - 1)]) << "case " << c;
  }
  // The lanes identify different estimates (each its own case).
  EXPECT_NE(b.identified_ps[0], b.identified_ps[26]);
}

}  // namespace
}  // namespace hddservo::experiments
