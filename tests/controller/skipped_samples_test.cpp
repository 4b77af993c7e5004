// How the estimators keep a coherent state when the controller skips samples (it fell behind and
// answers the newest one; law.hpp, ControlInput::skipped). Each check compares with the exact
// answer of a noise-free trajectory, and would fail if the gap were treated as one period.
#include <gtest/gtest.h>

#include <cmath>

#include "controller/smc.hpp"
#include "controller/velocity_estimator.hpp"

namespace hddservo::controller {
namespace {

// Estimator (47) on a constant-velocity ramp y_k = v0 k T with no input converges to
// v_ss = L v0 T / (1 - p) (= v0 for the designed L = (1 - p) / T). A gap of n samples with the same
// ramp must leave it there: the mean per-period change is still v0 T.
TEST(SkippedSamples, VelocityEstimatorSpreadsTheGapsPositionChangeOverItsPeriods) {
  const double T = 1e-4, v0 = 250.0;  // [s], [track/s]
  VelocityEstimatorParams p;
  p.pole = 0.6;
  p.position_gain = (1.0 - p.pole) / T;
  VelocityEstimator est(p);
  est.reset(0.0);
  int64_t k = 0;
  for (; k < 400; ++k) est.update(v0 * T * static_cast<double>(k), 0.0);
  ASSERT_NEAR(est.velocity(), v0, 1e-9 * v0);
  const int64_t gap = 20;
  k += gap;  // samples k - gap .. k - 1 were never seen
  EXPECT_NEAR(est.update(v0 * T * static_cast<double>(k), 0.0, gap), v0, 1e-9 * v0);
  // Treated as one period, the same gap reads as a 21 times faster head.
  VelocityEstimator naive(p);
  naive.reset(0.0);
  for (int64_t j = 0; j < 400; ++j) naive.update(v0 * T * static_cast<double>(j), 0.0);
  EXPECT_GT(naive.update(v0 * T * static_cast<double>(400 + gap), 0.0), 5.0 * v0);
}

// The SMC family's estimator on its own nominal model (2) with the input held: predicting through
// the gap with the held input is exact, so after the correction the estimate equals the true state.
TEST(SkippedSamples, SmcEstimatorIsPropagatedThroughTheGapWithTheHeldInput) {
  SmcParams params;  // the paper's T, kv, ky
  const NominalErrorModel m(params);
  double pos = 10.0, vel = 0.0;  // the true state [track], [track/s]
  auto plant_step = [&](double u) {
    pos += m.T * vel + m.B1 * u;
    vel += m.B2 * u;
  };
  SmcVelocityEstimator est(m);
  est.reset(pos);
  const double u = 0.02;  // [A], held
  for (int k = 0; k < 50; ++k) {
    est.correct(pos);
    est.predict(u);
    plant_step(u);
  }
  ASSERT_NEAR(est.velocity(), vel, 1e-9 * std::abs(vel));
  SmcVelocityEstimator naive = est;
  const int gap = 30;
  for (int k = 0; k < gap; ++k) plant_step(u);  // the controller stalled; the plant held u
  est.catch_up(gap);
  est.correct(pos);
  EXPECT_NEAR(est.position(), pos, 1e-9 * std::abs(pos));
  EXPECT_NEAR(est.velocity(), vel, 1e-9 * std::abs(vel));
  naive.correct(pos);
  EXPECT_GT(std::abs(naive.velocity() - vel), 0.05 * std::abs(vel));
}

// After an answer with control-ahead predictions, the plant applies them through a gap
// (plant_node.hpp): catching up with the plan is exact; with the last output held instead, the
// estimate is off.
TEST(SkippedSamples, SmcEstimatorIsPropagatedThroughTheGapWithThePredictionsSent) {
  SmcParams params;
  const NominalErrorModel m(params);
  double pos = 10.0, vel = 0.0;
  auto plant_step = [&](double u) {
    pos += m.T * vel + m.B1 * u;
    vel += m.B2 * u;
  };
  SmcVelocityEstimator est(m);
  est.reset(pos);
  est.correct(pos);
  est.predict(0.02);  // u_k [A]
  plant_step(0.02);
  const double plan[] = {0.03, -0.01, 0.04};  // u_{k+1..k+3}, as predict_ahead_smc records them
  for (double u : plan) est.plan(u);
  SmcVelocityEstimator held = est;
  held.catch_up(0);   // drops the plan: the held output only
  const int gap = 5;  // the plant applies the three predictions, then holds the last
  for (int i = 0; i < gap; ++i) plant_step(plan[std::min(i, 2)]);
  est.catch_up(gap);
  held.catch_up(gap);
  EXPECT_NEAR(est.position(), pos, 1e-12 * std::abs(pos));
  EXPECT_NEAR(est.velocity(), vel, 1e-9 * std::abs(vel));
  EXPECT_GT(std::abs(held.velocity() - vel), 0.1 * std::abs(vel));
  // A miss longer than the plan (12 and 20 samples, none of whose positions reached the
  // controller): the plant ran every period of it, the three predictions, then the last held, and
  // so does the estimator: it equals the plant run on those inputs.
  for (const int long_gap : {12, 20}) {
    SmcVelocityEstimator with_plan(m);
    with_plan.reset(10.0);
    for (double u : plan) with_plan.plan(u);
    double p = 10.0, v = 0.0;
    for (int i = 0; i < long_gap; ++i) {
      const double u = plan[std::min(i, 2)];
      p += m.T * v + m.B1 * u;
      v += m.B2 * u;
    }
    EXPECT_EQ(with_plan.catch_up(long_gap), long_gap) << "every period of the gap ran";
    EXPECT_NEAR(with_plan.position(), p, 1e-12 * std::abs(p)) << long_gap;
    EXPECT_NEAR(with_plan.velocity(), v, 1e-9 * std::abs(v)) << long_gap;
  }
  // At most kMaxCatchUp periods: past them the measurement corrects the estimate alone.
  {
    SmcVelocityEstimator longest(m);
    longest.reset(10.0);
    EXPECT_EQ(longest.catch_up(kMaxCatchUp + 100), kMaxCatchUp);
  }
  // The plan is used once: a later gap holds the last output again.
  SmcVelocityEstimator again = est;
  again.catch_up(1);
  est.predict(0.04);  // the last output: the last prediction
  EXPECT_EQ(again.position(), est.position());
}

}  // namespace
}  // namespace hddservo::controller
