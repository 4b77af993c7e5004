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
