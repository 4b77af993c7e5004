// Run-out compensation (controller/runout_compensator.hpp) against independent computations:
//  - on a known loop (a first-order plant under proportional feedback, its S and PS written out by
//  hand),
//    a periodic disturbance is learned to the table the frequency response predicts at its
//    harmonics, and the error at a learned harmonic shrinks by the predicted factor rho_n per
//    revolution;
//  - a gap keeps the sector index on the sample index and teaches nothing for the gap's sectors;
//  - on the IEEJ example law and ieej_v1, the shipped design converges and a gain beyond the bound
//  (computed
//    here from the loop's open loop and the plant's sub-sample response decimated by hand) is
//    refused;
//  - the law file key's errors name the file, line and key.
#include "controller/runout_compensator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>

#include "controller/loop_model.hpp"
#include "plant/model.hpp"

namespace hddservo::controller {
namespace {

using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;
const std::string kRoot = HDD_SOURCE_DIR;

// u_k = -kp (y_k - r_k): the test's feedback law, S = (z - a) / (z - a + kp b) on the plant below.
class ProportionalLaw final : public ControlLaw {
 public:
  explicit ProportionalLaw(double kp) : kp_(kp) {}
  std::string name() const override { return "proportional"; }
  void reset(double) override {}
  UpdateStatus update(const ControlInput& in, ControlOutput& out) noexcept override {
    out.n_u = 1;
    out.u[0] = kp_ * (in.reference.position - in.measured);
    return UpdateStatus::ok;
  }

