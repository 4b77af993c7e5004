// Loop margins (controller/loop_model.hpp: analyze_loop) on a loop with two gain crossovers,
// against margins computed by hand. The loop: a one-sample delay plant P(z) = 1/z and a law K(z) =
// -g (1 + beta z^-2), so L(z) = -P K = g z^-1 (1 + beta z^-2), g = 0.8, beta = -0.5:
//   |L(e^{j theta})|^2 = g^2 (1 + beta^2 + 2 beta cos 2 theta): 0.4 at DC and Nyquist, 1.2 at theta
//   = pi/2, so |L| rises through 1 at theta_1 and falls through it at theta_2 = pi - theta_1, where
//   cos 2 theta_1 = (1/g^2 - 1 - beta^2) / (2 beta) = -0.3125.
//   Phase crossovers (Im L = 0): Im L = -g sin(theta) (1 + beta (4 cos^2 theta - 1)) = 0 at theta =
//   pi/6 (L = +0.4 sqrt 3: not towards -1), theta = 5 pi/6 (L = -0.4 sqrt 3: the gain margin, -20
//   log10(0.4 sqrt 3) = 3.19 dB) and at Nyquist (L = -0.4, 7.96 dB); none with |L| > 1. Closed loop
//   1 + L = 0: z^3 + g z^2 + g beta = 0, spectral radius 0.856 (stable).
#include "controller/loop_model.hpp"

#include <yaml-cpp/yaml.h>

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <optional>

#include "controller/pd_lead.hpp"
#include "plant/model.hpp"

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
  // Spectral radius: z^3 + g z^2 + g beta has one real root r (Newton from 1: 0.5453) and a complex
  // pair whose product is -g beta / r (the roots' product is -g beta), so |pair| = sqrt(-g beta /
  // r) = 0.8565.
  double r = 1.0;
  for (int i = 0; i < 100; ++i)
    r -= (r * r * r + kG * r * r + kG * kBeta) / (3.0 * r * r + 2.0 * kG * r);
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

// FIR loops L(z) = sum_i c_i z^-i on the delay plant: the law K(z) = -sum_i c_i z^-(i-1) on the
// state of its past inputs [y_{k-1} .. y_{k-n+1}].
LinearLawModel fir_law(const std::vector<double>& c) {  // c[0] multiplies z^-1, c[1] z^-2, ...
  const int n = static_cast<int>(c.size()) - 1;
  LinearLawModel k;
  k.A = Eigen::MatrixXd::Zero(n, n);
  for (int i = 1; i < n; ++i) k.A(i, i - 1) = 1.0;
  k.B = Eigen::VectorXd::Zero(n);
  if (n > 0) k.B(0) = 1.0;
  k.C = Eigen::MatrixXd::Zero(1, n);
  for (int i = 0; i < n; ++i) k.C(0, i) = -c[static_cast<size_t>(i + 1)];
  k.D = Eigen::VectorXd::Constant(1, -c[0]);
  k.sample_time_s = kT;
  k.law = "fir";
  return k;
}

std::complex<double> fir_loop(const std::vector<double>& c, double theta) {
  std::complex<double> l = 0.0;
  for (size_t i = 0; i < c.size(); ++i)
    l += c[i] * std::exp(std::complex<double>(0.0, -theta * static_cast<double>(i + 1)));
  return l;
}

// The pure delay L = 0.5 z^-1: |L| = 0.5 everywhere (no gain crossover, no phase margin) and L real
// negative only at Nyquist, L(-1) = -0.5: the gain margin is 20 log10 2 = 6.02 dB at 1 / (2 T).
TEST(LoopMargins, AGainMarginAtNyquistOnlyIsFound) {
  const LoopAnalysis a = analyze_loop(delay_plant(), fir_law({0.5}));
  const LoopMargins& m = a.margins;
  EXPECT_EQ(m.gain_crossovers, 0);
  EXPECT_TRUE(std::isnan(m.crossover_hz));
  EXPECT_TRUE(std::isnan(m.phase_margin_deg));
  EXPECT_NEAR(m.gain_margin_db, 20.0 * std::log10(2.0), 1e-9);
  EXPECT_NEAR(m.gain_margin_hz, 0.5 / kT, 1e-6);
  EXPECT_TRUE(std::isnan(m.lower_gain_margin_db));
  EXPECT_NEAR(m.spectral_radius, 0.5, 1e-12);  // 1 + L = 0: z = -0.5
  EXPECT_TRUE(m.stable);
}

