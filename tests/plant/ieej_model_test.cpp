// The IEEJ benchmark plant: sampled-data frequency response against independent closed forms, DC
// gain, resonance peaks, the variation cases, rest states and bad input.
#include "plant/ieej_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <vector>

#include "common/discretize.hpp"
#include "plant/model.hpp"

namespace hddservo::plant {
namespace {

using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;

const std::string kYaml = std::string(HDD_SOURCE_DIR) + "/config/plants/ieej_v1.yaml";

IeejParams nominal() { return load_ieej_v1(Config::load_file(kYaml)); }

// Continuous P_i(jw) = Kp k_i / (-w^2 + 2 zeta_i w_i jw + w_i^2) (rigid: Kp k / (jw)^2), no delay.
cd mode_continuous(const IeejParams& p, const IeejMode& m, double w) {
  const double kp = p.acceleration_constant();
  const cd s(0.0, w);
  if (m.frequency_hz == 0.0) return kp * m.gain / (s * s);
  const double wn = 2.0 * kPi * m.frequency_hz;
  return kp * m.gain / (s * s + 2.0 * m.damping * wn * s + wn * wn);
}

// Exact step-invariant (ZOH) transform of one mode with an input delay 0 < d < Tu, by the closed
// form: y_k = h(k Tu - d), h the step response, so with eps = Tu - d, x = 1/z,
//   G(z) = (1 - x) x sum_{j>=0} h(j Tu + eps) x^j;
// flexible mode: h(t) = c + r e^{pt} + conj(r) e^{conj(p) t}, c = Kp k / w^2, r = Kp k / (p (p -
// conj p)),
//   sum_j h(j Tu + eps) x^j = c / (1 - x) + r e^{p eps} / (1 - e^{p Tu} x) + (same with conj p,
//   conj r);
// rigid body: h(t) = Kp k t^2 / 2, sum_j (j Tu + eps)^2 x^j = Tu^2 x (1 + x)/(1 - x)^3 + 2 Tu eps
// x/(1 - x)^2
//   + eps^2 / (1 - x).
cd mode_sampled(const IeejParams& p, const IeejMode& m, double w, double tu, double d) {
  const double kp = p.acceleration_constant();
  const double eps = tu - d;
  const cd x = std::exp(cd(0.0, -w * tu));
  cd sum;
  if (m.frequency_hz == 0.0) {
    const cd one = 1.0;
    sum = kp * m.gain / 2.0 *
          (tu * tu * x * (one + x) / std::pow(one - x, 3) +
           2.0 * tu * eps * x / std::pow(one - x, 2) + eps * eps / (one - x));
  } else {
    const double wn = 2.0 * kPi * m.frequency_hz;
    const cd pole(-m.damping * wn, wn * std::sqrt(1.0 - m.damping * m.damping));
    const cd pc = std::conj(pole);
    const double c = kp * m.gain / (wn * wn);
    const cd r = kp * m.gain / (pole * (pole - pc));
    const cd rc = kp * m.gain / (pc * (pc - pole));
    sum = c / (1.0 - x) + r * std::exp(pole * eps) / (1.0 - std::exp(pole * tu) * x) +
          rc * std::exp(pc * eps) / (1.0 - std::exp(pc * tu) * x);
  }
  return (1.0 - x) * x * sum;
}

std::vector<double> test_frequencies_hz(double nyquist_hz, const IeejParams& p) {
  std::vector<double> f;
  for (int i = 0; i < 25; ++i) f.push_back(20.0 * std::pow(0.98 * nyquist_hz / 20.0, i / 24.0));
  for (const IeejMode& m : p.modes)
    if (m.frequency_hz > 0.0 && m.frequency_hz < nyquist_hz)
      f.push_back(m.frequency_hz);  // on the resonances
  return f;
}

// The discrete model (ZOH at Tu = Ts/2 with the 10 us delay folded into the state, computed by the
// matrix exponential) against the closed-form step-invariant transform of each mode. Tolerance:
// 1e-9 of the sum of the modes' magnitudes (the scale of the sum; the total can nearly cancel
// between resonances).
void expect_sampled_response_exact(const IeejParams& p) {
  const LinearPlantModel model(ieej_spec(p));
  const DiscreteStateSpace d = model.linear_model();
  const double tu = p.sample_time_s / p.control_substeps;
  ASSERT_NEAR(d.sample_time_s, tu, 1e-20);
  ASSERT_GT(p.input_delay_s, 0.0);
  ASSERT_LT(p.input_delay_s, tu);  // the closed form above assumes 0 < Td < Tu
  ASSERT_EQ(d.order(), 2 * static_cast<int>(p.modes.size()) + 1);  // one delay state
  const auto freqs = test_frequencies_hz(0.5 / tu, p);
  ASSERT_GE(freqs.size(), 20u);
  for (double f : freqs) {
    const double w = 2.0 * kPi * f;
    cd exact = 0.0;
    double scale = 0.0;
    for (const IeejMode& m : p.modes) {
      const cd g = mode_sampled(p, m, w, tu, p.input_delay_s);
      exact += g;
      scale += std::abs(g);
    }
    const cd got = freqresp(d, w);
    EXPECT_LT(std::abs(got - exact), 1e-9 * scale)
        << "f = " << f << " Hz, got " << got << ", exact " << exact;
  }
}

TEST(IeejModel, SampledResponseEqualsClosedFormStepInvariantTransform) {
  expect_sampled_response_exact(nominal());
}

TEST(IeejModel, SampledResponseExactOnExtremeVariationCaseAndSeekModel) {
  expect_sampled_response_exact(apply_ieej_variation(nominal(), 30));
  IeejParams seek = nominal();
  seek.modes[0] = IeejMode{0.0, 0.0, 1.0};
  expect_sampled_response_exact(seek);
}

// The same discrete response as "continuous x ZOH x delay" summed over the aliases (Poisson sum):
//   G(e^{jw Tu}) = sum_k P(j w_k) e^{-j w_k Td} (1 - e^{-j w_k Tu}) / (j w_k Tu),  w_k = w + k 2 pi
//   / Tu.
// The k = 0 term is the continuous response x ZOH x delay; the aliases matter near Nyquist. The sum
// is cut at |k| <= K; the tail is bounded with |P(jw)| <= 2 Kp sum|k_i| / w^2 (w > 1.42 max w_i)
// and |1 - e^{-jwTu}| <= 2: tail <= 2 sum_{|k|>K} 8 Kp sum|k_i| / (Tu w_s^3 (|k| - 1)^3) <= 8 Kp
// sum|k_i| / (Tu w_s^3 (K-1)^2).
TEST(IeejModel, SampledResponseEqualsAliasedContinuousTimesZohTimesDelay) {
  const IeejParams p = nominal();
  const LinearPlantModel model(ieej_spec(p));
  const DiscreteStateSpace d = model.linear_model();
  const double tu = d.sample_time_s, ws = 2.0 * kPi / tu;
  const int K = 3000;
  double sum_abs_k = 0.0;
  for (const IeejMode& m : p.modes) sum_abs_k += std::abs(m.gain);
  const double tail =
      8.0 * p.acceleration_constant() * sum_abs_k / (tu * ws * ws * ws * (K - 1.0) * (K - 1.0));
  const auto freqs = test_frequencies_hz(0.5 / tu, p);
  for (double f : freqs) {
    const double w = 2.0 * kPi * f;
    cd sum = 0.0;
    double scale = 0.0;
    for (int k = -K; k <= K; ++k) {
      const double wk = w + k * ws;
      cd pk = 0.0;
      for (const IeejMode& m : p.modes) pk += mode_continuous(p, m, wk);
      const cd term = pk * std::exp(cd(0.0, -wk * p.input_delay_s)) *
                      (1.0 - std::exp(cd(0.0, -wk * tu))) / cd(0.0, wk * tu);
      sum += term;
      if (k == 0) scale = std::abs(term);
    }
    const cd got = freqresp(d, w);
    EXPECT_LT(std::abs(got - sum), tail + 1e-9 * std::max(scale, std::abs(sum)))
        << "f = " << f << " Hz";
  }
}

// P(0) = Kp sum_i k_i / w_i^2; the ZOH keeps the DC gain: C (I - A)^{-1} B equals it.
TEST(IeejModel, DcGainMatchesModalSum) {
  for (int c : {0, 7, 30}) {
    const IeejParams p = apply_ieej_variation(nominal(), c);
    double dc = 0.0;
    for (const IeejMode& m : p.modes)
      dc += p.acceleration_constant() * m.gain / std::pow(2.0 * kPi * m.frequency_hz, 2);
    const LinearPlantSpec spec = ieej_spec(p);
    EXPECT_NEAR(std::real(freqresp(spec.continuous, 0.0)), dc, 1e-12 * dc) << "case " << c;
    const DiscreteStateSpace d = LinearPlantModel(spec).linear_model();
    const Eigen::MatrixXd I_A =
        Eigen::MatrixXd::Identity(d.order(), d.order()) - Eigen::MatrixXd(d.A);
    const double ddc = Eigen::RowVectorXd(d.C).dot(I_A.fullPivLu().solve(Eigen::VectorXd(d.B)));
    EXPECT_NEAR(ddc, dc, 1e-7 * dc) << "case " << c;
  }
  // Nominal: Kp = 0.9512 / 1e-3 / 2.54e-7 = 3.7449e9 track/(s^2 A); mode 1 alone gives Kp / (2 pi
  // 90)^2.
  EXPECT_NEAR(nominal().acceleration_constant(), 0.9512 / 1e-3 / 2.54e-7, 1e-6);
}

// Each flexible mode's resonance: at w_i its own term is Kp |k_i| / (2 zeta_i w_i^2) in magnitude;
// the other modes can change |P(j w_i)| by at most the sum of their magnitudes there (triangle
// inequality). The local maximum of |P| within +-3 % lies within 0.5 % of the damped peak w_i
// sqrt(1 - 2 zeta_i^2).
TEST(IeejModel, ResonancePeaksAtEachModeWithExpectedHeight) {
  const IeejParams p = nominal();
  const ContinuousStateSpace cs = ieej_spec(p).continuous;
  for (int i :
       {1, 2, 3, 4, 6}) {  // 4.1, 8.2, 12.3, 16.4 and 5 kHz (the 3 kHz mode is not dominant)
    const IeejMode& m = p.modes[i];
    const double wn = 2.0 * kPi * m.frequency_hz;
    const double own = p.acceleration_constant() * std::abs(m.gain) / (2.0 * m.damping * wn * wn);
    double others = 0.0;
    for (size_t j = 0; j < p.modes.size(); ++j)
      if (static_cast<int>(j) != i) others += std::abs(mode_continuous(p, p.modes[j], wn));
    ASSERT_LT(others, own) << "mode " << i + 1;
    EXPECT_NEAR(std::abs(freqresp(cs, wn)), own, others) << "mode " << i + 1;
    double best_f = 0.0, best = 0.0;
    for (int k = -3000; k <= 3000; ++k) {
      const double f = m.frequency_hz * (1.0 + 0.03 * k / 3000.0);
      const double g = std::abs(freqresp(cs, 2.0 * kPi * f));
      if (g > best) best = g, best_f = f;
    }
    const double peak = m.frequency_hz * std::sqrt(1.0 - 2.0 * m.damping * m.damping);
    EXPECT_NEAR(best_f, peak, 0.005 * peak) << "mode " << i + 1;
  }
}

TEST(IeejModel, VariationCasesFollowTheDocumentedOrder) {
  EXPECT_EQ(ieej_variation_count(), 30);
  const IeejParams n = nominal();
  // Case 1: nominal.
  const IeejParams c1 = apply_ieej_variation(n, 1);
  for (size_t i = 0; i < n.modes.size(); ++i)
    EXPECT_EQ(c1.modes[i].frequency_hz, n.modes[i].frequency_hz);
  EXPECT_EQ(c1.loop_gain, 1.0);
  // Case 2, 3: loop gain 1.1, 0.9. Case 4: modes 6, 7 gains flipped.
  EXPECT_DOUBLE_EQ(apply_ieej_variation(n, 2).loop_gain, 1.1);
  EXPECT_DOUBLE_EQ(apply_ieej_variation(n, 3).loop_gain, 0.9);
  const IeejParams c4 = apply_ieej_variation(n, 4);
  EXPECT_EQ(c4.modes[5].gain, -0.01);
  EXPECT_EQ(c4.modes[6].gain, -0.03);
  EXPECT_EQ(c4.modes[1].gain, -1.0);
  // Case 7: first frequency set +15, +15, +10, +10, +5, +5 % on modes 2..7; mode 1 unchanged.
  const IeejParams c7 = apply_ieej_variation(n, 7);
  const double up[6] = {1.15, 1.15, 1.10, 1.10, 1.05, 1.05};
  for (int i = 1; i < 7; ++i)
    EXPECT_NEAR(c7.modes[i].frequency_hz, n.modes[i].frequency_hz * up[i - 1], 1e-9);
  EXPECT_EQ(c7.modes[0].frequency_hz, 90.0);
  // Case 30: last frequency set (-15, +15, +10, -10, -5, -5 %), gains flipped, loop gain 0.9.
  const IeejParams c30 = apply_ieej_variation(n, 30);
  const double last[6] = {0.85, 1.15, 1.10, 0.90, 0.95, 0.95};
  for (int i = 1; i < 7; ++i)
    EXPECT_NEAR(c30.modes[i].frequency_hz, n.modes[i].frequency_hz * last[i - 1], 1e-9);
  EXPECT_EQ(c30.modes[6].gain, -0.03);
  EXPECT_DOUBLE_EQ(c30.loop_gain, 0.9);
  EXPECT_EQ(ieej_variation_label(30),
            "case 30: freq -15/+15/+10/-10/-5/-5 %, k6,k7 flipped, loop gain 0.9");
  EXPECT_THROW(apply_ieej_variation(n, 31), std::invalid_argument);
  // The YAML key gives the same plant as the function.
  const Config c = Config::parse(
      "model: ieej_v1\nsample_time_s: 3.787878787878788e-05\nforce_constant_n_per_a: "
      "0.9512\nmass_kg: 1.0e-3\n"
      "track_pitch_m: 2.54e-7\ninput_delay_s: 1.0e-5\nvariation_case: 30\nmodes:\n"
      "  - {frequency_hz: 90, damping: 0.5, gain: 1}\n  - {frequency_hz: 4100, damping: 0.02, "
      "gain: -1}\n"
      "  - {frequency_hz: 8200, damping: 0.02, gain: 1}\n  - {frequency_hz: 12300, damping: 0.02, "
      "gain: -1}\n"
      "  - {frequency_hz: 16400, damping: 0.02, gain: 1}\n  - {frequency_hz: 3000, damping: 0.005, "
      "gain: 0.01}\n"
      "  - {frequency_hz: 5000, damping: 0.001, gain: 0.03}\n",
      "inline.yaml");
  const IeejParams y30 = load_ieej_v1(c);
  for (int i = 0; i < 7; ++i) {
    EXPECT_EQ(y30.modes[i].frequency_hz, c30.modes[i].frequency_hz);
    EXPECT_EQ(y30.modes[i].gain, c30.modes[i].gain);
  }
  EXPECT_EQ(y30.acceleration_constant(), c30.acceleration_constant());
}

// Track-following model: at rest at p means the modes' equilibrium under the holding current u0 = p
// / P(0). Held at u0 the head stays at p; the only transient is the delay register starting at 0
// (the first Td of current missing, LinearPlantModel::reset clears it): a velocity deficit Kp u0 Td
// ~ w1^2 p Td on the 90 Hz mode, i.e. an excursion below w1 Td p (5.7e-3 p; its damping makes it
// ~3e-3 p), dying out. The benchmark's numbering, both ways: model m = 1..10 is row m of
// hdd_plantparam_v1.m's pert_idx (typed here from the file: frequency-set row, gain-set row), loop
// gain 1 + DeltaKp with DeltaKp = 0, +10 %, -10 % (evperf.m runs loop gains outer, models inner).
// Our case c = ieej_case_number(m, g) must be that plant: mode frequencies MechFn0 (1 +
// DeltaFn(row)), gains MechGain0 (1 + DeltaGain(row)), Kp (1 + DeltaKp).
TEST(IeejModel, BenchmarkModelAndLoopGainMapToOurCasesBothWays) {
  const int pert_idx[10][2] = {{1, 1}, {1, 2}, {2, 1}, {2, 2}, {3, 1},
                               {3, 2}, {4, 1}, {4, 2}, {5, 1}, {5, 2}};
  const double fn0[7] = {90, 4100, 8200, 12300, 16400, 3000, 5000},
               gain0[7] = {1.0, -1.0, 1.0, -1.0, 1.0, 0.01, 0.03};
  const double delta_fn[5][7] = {{0, 0, 0, 0, 0, 0, 0},
                                 {0, 15, 15, 10, 10, 5, 5},
                                 {0, -15, -15, -10, -10, -5, -5},
                                 {0, 15, -15, -10, 10, 5, 5},
                                 {0, -15, 15, 10, -10, -5, -5}};
  const double delta_gain[2][7] = {{0, 0, 0, 0, 0, 0, 0}, {0, 0, 0, 0, 0, -200, -200}};
  const double delta_kp[3] = {0.0, 0.10, -0.10};
  const IeejParams nom = nominal();
  std::vector<int> seen(31, 0);
  for (int m = 1; m <= 10; ++m) {
    for (int g = 0; g < 3; ++g) {
      const int c = ieej_case_number(m, g);
      ASSERT_GE(c, 1);
      ASSERT_LE(c, 30);
      ++seen[c];
      const IeejBenchmarkCase back = ieej_benchmark_case(c);
      EXPECT_EQ(back.model, m);
      EXPECT_EQ(back.loop_gain_index, g);
      const IeejParams p = apply_ieej_variation(nom, c);
      for (int i = 0; i < 7; ++i) {
        EXPECT_NEAR(p.modes[i].frequency_hz,
                    fn0[i] * (1 + delta_fn[pert_idx[m - 1][0] - 1][i] / 100.0), 1e-9)
            << "model " << m << " mode " << i + 1;
        EXPECT_DOUBLE_EQ(p.modes[i].gain,
                         gain0[i] * (1 + delta_gain[pert_idx[m - 1][1] - 1][i] / 100.0))
            << "model " << m << " mode " << i + 1;
      }
      EXPECT_NEAR(p.acceleration_constant(), nom.acceleration_constant() * (1 + delta_kp[g]), 1e-6);
    }
  }
  for (int c = 1; c <= 30; ++c) EXPECT_EQ(seen[c], 1) << "case " << c;  // a bijection
  EXPECT_EQ(ieej_benchmark_label(ieej_case_number(5, 1)), "Model 5, loop gain +10 %");
  EXPECT_EQ(ieej_benchmark_label(ieej_case_number(10, 2)), "Model 10, loop gain -10 %");
  EXPECT_THROW(ieej_case_number(11, 0), std::invalid_argument);
  EXPECT_THROW(ieej_case_number(1, 3), std::invalid_argument);
  EXPECT_THROW(ieej_benchmark_case(0), std::invalid_argument);
}

// Ver.2 (config/plants/ieej_v2.yaml, hdd_plantparam_v2.m): its 18 models x 3 loop gains, typed here
// from the file (pert_idx, DeltaFn, DeltaZeta, DeltaGain, MechFn0, MechZeta0, MechGain0, Kf = 1.0),
// both ways.
TEST(IeejModel, Version2ModelsAndLoopGainsAreTheBenchmarksBothWays) {
  const int pert_idx[18][3] = {{1, 1, 1}, {1, 1, 2}, {1, 2, 1}, {1, 2, 2}, {1, 3, 1}, {1, 3, 2},
                               {2, 1, 1}, {2, 1, 2}, {2, 2, 1}, {2, 2, 2}, {2, 3, 1}, {2, 3, 2},
                               {3, 1, 1}, {3, 1, 2}, {3, 2, 1}, {3, 2, 2}, {3, 3, 1}, {3, 3, 2}};
  const double fn0[7] = {90, 3000, 4100, 5000, 7000, 12300, 16400};
  const double zeta0[7] = {0.5, 0.01, 0.03, 0.01, 0.01, 0.005, 0.005};
  const double gain0[7] = {1.0, -0.01, -1.0, 0.3, -1.0, 1.0, -1.0};
  const double delta_fn[3][7] = {
      {0, 0, 0, 0, 0, 0, 0}, {0, 1, 2.5, 0.5, 0.5, 0.5, 0.5}, {0, -2, -5, -2, -2, -2, -2}};
  const double delta_zeta[3][7] = {
      {0, 0, 0, 0, 0, 0, 0}, {0, 0, 0, 0, -50, -50, -50}, {0, 0, 0, 0, 100, 100, 100}};
  const double delta_gain[2][7] = {{0, 0, 0, 0, 0, 0, 0}, {0, -200, 20, -200, 0, 0, 0}};
  const double delta_kp[3] = {0.0, 0.10, -0.10};
  const IeejParams nom =
      load_ieej_v1(Config::load_file(std::string(HDD_SOURCE_DIR) + "/config/plants/ieej_v2.yaml"));
  EXPECT_EQ(nom.benchmark_version, 2);
  EXPECT_NEAR(nom.acceleration_constant(), 1.0 / 1e-3 / 2.54e-7,
              1e-3);  // Kp = Kf / m / Tp with Kf = 1.0
  EXPECT_EQ(ieej_variation_count(2), 54);
  std::vector<int> seen(55, 0);
  for (int m = 1; m <= 18; ++m)
    for (int g = 0; g < 3; ++g) {
      const int c = ieej_case_number(m, g, 2);
      ASSERT_GE(c, 1);
      ASSERT_LE(c, 54);
      ++seen[c];
      EXPECT_EQ(ieej_benchmark_case(c, 2).model, m);
      EXPECT_EQ(ieej_benchmark_case(c, 2).loop_gain_index, g);
      const IeejParams p = apply_ieej_variation(nom, c);
      const int* row = pert_idx[m - 1];
      for (int i = 0; i < 7; ++i) {
        EXPECT_NEAR(p.modes[i].frequency_hz, fn0[i] * (1 + delta_fn[row[0] - 1][i] / 100.0), 1e-9)
            << m << " " << i;
        EXPECT_NEAR(p.modes[i].damping, zeta0[i] * (1 + delta_zeta[row[1] - 1][i] / 100.0), 1e-15)
            << m << " " << i;
        EXPECT_NEAR(p.modes[i].gain, gain0[i] * (1 + delta_gain[row[2] - 1][i] / 100.0), 1e-15)
            << m << " " << i;
      }
      EXPECT_NEAR(p.acceleration_constant(), nom.acceleration_constant() * (1 + delta_kp[g]), 1e-3);
    }
  for (int c = 1; c <= 54; ++c) EXPECT_EQ(seen[c], 1) << "case " << c;
  EXPECT_EQ(ieej_benchmark_label(ieej_case_number(18, 2, 2), 2), "Model 18, loop gain -10 %");
  EXPECT_THROW(ieej_case_number(11, 0, 1), std::invalid_argument);  // Ver.1 has 10 models
  EXPECT_THROW(ieej_benchmark_case(31, 1), std::invalid_argument);
}

TEST(IeejModel, RestsAtPositionUnderHoldingCurrent) {
  auto model = make_plant_model(Config::load_file(kYaml));
  ASSERT_EQ(model->info().control_substeps, 2);
  const double p = 100.0;
  const DiscreteStateSpace d = model->linear_model();
  const Eigen::MatrixXd I_A =
      Eigen::MatrixXd::Identity(d.order(), d.order()) - Eigen::MatrixXd(d.A);
  const double dc = Eigen::RowVectorXd(d.C).dot(I_A.fullPivLu().solve(Eigen::VectorXd(d.B)));
  const double u0 = p / dc;
  model->reset(p);
  EXPECT_NEAR(model->position(), p, 1e-12 * p);
  EXPECT_NEAR(model->velocity(), 0.0, 1e-12);
  const double u[2] = {u0, u0}, zero[2] = {0.0, 0.0};
  double worst = 0.0;
  for (int k = 0; k < 20000; ++k) {
    model->advance(u, zero, 2);
    worst = std::max(worst, std::abs(model->position() - p));
  }
  EXPECT_LT(worst, 2.0 * kPi * 90.0 * 1e-5 * p);
  EXPECT_NEAR(model->position(), p, 1e-8 * p);
  // Without the holding current the 90 Hz spring pulls the head back towards 0 (the rest needs u0).
  model->reset(p);
  for (int k = 0; k < 2000; ++k) model->advance(zero, zero, 2);
  EXPECT_LT(std::abs(model->position()), 0.01 * p);
}

// Seek model: mode 1 is the rigid body; the head rests at p with no current, and a constant current
// accelerates it at Kp u (the flexible modes add a bounded offset of Kp u sum_{i>1} k_i / w_i^2).
TEST(IeejModel, SeekModeIsARigidBody) {
  Config c = Config::load_file(kYaml);
  YAML::Node node = YAML::Clone(c.node());
  node["seek_mode"] = true;
  auto model = make_plant_model(Config(node, kYaml, ""));
  model->reset(1234.0);
  const double zero[2] = {0.0, 0.0};
  for (int k = 0; k < 1000; ++k) model->advance(zero, zero, 2);
  EXPECT_NEAR(model->position(), 1234.0, 1e-9 * 1234.0);
  EXPECT_NEAR(model->velocity(), 0.0, 1e-9);
  model->reset(0.0);
  const IeejParams p = nominal();
  const double ua = 1e-3, u[2] = {ua, ua};
  const int n = 2000;
  for (int k = 0; k < n; ++k) model->advance(u, zero, 2);
  const double t = n * p.sample_time_s - p.input_delay_s;  // current on for t seconds
  // Rigid part exact: Kp u t^2 / 2 and Kp u t. A flexible mode's step response stays within twice
  // its DC value Kp |k| u / w^2 (position) and within Kp |k| u / w (velocity) for these dampings.
  double pos_bound = 0.0, vel_bound = 0.0;
  for (int i = 1; i < 7; ++i) {
    const double w = 2 * kPi * p.modes[i].frequency_hz;
    pos_bound += 2.0 * p.acceleration_constant() * std::abs(p.modes[i].gain) * ua / (w * w);
    vel_bound += p.acceleration_constant() * std::abs(p.modes[i].gain) * ua / w;
  }
  const double rigid = p.acceleration_constant() * ua * t * t / 2.0;  // ~1.07e4 track
  EXPECT_NEAR(model->position(), rigid, pos_bound + 1e-9 * rigid);
  EXPECT_NEAR(model->velocity(), p.acceleration_constant() * ua * t, vel_bound + 1e-9 * rigid / t);
}

TEST(IeejModel, BadInputNamesFileAndKey) {
  const std::string head =
      "model: ieej_v1\nsample_time_s: 3.787878787878788e-05\nforce_constant_n_per_a: "
      "0.9512\nmass_kg: 1.0e-3\n"
      "track_pitch_m: 2.54e-7\ninput_delay_s: 1.0e-5\n";
  auto message = [](const std::string& text) {
    try {
      make_plant_model(Config::parse(text, "bad.yaml"));
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string modes = "modes:\n  - {frequency_hz: 90, damping: 0.5, gain: 1}\n";
  EXPECT_NE(message(head + "modes:\n  - {frequency_hz: 90, damping: -0.5, gain: 1}\n")
                .find("bad.yaml:8: modes[0].damping: expected"),
            std::string::npos);
  EXPECT_NE(
      message(head + modes + "variation_case: 31\n").find("bad.yaml:9: variation_case: expected"),
      std::string::npos);
  EXPECT_NE(message(head + modes + "variation_case: 3\n").find("variation_case: expected 0 unless"),
            std::string::npos);
  EXPECT_NE(message(head + modes + "modez: 1\n").find("modez"), std::string::npos);
  EXPECT_NE(message(head + modes + "spindle_rpm: 5400\nservo_sectors: 220\n")
                .find("sample_time_s: expected 60 / (spindle_rpm"),
            std::string::npos);
}

// config/plants/double_integrator.yaml is the FSSMC paper's eq. (1)-(2): A = [[1, T], [0, 1]],
// B = [T^2 ky kv / 2, T ky kv] with kv = 951.2, ky = 3.937e6, T = 3.7879e-5 s.
// A plant file's `model:` picks its builder through one table: every file in config/plants gives
// the kind its text names and builds; the IEEJ files give their benchmark version (30 or 54
// cases); a misspelt name is refused at its line with every name.
TEST(PlantModelYaml, ModelNamesPickTheirBuilderAndAMisspeltOneIsRefused) {
  const std::string dir = std::string(HDD_SOURCE_DIR) + "/config/plants/";
  for (const char* file :
       {"cnf_rigid.yaml", "cnf_st31276a.yaml", "double_integrator.yaml", "ieej_v1.yaml",
        "ieej_v2.yaml", "skeleton_double_integrator.yaml", "vcm_emf.yaml"}) {
    const Config c = Config::load_file(dir + file);
    const PlantModelKind kind = plant_model_kind(c);
    EXPECT_EQ(plant_model_names().name(kind), c.node()["model"].Scalar()) << file;
    EXPECT_NE(make_plant_model(c), nullptr) << file;
  }
  const Config v1 = Config::load_file(dir + "ieej_v1.yaml"),
               v2 = Config::load_file(dir + "ieej_v2.yaml");
  EXPECT_EQ(load_ieej_v1(v1).benchmark_version, 1);
  EXPECT_EQ(load_ieej_v1(v2).benchmark_version, 2);
  EXPECT_EQ(ieej_variation_count(ieej_benchmark_version(plant_model_kind(v1))), 30);
  EXPECT_EQ(ieej_variation_count(ieej_benchmark_version(plant_model_kind(v2))), 54);
  try {
    make_plant_model(Config::parse("sample_time_s: 1.0e-4\nmodel: ieej_v3\n", "bad.yaml"));
    FAIL() << "accepted model: ieej_v3";
  } catch (const ConfigError& e) {
    EXPECT_EQ(std::string(e.what()),
              "bad.yaml:2: model: expected one of double_integrator, ieej_v1, ieej_v2, vcm_emf, "
              "cnf_st31276a, got \"ieej_v3\"");
  }
}

TEST(DoubleIntegratorYaml, GivesTheFssmcPapersEquation2) {
  auto model = make_plant_model(
      Config::load_file(std::string(HDD_SOURCE_DIR) + "/config/plants/double_integrator.yaml"));
  const DiscreteStateSpace d = model->linear_model();
  const double T = 3.7879e-5, K = 951.2 * 3.937e6;
  ASSERT_EQ(d.order(), 2);
  EXPECT_EQ(d.sample_time_s, T);
  EXPECT_NEAR(d.A(0, 0), 1.0, 1e-15);
  EXPECT_NEAR(d.A(0, 1), T, 1e-15 * T);
  EXPECT_NEAR(d.A(1, 1), 1.0, 1e-15);
  EXPECT_NEAR(d.B(0), T * T * K / 2.0, 1e-12 * T * T * K);
  EXPECT_NEAR(d.B(1), T * K, 1e-12 * T * K);
  EXPECT_EQ(model->info().input_unit, "A");
  EXPECT_EQ(model->info().output_unit, "track");
}

}  // namespace
}  // namespace hddservo::plant
