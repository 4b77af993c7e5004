// The identified-harmonic run-out learning (controller/harmonic_identification.hpp) against
// analytic answers, on a harmonic plant whose PES is exactly e_s = sum_n 2 Re((E0_n - PS_n A_n)
// e^{j w_n s}) (the steady state of any loop with process sensitivity PS_n, without its transient):
//  - with a nominal PS whose phase is 126 degrees off the true one, learning with the nominal alone
//    diverges by |1 - g PS / PS_nom| per revolution, and with the identification the fit is exact
//    after two revolutions of data and the PES harmonic then shrinks by exactly (1 - g) per
//    revolution, to the fixed point A* = E0 / PS;
//  - a revolution with a gap or a seek teaches nothing (no fit data, no step).
#include "controller/harmonic_identification.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <functional>
#include <numbers>

namespace hddservo::controller {
namespace {

using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;
constexpr int kN = 40;

struct HarmonicPlant {
  std::vector<int> n;
  std::vector<cd> ps, e0;
};

// One revolution of the harmonic plant under `learner`: the PES of each sector from the amplitudes
// it holds; `teaches(s)` false marks a sample that must not teach. Returns the PES harmonics E_n of
// the revolution, (1 / N) sum_s e_s e^{-j w_n s}, computed here from the samples.
std::vector<cd> run_revolution(HarmonicLearner<1>& learner, const HarmonicPlant& plant,
                               const std::function<bool(int)>& teaches = {}) {
  std::vector<cd> E(plant.n.size(), 0.0);
  for (int s = 0; s < kN; ++s) {
    double e = 0.0;
    for (size_t h = 0; h < plant.n.size(); ++h) {
      const cd rotor = std::polar(1.0, 2.0 * kPi * plant.n[h] * s / kN);
      e += 2.0 * std::real((plant.e0[h] - plant.ps[h] * learner.amplitude(static_cast<int>(h), 0)) *
                           rotor);
    }
    for (size_t h = 0; h < plant.n.size(); ++h)
      E[h] += e * std::polar(1.0, -2.0 * kPi * plant.n[h] * s / kN) / static_cast<double>(kN);
    learner.learn(s, &e, teaches ? teaches(s) : true);
  }
  return E;
}

HarmonicPlant two_harmonics() {
  HarmonicPlant p;
  p.n = {7, 13};
  p.ps = {std::polar(2.0, -1.1), std::polar(0.5, 2.4)};
  p.e0 = {cd(0.3, -0.2), cd(-0.05, 0.12)};
  return p;
}

HarmonicIdentificationParams params_for(const HarmonicPlant& plant, double gain, double prior_pes) {
  HarmonicIdentificationParams p;
  p.sectors = kN;
  p.harmonics = plant.n;
  // The nominal: 1.3 x the magnitude and 126 degrees (2.2 rad) off in phase.
  for (const cd ps : plant.ps) p.nominal.push_back(ps * std::polar(1.3, 2.2));
  p.gain = gain;
  p.prior_pes = prior_pes;
  return p;
}

TEST(HarmonicIdentification, NominalAloneDivergesByThePredictedFactor) {
  const HarmonicPlant plant = two_harmonics();
  const double g = 0.5;
  // A prior that outweighs any data: PS_hat stays the nominal.
  HarmonicLearner<1> learner(params_for(plant, g, 1e30));
  run_revolution(learner, plant);  // the first revolution is dropped (it may start mid-way)
  std::vector<cd> previous = run_revolution(learner, plant);
  for (int j = 0; j < 6; ++j) {
    const std::vector<cd> E = run_revolution(learner, plant);
    for (size_t h = 0; h < plant.n.size(); ++h) {
      const cd nominal = learner.params().nominal[h];
      const cd factor = 1.0 - g * plant.ps[h] / nominal;  // E_{j+1} = (1 - g PS / PS_nom) E_j
      ASSERT_GT(std::abs(factor), 1.0);                   // the nominal's phase is > 90 deg off
      EXPECT_NEAR(std::abs(E[h] - factor * previous[h]), 0.0, 1e-9 * std::abs(E[h])) << h;
    }
    previous = E;
  }
}

TEST(HarmonicIdentification, IdentifiedLearningShrinksByOneMinusGainToTheFixedPoint) {
  const HarmonicPlant plant = two_harmonics();
  const double g = 0.5, mu = 1e-18;
  HarmonicLearner<1> learner(params_for(plant, g, mu));
  run_revolution(learner, plant);  // dropped
  // Revolution 1: A = 0, E = E0; the step uses the nominal (no data yet). Revolution 2: the fit of
  // two points is exact (up to the prior mu / V), so from then on E_{j+1} = (1 - g) E_j.
  std::vector<cd> E = run_revolution(learner, plant);
  for (size_t h = 0; h < plant.n.size(); ++h) EXPECT_NEAR(std::abs(E[h] - plant.e0[h]), 0.0, 1e-12);
  run_revolution(learner, plant);
  for (size_t h = 0; h < plant.n.size(); ++h)
    EXPECT_NEAR(std::abs(learner.estimate(static_cast<int>(h), 0) / plant.ps[h] - 1.0), 0.0, 1e-9)
        << h;
  std::vector<cd> previous = run_revolution(learner, plant);
  for (int j = 0; j < 30; ++j) {
    E = run_revolution(learner, plant);
    for (size_t h = 0; h < plant.n.size(); ++h)
      EXPECT_NEAR(std::abs(E[h] - (1.0 - g) * previous[h]), 0.0,
                  1e-7 * std::abs(previous[h]) + 1e-15)
          << "revolution " << j << " harmonic " << plant.n[h];
    previous = E;
  }
  for (size_t h = 0; h < plant.n.size(); ++h) {
    const cd fixed_point = plant.e0[h] / plant.ps[h];  // A* = E0 / PS
    EXPECT_NEAR(std::abs(learner.amplitude(static_cast<int>(h), 0) - fixed_point), 0.0,
                1e-8 * std::abs(fixed_point));
  }
}

TEST(HarmonicIdentification, ARevolutionWithAGapOrASeekTeachesNothing) {
  const HarmonicPlant plant = two_harmonics();
  HarmonicLearner<1> learner(params_for(plant, 0.5, 1e-18));
  run_revolution(learner, plant);
  run_revolution(learner, plant);
  run_revolution(learner, plant);
  std::vector<cd> amplitude, estimate;
  for (size_t h = 0; h < plant.n.size(); ++h)
    amplitude.push_back(learner.amplitude(static_cast<int>(h), 0)),
        estimate.push_back(learner.estimate(static_cast<int>(h), 0));
  // A seek on sector 5 only, then a revolution with sectors 10 .. 19 missing (skip()).
  run_revolution(learner, plant, [](int s) { return s != 5; });
  for (int s = 0; s < kN; ++s) {
    double e = 1.0;  // any PES: the revolution is dropped
    if (s >= 10 && s < 20)
      learner.skip(s);
    else
      learner.learn(s, &e, true);
  }
  for (size_t h = 0; h < plant.n.size(); ++h) {
    EXPECT_EQ(learner.amplitude(static_cast<int>(h), 0), amplitude[h]);
    EXPECT_EQ(learner.estimate(static_cast<int>(h), 0), estimate[h]);
  }
  // The next whole revolution learns again: E shrinks by (1 - g) against the revolution before.
  const std::vector<cd> before = run_revolution(learner, plant);
  const std::vector<cd> after = run_revolution(learner, plant);
  for (size_t h = 0; h < plant.n.size(); ++h)
    EXPECT_NEAR(std::abs(after[h] - 0.5 * before[h]), 0.0, 1e-7 * std::abs(before[h]));
}

}  // namespace
}  // namespace hddservo::controller