 private:
  double kp_;
};

// The known loop: x_{k+1} = a x_k + b u_k, y_k = x_k + d_k, u_k = -kp y_k + u_ff,k:
//   P = b / (z - a),  L = kp b / (z - a),  S = (z - a) / (z - p),  PS = b / (z - p),  p = a - kp b.
constexpr double kA = 0.9, kB = 0.5, kKp = 0.6;
cd hand_S(cd z) { return (z - kA) / (z - (kA - kKp * kB)); }
cd hand_PS(cd z) { return kB / (z - (kA - kKp * kB)); }

// Runs the known loop with the compensated law for `revolutions` of N samples, d_k = Re(D e^{j w_n
// k}), and returns y_k.
std::vector<double> run_known_loop(RunoutCompensatedLaw& law, int N, int n, cd D, int revolutions) {
  double x = 0.0;
  std::vector<double> y(static_cast<size_t>(N) * revolutions);
  law.reset(0.0);
  for (size_t k = 0; k < y.size(); ++k) {
    y[k] = x + std::real(D * std::polar(1.0, 2.0 * kPi * n * static_cast<double>(k) / N));
    ControlInput in;
    in.seq = static_cast<int64_t>(k);
    in.measured = y[k];
    ControlOutput out;
    law.update(in, out);
    x = kA * x + kB * out.u[0];
  }
  return y;
}

// The complex amplitude at harmonic n of N values: X = (2 / N) sum_s x_s e^{-j w_n s}.
cd harmonic(const double* x, int N, int n) {
  cd sum = 0.0;
  for (int s = 0; s < N; ++s) sum += x[s] * std::polar(1.0, -2.0 * kPi * n * s / N);
  return 2.0 * sum / static_cast<double>(N);
}

TEST(RunoutCompensator, LearnsTheTableTheFrequencyResponsePredicts) {
  const int N = 40, n = 3;
  const RunoutCompensationParams p{
      .sectors = N, .gain = 0.8, .filter_half_width = 2, .kernel = {1.0}, .kernel_first = 1};
  RunoutCompensatedLaw law(std::make_unique<ProportionalLaw>(kKp), p);
  const cd D = std::polar(0.7, 0.4);
  run_known_loop(law, N, n, D, 400);
  // The fixed point u* = -Q gamma z^m S D / (1 - Q (1 - gamma z^m PS)) at z = e^{j w_n}, Q(w) by
  // hand.
  const double w = 2.0 * kPi * n / N;
  const cd z = std::polar(1.0, w);
  const double Q =
      (1.0 + 2.0 * (2.0 / 3.0) * std::cos(w) + 2.0 * (1.0 / 3.0) * std::cos(2.0 * w)) / 3.0;
  const cd zm = std::pow(z, p.kernel_first);
  const cd expected =
      -Q * p.gain * zm * hand_S(z) * D / (1.0 - Q * (1.0 - p.gain * zm * hand_PS(z)));
  const cd learned = harmonic(law.compensator().table().data(), N, n);
  EXPECT_LT(std::abs(learned - expected), 1e-9 * std::abs(expected))
      << learned << " vs " << expected;
  // With Q < 1 the table is not -D / P: the filter's leak leaves y* = S D (1 - Q) / (1 - Q + Q
  // gamma z^m PS).
  EXPECT_GT(std::abs(learned - (-D * (z - kA) / kB)), 1e-3 * std::abs(expected));
  // Nothing at the other harmonics (the table is the response to harmonic n alone).
  EXPECT_LT(std::abs(harmonic(law.compensator().table().data(), N, 1)), 1e-9 * std::abs(expected));
}

TEST(RunoutCompensator, WithoutFilterTheTableIsMinusDOverP) {
  const int N = 40, n = 5;
  const RunoutCompensationParams p{
      .sectors = N, .gain = 0.5, .filter_half_width = 0, .kernel = {1.0}, .kernel_first = 1};
  RunoutCompensatedLaw law(std::make_unique<ProportionalLaw>(kKp), p);
  const cd D = std::polar(1.3, -1.1);
  const std::vector<double> y = run_known_loop(law, N, n, D, 300);
  const cd z = std::polar(1.0, 2.0 * kPi * n / N);
  const cd expected = -D * (z - kA) / kB;  // u* = -D / P
  EXPECT_LT(std::abs(harmonic(law.compensator().table().data(), N, n) - expected),
            1e-9 * std::abs(expected));
  // And the PES of the last revolution is gone.
  double worst = 0.0;
  for (size_t k = y.size() - N; k < y.size(); ++k) worst = std::max(worst, std::abs(y[k]));
  EXPECT_LT(worst, 1e-9);
}

TEST(RunoutCompensator, ErrorShrinksByRhoPerRevolution) {
  // Slow learning (rho close to 1), so the revolution map holds to well within the tolerance: the
  // loop's own transient (pole 0.6, 0.6^10 < 0.01) is short against N = 200 and the error changes
  // little from one revolution to the next.
  const int N = 200, n = 7;
  for (const int lead : {0, 1, 6}) {
    const RunoutCompensationParams p{
        .sectors = N, .gain = 0.15, .filter_half_width = 0, .kernel = {1.0}, .kernel_first = lead};
    RunoutCompensatedLaw law(std::make_unique<ProportionalLaw>(kKp), p);
    const cd D = std::polar(1.0, 0.3);
    const std::vector<double> y = run_known_loop(law, N, n, D, 12);
    const cd z = std::polar(1.0, 2.0 * kPi * n / N);
    const cd F = 1.0 - p.gain * std::pow(z, lead) * hand_PS(z);  // Q = 1
    // y* = 0 (Q = 1): the harmonic of y itself shrinks by F per revolution.
    for (int j = 3; j < 10; ++j) {
      const cd now = harmonic(&y[static_cast<size_t>(j) * N], N, n);
      const cd next = harmonic(&y[static_cast<size_t>(j + 1) * N], N, n);
      const cd ratio = next / now;
      EXPECT_NEAR(std::abs(ratio), std::abs(F), 0.01 * std::abs(F))
          << "lead " << lead << ", revolution " << j;
      EXPECT_NEAR(std::arg(ratio), std::arg(F), 0.01) << "lead " << lead << ", revolution " << j;
    }
  }
}

TEST(RunoutCompensator, CheckOnTheKnownLoop) {
  // rho_n = |1 - gamma z^m PS| with the hand PS; the check agrees, and refuses past gamma = 2 Re c
  // / |c|^2.
  const int N = 40;
  RunoutCompensationParams p{
      .sectors = N, .gain = 0.5, .filter_half_width = 0, .kernel = {1.0}, .kernel_first = 1};
  auto ps = [&](int n) { return hand_PS(std::polar(1.0, 2.0 * kPi * n / N)); };
  double bound = 1e300;
  for (int n = 0; n <= N / 2; ++n) {
    const cd c = std::polar(1.0, 2.0 * kPi * n * p.kernel_first / N) * ps(n);
    if (c.real() > 0.0)
      bound = std::min(bound, 2.0 * c.real() / std::norm(c));
    else
      bound = 0.0;
  }
  ASSERT_GT(bound, 0.0);
  p.gain = 0.99 * bound;
  EXPECT_TRUE(check_learning(p, ps).converges());
  p.gain = 1.01 * bound;
  const LearningCheck refused = check_learning(p, ps);
  EXPECT_FALSE(refused.converges());
  EXPECT_GE(refused.worst_rho, 1.0);
}

TEST(RunoutCompensator, GapKeepsTheSectorOnTheSampleIndexAndTeachesNothing) {
  const int N = 16;
  const RunoutCompensationParams p{
      .sectors = N, .gain = 0.25, .filter_half_width = 0, .kernel = {1.0}, .kernel_first = 3};
  RunoutCompensator c(p);
  // One revolution answered, error e_k = 1 + k / 100: sector (k - 3) mod N gets gamma e_k.
  for (int64_t k = 0; k < N; ++k) c.learn(k, 1.0 + k / 100.0, 0);
  for (int64_t k = 0; k < N; ++k)
    EXPECT_DOUBLE_EQ(c.table()[static_cast<size_t>((k - 3 + N) % N)], 0.25 * (1.0 + k / 100.0))
        << k;
  const std::vector<double> before = c.table();
  // Then samples 16..20 are missed and 21 is answered with e = 2 (skipped = 5).
  c.learn(N + 5, 2.0, 5);
  for (int64_t k = N; k < N + 5; ++k)  // the gap's sectors: unchanged
    EXPECT_EQ(c.table()[static_cast<size_t>((k - 3) % N)], before[static_cast<size_t>((k - 3) % N)])
        << k;
  EXPECT_DOUBLE_EQ(c.table()[static_cast<size_t>((N + 5 - 3) % N)],
                   before[(N + 5 - 3) % N] + 0.25 * 2.0);
  EXPECT_EQ(c.feedforward(N + 7), c.table()[7]);  // sector = sample mod N
  // A gap of more than a revolution is one revolution: bounded work, nothing learned.
  const std::vector<double> held = c.table();
  c.learn(N + 5 + 3 * N + 1, 0.0, 3 * N);
  EXPECT_EQ(c.table(), held);
}

// The gap rule written out on the whole history (no ring, no catch-up): e_j = 0 for a gap's sample
// j; an answered sample k teaches sector s = k - M, raw[s] = u_ff[s] + gamma sum_t kappa_t
// e_{s + first + t}, then u_ff[s - h] = sum_i q_i raw[s - h + i]; a gap's sample j only sets
// raw[j - M] = u_ff[j - M] (no correction) and rewrites no table value.
std::vector<double> table_by_hand(const RunoutCompensationParams& p, const std::vector<double>& pes,
                                  const std::vector<bool>& answered) {
  const int N = p.sectors, h = p.filter_half_width, M = p.newest();
  auto sec = [N](int64_t s) { return static_cast<size_t>(((s % N) + N) % N); };
  std::vector<double> table(static_cast<size_t>(N), 0.0), raw(static_cast<size_t>(N), 0.0);
  auto e = [&](int64_t j) {
    return j >= 0 && answered[static_cast<size_t>(j)] ? pes[static_cast<size_t>(j)] : 0.0;
  };
  for (int64_t k = 0; k < static_cast<int64_t>(pes.size()); ++k) {
    const int64_t s = k - M;
    if (!answered[static_cast<size_t>(k)]) {
      raw[sec(s)] = table[sec(s)];
      continue;
    }
    double correction = 0.0;
    for (size_t t = 0; t < p.kernel.size(); ++t)
      correction += p.kernel[t] * e(s + p.kernel_first + static_cast<int64_t>(t));
    raw[sec(s)] = table[sec(s)] + p.gain * correction;
    double sum = 0.0;
    for (int i = -h; i <= h; ++i)
      sum += (h + 1 - std::abs(i)) / static_cast<double>((h + 1) * (h + 1)) * raw[sec(s - h + i)];
    table[sec(s - h)] = sum;
  }
  return table;
}

TEST(RunoutCompensator, GapSectorsKeepTheirTableAndTheLearningResumesAfterIt) {
  // A multi-tap kernel (the inverse learning's shape: taps before and after the sector) and a
  // low-pass, so a gap's sample is in many sectors' sums and in the low-pass of its neighbours.
  const int N = 24;
  RunoutCompensationParams p{.sectors = N, .gain = 0.3, .filter_half_width = 2};
  p.kernel = {0.1, -0.25, 0.6, 1.0, 0.45, -0.2, 0.05};
  p.kernel_first = -3;  // M = 3
  // Ten revolutions of a deterministic PES, with gaps of 1, 2, 5, a revolution and 2.5
  // revolutions.
  const int64_t n = 10 * N;
  std::vector<double> pes(static_cast<size_t>(n));
  for (int64_t k = 0; k < n; ++k)
    pes[static_cast<size_t>(k)] = std::sin(0.37 * k) + 0.5 * std::cos(2.0 * kPi * 3 * k / N);
  std::vector<bool> answered(static_cast<size_t>(n), true);
  for (auto [from, length] :
       {std::pair<int64_t, int64_t>{30, 1}, {41, 2}, {60, 5}, {90, N}, {130, 5 * N / 2}})
    for (int64_t j = from; j < from + length; ++j) answered[static_cast<size_t>(j)] = false;
  RunoutCompensator c(p);
  int64_t last = -1;
  for (int64_t k = 0; k < n; ++k) {
    if (!answered[static_cast<size_t>(k)]) continue;
    c.learn(k, pes[static_cast<size_t>(k)], k - last - 1);
    last = k;
  }
  const std::vector<double> expected = table_by_hand(p, pes, answered);
  double scale = 0.0;
  for (double v : expected) scale = std::max(scale, std::abs(v));
  ASSERT_GT(scale, 0.1);  // the table learned something
  for (int s = 0; s < N; ++s)
    EXPECT_NEAR(c.table()[static_cast<size_t>(s)], expected[static_cast<size_t>(s)], 1e-12) << s;
}

TEST(RunoutCompensator, AnswerAfterAGapRewritesOnlyItsOwnSector) {
  // The inverse learning's N-tap kernel with h = 0: the answer after a gap of any length runs
  // (U1)-(U2) of its own sector only; every other sector keeps its value.
  const int N = 20;
  RunoutCompensationParams p{.sectors = N, .gain = 0.1, .filter_half_width = 0};
  p.kernel.assign(static_cast<size_t>(N), 0.0);
  for (int t = 0; t < N; ++t) p.kernel[static_cast<size_t>(t)] = 1.0 / (1.0 + t);
  p.kernel_first = N / 2 - N + 1;  // M = N / 2
  RunoutCompensator c(p);
  for (int64_t k = 0; k < 3 * N; ++k) c.learn(k, std::cos(0.9 * k), 0);
  for (int64_t gap : {int64_t{1}, int64_t{7}, int64_t{N}, int64_t{40 * N}}) {
    const std::vector<double> before = c.table();
    const int64_t k = 3 * N + gap;  // samples 3N .. k - 1 missed
    RunoutCompensator fresh = c;
    fresh.learn(k, 0.5, gap);
    const size_t own = static_cast<size_t>((k - N / 2) % N);
    for (size_t s = 0; s < static_cast<size_t>(N); ++s) {
      if (s == own) continue;
      EXPECT_EQ(fresh.table()[s], before[s]) << "gap " << gap << " sector " << s;
    }
  }
}

TEST(RunoutCompensatedLawAhead, InnerLawWithoutPredictionsGetsItsHeldOutputPlusEachSector) {
  // The proportional law predicts nothing: the compensated law plans kHeldPlan periods, each the
  // inner u_k (kp (r - y), as the plant would hold it) plus u_ff of its own sector k + 1 + h, but
  // the last one (held past the plan), which is u_k alone.
  const int N = 16;
  RunoutCompensatedLaw law(
      std::make_unique<ProportionalLaw>(kKp),
      {.sectors = N, .gain = 0.25, .filter_half_width = 0, .kernel = {1.0}, .kernel_first = 3});
  law.reset(0.0);
  ControlInput in;
  ControlOutput out;
  for (int64_t k = 0; k < 2 * N; ++k) {  // a table that differs per sector
    in.seq = k;
    in.measured = 0.1 * std::sin(0.7 * k) + 0.01 * k;
    law.update(in, out);
  }
  const std::vector<double> table = law.compensator().table();
  ASSERT_NE(table[3], table[4]);
  in.seq = 2 * N + 5;
  in.measured = 0.2;
  out = ControlOutput{};
  law.update(in, out);
  ASSERT_EQ(out.n_ahead, RunoutCompensatedLaw::kHeldPlan);
  const double inner = kKp * (0.0 - 0.2);
  EXPECT_DOUBLE_EQ(out.u[0], inner + table[static_cast<size_t>(in.seq % N)]);
  for (int h = 0; h + 1 < out.n_ahead; ++h)
    EXPECT_DOUBLE_EQ(out.u_ahead[h][0], inner + table[static_cast<size_t>((in.seq + 1 + h) % N)])
        << h;
  // The last period, held by the plant past the plan: the inner law's u_k alone.
  EXPECT_DOUBLE_EQ(out.u_ahead[out.n_ahead - 1][0], inner);
  // Nobody reads the predictions: none are made.
  in.seq += 1;
  in.predictions_wanted = false;
  out = ControlOutput{};
  law.update(in, out);
  EXPECT_EQ(out.n_ahead, 0);
}

TEST(RunoutCompensator, FilterIsZeroPhaseTriangular) {
  for (int h : {0, 1, 3}) {
    const RunoutCompensator c(
        {.sectors = 64, .gain = 1.0, .filter_half_width = h, .kernel = {1.0}, .kernel_first = 0});
    double sum = 0.0;
    for (double q : c.weights()) sum += q;
    EXPECT_NEAR(sum, 1.0, 1e-15);
    for (double w : {0.3, 1.1, 2.5}) {
      double response = 0.0;  // sum_i q_i cos(w i): real, the filter is symmetric
      for (int i = -h; i <= h; ++i)
        response += c.weights()[static_cast<size_t>(i + h)] * std::cos(w * i);
      EXPECT_NEAR(learning_filter_response(h, w), response, 1e-14) << h << " " << w;
    }
  }
}

// --- On the IEEJ example and ieej_v1 ---

const std::string kRroLaw = kRoot + "/config/controllers/ieej_baseline_rro.yaml";

std::unique_ptr<plant::PlantModel> ieej_plant() {
  return plant::make_plant_model(Config::load_file(kRoot + "/config/plants/ieej_v1.yaml"));
}

// P_ff by hand from the sub-sample model G_u(z_u) = C (z_u I - A)^{-1} B: the feed-forward of
// sample k is upsampled, held n_u sub-samples (H = sum_i z_u^{-i}) and the output decimated, so
//   P_ff(e^{jw}) = (1 / n_u) sum_r (G_u H)(e^{j (w + 2 pi r) / n_u}).
cd decimated_plant(const DiscreteStateSpace& g, int n_u, double w) {
  cd sum = 0.0;
  const int n = g.order();
  for (int r = 0; r < n_u; ++r) {
    const cd zu = std::polar(1.0, (w + 2.0 * kPi * r) / n_u);
    const Eigen::MatrixXcd Z =
        zu * Eigen::MatrixXcd::Identity(n, n) - Eigen::MatrixXd(g.A).cast<cd>();
    const cd G = (Eigen::RowVectorXd(g.C).cast<cd>() *
                  Z.partialPivLu().solve(Eigen::VectorXd(g.B).cast<cd>()))(0);
    cd H = 0.0;
    for (int i = 0; i < n_u; ++i) H += std::pow(zu, -i);
    sum += G * H;
  }
  return sum / static_cast<double>(n_u);
}

TEST(RunoutCompensatorIeej, ShippedDesignConvergesAndAGainBeyondTheBoundIsRefused) {
  const auto model = ieej_plant();
  const LawContext ctx(model->design_model());
  const Config file = Config::load_file(kRroLaw);
  auto law = make_law(file, ctx);
  const auto* rc = dynamic_cast<const RunoutCompensatedLaw*>(law.get());
  ASSERT_NE(rc, nullptr);
  const RunoutCompensationParams p = rc->compensator().params();
  EXPECT_EQ(p.sectors, 220);
  // The bound by hand: rho_n(gamma) = Q_n |1 - gamma c_n|, c_n = e^{j w_n m} PS_n, PS = P_ff / (1 +
  // L).
  const auto feedback = linear_law_model(rc->inner());
  ASSERT_TRUE(feedback);
  const LiftedPlant lifted =
      lift_plant(model->design_model().discrete, model->info().control_substeps);
  const double T = model->info().sample_time_s;
  double bound = 1e300;
  int limiting = -1;
  for (int n = 1; n <= p.sectors / 2; ++n) {
    const double w = 2.0 * kPi * n / p.sectors, f = n / (p.sectors * T);
    const cd ps =
        decimated_plant(model->design_model().discrete, model->info().control_substeps, w) /
        (1.0 + open_loop(lifted, *feedback, f));
    cd k = 0.0;  // the learning filter K(e^{jw}) of the shipped design
    for (size_t t = 0; t < p.kernel.size(); ++t)
      k += p.kernel[t] * std::polar(1.0, w * (p.kernel_first + static_cast<double>(t)));
    const cd c = k * ps;
    if (p.gain * std::abs(c) < 1e-9) continue;  // outside the learning bands: not learned
    const double Q = learning_filter_response(p.filter_half_width, w);
    // Q |1 - g c| = 1: |c|^2 g^2 - 2 Re c g + 1 - 1 / Q^2 = 0, the positive root (none when Q = 0).
    if (Q < 1e-12) continue;
    const double disc = c.real() * c.real() - std::norm(c) * (1.0 - 1.0 / (Q * Q));
    const double g = disc < 0.0 ? 0.0 : (c.real() + std::sqrt(disc)) / std::norm(c);
    if (g < bound) bound = g, limiting = n;
  }
  std::printf("ieej_baseline + runout_compensation: gain %.4g, bound %.4g (harmonic %d, %.0f Hz)\n",
              p.gain, bound, limiting, limiting / (p.sectors * T));
  EXPECT_LT(p.gain, bound);
  // The same design with its gain beyond the bound: refused at the key, with the file and line.
  for (const double factor : {1.03, 1.5}) {
    YAML::Node node = YAML::Clone(file.node());
    node["runout_compensation"]["gain"] = factor * bound;
    try {
      make_law(Config(node, kRroLaw, ""), ctx);
      ADD_FAILURE() << "gain " << factor << " x bound accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("runout_compensation.gain"), std::string::npos)
          << e.what();
      EXPECT_NE(std::string(e.what()).find("does not converge"), std::string::npos) << e.what();
    }
  }
  YAML::Node node = YAML::Clone(file.node());
  node["runout_compensation"]["gain"] = 0.97 * bound;
  EXPECT_NO_THROW(make_law(Config(node, kRroLaw, ""), ctx));
}

// The shipped design learns with the nominal loop's inverse; on each of the 30 variation cases of
// ieej_v1 its learning must still converge: rho_n = |Q_n| |1 - gamma K_n PS_case,n| < 1 at every
// harmonic it learns, PS_case from the case's own sub-sample model (decimated by hand) and the
// law's open loop on it.
TEST(RunoutCompensatorIeej, ShippedDesignConvergesOnAll30Cases) {
  const Config base = Config::load_file(kRoot + "/config/plants/ieej_v1.yaml");
  const auto nominal = plant::make_plant_model(base);
  const LawContext ctx(nominal->design_model());
  auto law = make_law(Config::load_file(kRroLaw), ctx);
  const auto* rc = dynamic_cast<const RunoutCompensatedLaw*>(law.get());
  ASSERT_NE(rc, nullptr);
  const RunoutCompensationParams p = rc->compensator().params();
  const auto feedback = linear_law_model(rc->inner());
  ASSERT_TRUE(feedback);
  const int n_u = nominal->info().control_substeps;
  const double T = nominal->info().sample_time_s;
  double worst = 0.0;
  int worst_case = 0, worst_n = 0;
  for (int c = 1; c <= 30; ++c) {
    YAML::Node node = YAML::Clone(base.node());
    node["variation_case"] = c;
    const auto model = plant::make_plant_model(Config(node, "ieej_v1.yaml", ""));
    const LiftedPlant lifted = lift_plant(model->linear_model(), n_u);
    for (int n = 1; n <= p.sectors / 2; ++n) {
      const double w = 2.0 * kPi * n / p.sectors;
      const cd ps = decimated_plant(model->linear_model(), n_u, w) /
                    (1.0 + open_loop(lifted, *feedback, n / (p.sectors * T)));
      cd k = 0.0;
      for (size_t t = 0; t < p.kernel.size(); ++t)
        k += p.kernel[t] * std::polar(1.0, w * (p.kernel_first + static_cast<double>(t)));
      if (p.gain * std::abs(k * ps) < 1e-9) continue;
      const double rho =
          learning_filter_response(p.filter_half_width, w) * std::abs(1.0 - p.gain * k * ps);
      if (rho > worst) worst = rho, worst_case = c, worst_n = n;
    }
  }
  std::printf(
      "shipped run-out compensation on the 30 cases: worst rho %.6f (case %d, harmonic %d)\n",
      worst, worst_case, worst_n);
  EXPECT_LT(worst, 1.0);
}

TEST(RunoutCompensatorIeej, KeyErrorsNameFileLineAndKey) {
  const auto model = ieej_plant();
  const LawContext ctx(model->design_model());
  // pd_lead_ieej's lines, then the key on line 7.
  const std::string law_text =
      "law: pd_lead\ndesign:\n  bandwidth_hz: 300\n  damping: 0.7\n  acceleration_constant: "
      "3.7449e9\n"
      "derivative_filter_hz: 1000\n";
  auto error_of = [&](const std::string& key_text) {
    const std::string text = law_text + key_text;
    try {
      make_law(Config::parse(text, "bad.yaml"), ctx);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(error_of("runout_compensation: { sectors: 220 }\n").find("gain"), std::string::npos);
  EXPECT_NE(error_of("runout_compensation: { sectors: 220, gain: -1 }\n").find("bad.yaml:7"),
            std::string::npos);
  EXPECT_NE(error_of("runout_compensation: { sectors: 220, gain: 0.001, filter_half_width: 56 }\n")
                .find("filter_half_width"),
            std::string::npos);
  EXPECT_NE(error_of("runout_compensation: { sectors: 220, gain: 0.001, lead_samples: 111 }\n")
                .find("lead_samples"),
            std::string::npos);
  EXPECT_NE(error_of("runout_compensation: { sectors: 220, gain: 0.001, leak: 1 }\n").find("leak"),
            std::string::npos);
  EXPECT_NE(error_of("runout_compensation: 3\n").find("runout_compensation"), std::string::npos);
  EXPECT_NE(error_of("runout_compensation: { sectors: 220, gain: 0.01, learning: inverse }\n")
                .find("bands_hz"),
            std::string::npos);
  EXPECT_NE(error_of("runout_compensation: { sectors: 220, gain: 0.01, learning: inverse, "
                     "bands_hz: [[3000, 100]] }\n")
                .find("lo < hi"),
            std::string::npos);
  EXPECT_NE(error_of("runout_compensation: { sectors: 220, gain: 0.01, bands_hz: [[0, 100]] }\n")
                .find("only with learning: inverse"),
            std::string::npos);
  EXPECT_EQ(error_of("runout_compensation: { sectors: 220, gain: 0.01, learning: inverted }\n"),
            "bad.yaml:7: runout_compensation.learning: expected one of lead, inverse, got "
            "\"inverted\"");
}

// The identified harmonics' keys (controller/harmonic_identification.hpp): refused with the key
// named when they overlap bands_hz, come without identified_bands_hz or with the lead, or are out
// of range; accepted otherwise, with the harmonics of the band and the nominal PS of each.
TEST(RunoutCompensatorIeej, IdentifiedHarmonicKeys) {
  const auto model = ieej_plant();
  const LawContext ctx(model->design_model());
  const Config file = Config::load_file(kRroLaw);
  auto build = [&](const std::string& extra) {
    YAML::Node node = YAML::Clone(file.node());
    const YAML::Node add = YAML::Load(extra);
    for (const auto& kv : add) node["runout_compensation"][kv.first.as<std::string>()] = kv.second;
    return make_law(Config(node, "rro.yaml", ""), ctx);
  };
  auto error_of = [&](const std::string& extra) {
    try {
      build(extra);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(error_of("{ identified_bands_hz: [[2000, 3000]], identification_prior_pes: 1e-4 }")
                .find("is also in bands_hz"),
            std::string::npos);
  EXPECT_NE(error_of("{ identified_gain: 0.1 }").find("only with identified_bands_hz"),
            std::string::npos);
  EXPECT_NE(error_of("{ identified_bands_hz: [[7000, 8000]] }").find("identification_prior_pes"),
            std::string::npos);
  EXPECT_NE(error_of("{ identified_bands_hz: [[7000, 8000]], identification_prior_pes: 1e-4, "
                     "identified_gain: 1.5 }")
                .find("identified_gain"),
            std::string::npos);
  EXPECT_NE(error_of("{ identified_bands_hz: [[7000, 8000]], identification_prior_pes: 1e-4, "
                     "learning: lead }")
                .find("only with learning: inverse"),
            std::string::npos);
  const auto law = build("{ identified_bands_hz: [[7000, 8000]], identification_prior_pes: 1e-4 }");
  const auto* rc = dynamic_cast<const RunoutCompensatedLaw*>(law.get());
  ASSERT_NE(rc, nullptr);
  const HarmonicIdentificationParams& id = rc->compensator().harmonics().params();
  // 7000 .. 8000 Hz at 120 Hz a harmonic: n = 59 .. 66.
  ASSERT_EQ(id.harmonics, (std::vector<int>{59, 60, 61, 62, 63, 64, 65, 66}));
  const auto feedback = linear_law_model(rc->inner());
  ASSERT_TRUE(feedback);
  const LiftedPlant lifted =
      lift_plant(model->design_model().discrete, model->info().control_substeps);
  const double T = model->info().sample_time_s;
  for (size_t h = 0; h < id.harmonics.size(); ++h) {
    const int n = id.harmonics[h];
    const cd ps = decimated_plant(model->design_model().discrete, model->info().control_substeps,
                                  2.0 * kPi * n / 220) /
                  (1.0 + open_loop(lifted, *feedback, n / (220 * T)));
    EXPECT_LT(std::abs(id.nominal[h] - ps), 1e-9 * std::abs(ps)) << n;
  }
  EXPECT_EQ(id.gain, 0.5);
  EXPECT_EQ(id.forgetting, 1.0);
}

TEST(RunoutCompensatorIeej, NonlinearLawIsRefused) {
  const auto model =
      plant::make_plant_model(Config::load_file(kRoot + "/config/plants/cnf_st31276a.yaml"));
  const LawContext ctx(model->design_model());
  const Config ptos = Config::load_file(kRoot + "/config/controllers/ptos.yaml");
  YAML::Node node = YAML::Clone(ptos.node());
  node["runout_compensation"] = YAML::Load("{ sectors: 220, gain: 0.001 }");
  try {
    make_law(Config(node, "ptos_rro.yaml", ""), ctx);
    ADD_FAILURE() << "ptos with run-out compensation accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("nonlinear"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace hddservo::controller