// L = g z^-1 (1 + beta z^-4), g = 0.8, beta = 0.5: |L|^2 = g^2 (1 + beta^2 + 2 beta cos 4 theta) =
// 1 where cos 4 theta = x0 = (1/g^2 - 1 - beta^2) / (2 beta) = 0.3125: four gain crossovers,
// falling at theta = acos(x0) / 4 and (2 pi + acos(x0)) / 4, rising between; the first falling one
// is the crossover. The phase margin is the smallest |arg(-L)| of the four; phase crossovers found
// independently by a fine sweep of Im L on the formula (bisected), plus Nyquist, where L = -g (1 +
// beta) = -1.2: a lower gain margin of -1.58 dB unless another crossover with |L| > 1 is closer to
// 0 dB.
TEST(LoopMargins, FourGainCrossoversAndSeveralPhaseCrossoversAgainstTheFormula) {
  const std::vector<double> c{0.8, 0.0, 0.0, 0.0, 0.4};
  const LoopAnalysis a = analyze_loop(delay_plant(), fir_law(c));
  const LoopMargins& m = a.margins;
  const double x0 = (1.0 / 0.64 - 1.0 - 0.25) / (2.0 * 0.5), ac = std::acos(x0);
  const double thetas[] = {ac / 4.0, (2.0 * kPi - ac) / 4.0, (2.0 * kPi + ac) / 4.0,
                           (4.0 * kPi - ac) / 4.0};
  EXPECT_EQ(m.gain_crossovers, 4);
  EXPECT_NEAR(m.crossover_hz, hz(thetas[0]), 1e-3);
  double pm = INFINITY, pm_theta = 0.0;
  for (const double th : thetas) {
    EXPECT_NEAR(std::abs(fir_loop(c, th)), 1.0, 1e-12);
    const double p = std::arg(-fir_loop(c, th)) * 180.0 / kPi;
    if (std::abs(p) < std::abs(pm)) pm = p, pm_theta = th;
  }
  EXPECT_NEAR(m.phase_margin_deg, pm, 1e-3);
  EXPECT_NEAR(m.phase_margin_hz, hz(pm_theta), 1e-3);
  // Phase crossovers by a sweep of the formula above 10 Hz (the analysis' lower end).
  double gm = NAN, lower = NAN;
  auto consider = [&](double th) {
    const std::complex<double> l = fir_loop(c, th);
    if (!(l.real() < 0.0)) return;
    const double g = -20.0 * std::log10(std::abs(l));
    if (g > 0.0 && (std::isnan(gm) || g < gm)) gm = g;
    if (g < 0.0 && (std::isnan(lower) || g > lower)) lower = g;
  };
  const int n = 400000;
  const double th_lo = 2.0 * kPi * 10.0 * kT;
  for (int i = 0; i < n; ++i) {
    double a0 = th_lo + (kPi - th_lo) * i / n, b0 = th_lo + (kPi - th_lo) * (i + 1) / n;
    if ((fir_loop(c, a0).imag() < 0.0) == (fir_loop(c, b0).imag() < 0.0) || i + 1 == n) continue;
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (a0 + b0);
      ((fir_loop(c, a0).imag() < 0.0) == (fir_loop(c, mid).imag() < 0.0) ? a0 : b0) = mid;
    }
    consider(0.5 * (a0 + b0));
  }
  consider(kPi);
  ASSERT_FALSE(std::isnan(lower));
  EXPECT_NEAR(m.lower_gain_margin_db, lower, 1e-6) << "nyquist alone: " << -20.0 * std::log10(1.2);
  if (std::isnan(gm))
    EXPECT_TRUE(std::isnan(m.gain_margin_db));
  else
    EXPECT_NEAR(m.gain_margin_db, gm, 1e-6);
}

// Two phase crossovers with |L| > 1: L = g z^-1 (1 + beta z^-2), g = 0.8, beta = 2. Im L = -g sin
// theta (1 + beta (4 cos^2 theta - 1)) = 0 at cos theta = 1 / (2 sqrt 2), where cos 2 theta = -3/4,
// Re L < 0 and |L|^2 = g^2 (1 + beta^2 + 2 beta cos 2 theta) = 1.28 (-1.07 dB), and at Nyquist, L =
// -g (1 + beta) = -2.4
// (-7.60 dB). The lower gain margin is the one nearest 0 dB (how far the gain may drop), -1.07 dB
// at the first, not Nyquist's.
TEST(LoopMargins, TheLowerGainMarginIsTheNearerToZeroDbOfTwoPhaseCrossoversAboveOne) {
  const LoopAnalysis a = analyze_loop(delay_plant(), fir_law({0.8, 0.0, 1.6}));
  const LoopMargins& m = a.margins;
  const double theta = std::acos(1.0 / (2.0 * std::sqrt(2.0)));
  ASSERT_LT(fir_loop({0.8, 0.0, 1.6}, theta).real(), 0.0);
  ASSERT_NEAR(std::abs(fir_loop({0.8, 0.0, 1.6}, theta).imag()), 0.0, 1e-12);
  const double nearer = -10.0 * std::log10(1.28), nyquist = -20.0 * std::log10(2.4);
  ASSERT_LT(nyquist, nearer);
  EXPECT_NEAR(m.lower_gain_margin_db, nearer, 1e-6);
  EXPECT_NEAR(m.lower_gain_margin_hz, hz(theta), 1e-3);
}

