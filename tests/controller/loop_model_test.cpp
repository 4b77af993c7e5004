// Loop margins (controller/loop_model.hpp: analyze_loop) on a loop with two gain crossovers, against
// margins computed by hand. The loop: a one-sample delay plant P(z) = 1/z and a law
// K(z) = -g (1 + beta z^-2), so L(z) = -P K = g z^-1 (1 + beta z^-2), g = 0.8, beta = -0.5:
//   |L(e^{j theta})|^2 = g^2 (1 + beta^2 + 2 beta cos 2 theta): 0.4 at DC and Nyquist, 1.2 at theta = pi/2,
//   so |L| rises through 1 at theta_1 and falls through it at theta_2 = pi - theta_1, where
//   cos 2 theta_1 = (1/g^2 - 1 - beta^2) / (2 beta) = -0.3125.
//   Phase crossovers (Im L = 0): Im L = -g sin(theta) (1 + beta (4 cos^2 theta - 1)) = 0 at theta = pi/6
//   (L = +0.4 sqrt 3: not towards -1), theta = 5 pi/6 (L = -0.4 sqrt 3: the gain margin,
//   -20 log10(0.4 sqrt 3) = 3.19 dB) and at Nyquist (L = -0.4, 7.96 dB); none with |L| > 1.
//   Closed loop 1 + L = 0: z^3 + g z^2 + g beta = 0, spectral radius 0.856 (stable).
#include "controller/loop_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

namespace hddservo::controller {
namespace {

constexpr double kT = 1e-4, kG = 0.8, kBeta = -0.5, kPi = std::numbers::pi;

LiftedPlant delay_plant() {
  LiftedPlant p;
  p.A = Eigen::MatrixXd::Zero(1, 1);
  p.B = Eigen::MatrixXd::Ones(1, 1);
  p.C = Eigen::RowVectorXd::Ones(1);
  p.sample_time_s = kT;
  return p;
}

// K(z) = -g - g beta z^-2 on the state [y_{k-1}, y_{k-2}].
LinearLawModel two_tap_law() {
  LinearLawModel k;
  k.A = Eigen::MatrixXd::Zero(2, 2);
  k.A(1, 0) = 1.0;
  k.B = Eigen::VectorXd::Zero(2);
  k.B(0) = 1.0;
  k.C = Eigen::MatrixXd::Zero(1, 2);
  k.C(0, 1) = -kG * kBeta;
  k.D = Eigen::VectorXd::Constant(1, -kG);
  k.sample_time_s = kT;
  k.law = "two_tap";
  return k;
}

std::complex<double> hand_loop(double theta) {
  const std::complex<double> z1 = std::exp(std::complex<double>(0.0, -theta));
  return kG * z1 * (1.0 + kBeta * z1 * z1);
}

double hz(double theta) { return theta / (2.0 * kPi * kT); }

TEST(LoopMargins, ALoopWithTwoGainCrossoversHasTheHandComputedMargins) {
  const LiftedPlant p = delay_plant();
  const LinearLawModel k = two_tap_law();
  // The response itself, at a few frequencies.
  for (const double f : {50.0, 1000.0, 2500.0, 4000.0})
    EXPECT_NEAR(std::abs(open_loop(p, k, f) - hand_loop(2.0 * kPi * f * kT)), 0.0, 1e-12) << f;

  const double theta1 = std::acos((1.0 / (kG * kG) - 1.0 - kBeta * kBeta) / (2.0 * kBeta)) / 2.0;
  const double theta2 = kPi - theta1;
  const double pm2 = std::arg(-hand_loop(theta2)) * 180.0 / kPi;  // 31.77 deg
  const double pm1 = std::arg(-hand_loop(theta1)) * 180.0 / kPi;  // 148.23 deg
  ASSERT_LT(pm2, pm1);
  const double gm = -20.0 * std::log10(0.4 * std::sqrt(3.0));  // 3.19 dB at theta = 5 pi / 6

  const LoopAnalysis a = analyze_loop(p, k);
  const LoopMargins& m = a.margins;
  EXPECT_EQ(m.gain_crossovers, 2);
  EXPECT_NEAR(m.crossover_hz, hz(theta2), 1e-3) << "the first crossover with |L| falling through 1";
  EXPECT_NEAR(m.phase_margin_deg, pm2, 1e-3) << "the smaller of the two crossovers' margins";
  EXPECT_NEAR(m.phase_margin_hz, hz(theta2), 1e-3);
  EXPECT_NEAR(m.gain_margin_db, gm, 1e-4);
  EXPECT_NEAR(m.gain_margin_hz, hz(5.0 * kPi / 6.0), 1e-2);
  EXPECT_TRUE(std::isnan(m.lower_gain_margin_db)) << m.lower_gain_margin_db;
  EXPECT_TRUE(m.stable);
  // Spectral radius: z^3 + g z^2 + g beta has one real root r (Newton from 1: 0.5453) and a complex pair
  // whose product is -g beta / r (the roots' product is -g beta), so |pair| = sqrt(-g beta / r) = 0.8565.
  double r = 1.0;
  for (int i = 0; i < 100; ++i) r -= (r * r * r + kG * r * r + kG * kBeta) / (3.0 * r * r + 2.0 * kG * r);
  EXPECT_NEAR(m.spectral_radius, std::max(std::abs(r), std::sqrt(-kG * kBeta / r)), 1e-9);
  // Peak |S| and |T| by a dense sweep of the hand formula.
  double s_peak = 0.0, t_peak = 0.0, s_at = 0.0;
  for (int i = 1; i < 200000; ++i) {
    const double theta = kPi * i / 200000.0;
    if (hz(theta) < 10.0) continue;
    const std::complex<double> L = hand_loop(theta);
    const double s = 1.0 / std::abs(1.0 + L), t = std::abs(L) * s;
    if (s > s_peak) s_peak = s, s_at = hz(theta);
    t_peak = std::max(t_peak, t);
  }
  EXPECT_NEAR(m.peak_sensitivity_db, 20.0 * std::log10(s_peak), 1e-4);
  EXPECT_NEAR(m.peak_sensitivity_hz, s_at, 1.0);
  EXPECT_NEAR(m.peak_complementary_db, 20.0 * std::log10(t_peak), 1e-4);
}

}  // namespace
}  // namespace hddservo::controller