// The closed loop with the law's input scaled by a gain k (closed_loop_matrix, as a gain margin is
// checked on): for the two-tap loop, 1 + k L = 0 is z^3 + k g z^2 + k g beta = 0. Its real root r
// (Newton) and the complex pair of magnitude sqrt(|k g beta / r|) give the spectral radius; at k
// = 1.25 and k = 0.5.
TEST(LoopMargins, TheClosedLoopWithAScaledLawHasTheRootsOfOnePlusKL) {
  for (const double gain : {0.5, 1.25}) {
    const Eigen::MatrixXcd phi = closed_loop_matrix(delay_plant(), two_tap_law(), gain);
    const double a = gain * kG, c0 = gain * kG * kBeta;
    double r = 1.0;
    for (int i = 0; i < 200; ++i) r -= (r * r * r + a * r * r + c0) / (3.0 * r * r + 2.0 * a * r);
    ASSERT_NEAR(r * r * r + a * r * r + c0, 0.0, 1e-12);
    // Quotient z^2 + (a + r) z + r (a + r): complex roots when its discriminant is negative.
    const double q1 = a + r, q0 = r * q1, disc = q1 * q1 - 4.0 * q0;
    const double pair = disc < 0.0 ? std::sqrt(q0)
                                   : std::max(std::abs((-q1 + std::sqrt(disc)) / 2.0),
                                              std::abs((-q1 - std::sqrt(disc)) / 2.0));
    EXPECT_NEAR(phi.eigenvalues().cwiseAbs().maxCoeff(), std::max(std::abs(r), pair), 1e-9) << gain;
  }
}

// pd_lead's linear model against the law's recursion written out as a transfer function, with the
// derivative filter's corner taken in Hz from the YAML (derivative_filter_hz: 1500):
//   K(z) = -(kp + kd (1 - a)(1 - z^-1) / (T (1 - a z^-1))),  a = exp(-2 pi f_d T)   (e = -y, ki =
//   0).
TEST(LoopMargins, PdLeadsLinearModelIsItsRecursionWithTheFilterCornerInHz) {
  const std::string root = HDD_SOURCE_DIR;
  auto model = plant::make_plant_model(
      Config::load_file(root + "/config/plants/skeleton_double_integrator.yaml"));
  const LawContext ctx(model->design_model());
  const Config lc = Config::load_file(root + "/config/controllers/pd_lead_skeleton.yaml");
  const PdLeadLaw law(load_pd_lead(lc, ctx));
  const PdLeadParams& p = law.params();
  ASSERT_EQ(p.ki, 0.0);
  const double T = p.sample_time_s,
               fd = YAML::LoadFile(
                        root + "/config/controllers/pd_lead_skeleton.yaml")["derivative_filter_hz"]
                        .as<double>();
  const double a = std::exp(-2.0 * kPi * fd * T);
  const std::optional<LinearLawModel> m = linear_law_model(law);
  ASSERT_TRUE(m.has_value());
  for (const double f : {30.0, 300.0, 1500.0, 6000.0}) {
    const std::complex<double> z = std::exp(std::complex<double>(0.0, 2.0 * kPi * f * T)),
                               zi = 1.0 / z;
    const std::complex<double> expected =
        -(p.kp + p.kd * (1.0 - a) * (1.0 - zi) / (T * (1.0 - a * zi)));
    const Eigen::MatrixXcd zI_A = z * Eigen::MatrixXcd::Identity(m->A.rows(), m->A.cols()) -
                                  m->A.cast<std::complex<double>>();
    const std::complex<double> k = (m->C.row(0).cast<std::complex<double>>() * zI_A.inverse() *
                                    m->B.cast<std::complex<double>>())(0) +
                                   m->D(0);
    EXPECT_NEAR(std::abs(k - expected) / std::abs(expected), 0.0, 1e-9) << f;
  }
}

// The plant lifted over n_u = 2 sub-steps (L2): A_p^2 and the input columns A_p^{n_u-1-i} B_p in
// sub-step order, column 0 (the input applied first) propagated over the second sub-step. A double
// integrator at Tu: A_p = [[1, Tu], [0, 1]], B_p = [Tu^2 / 2, Tu]: column 0 = A_p B_p = [3 Tu^2 /
// 2, Tu], column 1 = B_p.
TEST(LoopMargins, TheLiftedPlantsInputColumnsAreInSubStepOrder) {
  constexpr double Tu = 1e-5;
  DiscreteStateSpace p;
  p.A = Mat::Zero(2, 2);
  p.A << 1.0, Tu, 0.0, 1.0;
  p.B = Vec::Zero(2);
  p.B << Tu * Tu / 2.0, Tu;
  p.C = RowVec::Zero(2);
  p.C << 1.0, 0.0;
  p.D = 0.0;
  p.sample_time_s = Tu;
  const LiftedPlant l = lift_plant(p, 2);
  ASSERT_EQ(l.B.cols(), 2);
  EXPECT_NEAR(l.B(0, 0), 1.5 * Tu * Tu, 1e-24);
  EXPECT_NEAR(l.B(1, 0), Tu, 1e-20);
  EXPECT_NEAR(l.B(0, 1), 0.5 * Tu * Tu, 1e-24);
  EXPECT_NEAR(l.B(1, 1), Tu, 1e-20);
  EXPECT_NEAR(l.A(0, 1), 2.0 * Tu, 1e-20);
  EXPECT_NEAR(l.sample_time_s, 2.0 * Tu, 1e-20);
}

}  // namespace
}  // namespace hddservo::controller
