// The IEEJ benchmark's example controller with our notches: realisation, multirate closed-loop
// stability on the 30 variation cases (printed as a table), the closure checked against a time
// simulation of the law and the plant model, the holding-current reset, bad input; and the Bode
// sampling of monitor/bode.
#include "controller/ieej_baseline.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>

#include "common/discretize.hpp"
#include "monitor/bode.hpp"
#include "plant/ieej_model.hpp"

namespace hddservo::controller {
namespace {

using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;
const std::string kPlantYaml = std::string(HDD_SOURCE_DIR) + "/config/plants/ieej_v1.yaml";
// The Tustin-notch design (the tests below are about it); the benchmark's own example: IeejExample
// tests.
const std::string kLawYaml =
    std::string(HDD_SOURCE_DIR) + "/config/controllers/ieej_baseline_tustin.yaml";
const std::string kExampleYaml =
    std::string(HDD_SOURCE_DIR) + "/config/controllers/ieej_baseline.yaml";

std::unique_ptr<plant::PlantModel> plant_case(int c) {
  const Config base = Config::load_file(kPlantYaml);
  YAML::Node node = YAML::Clone(base.node());
  node["variation_case"] = c;
  return plant::make_plant_model(Config(node, kPlantYaml, ""));
}

std::unique_ptr<IeejBaselineLaw> law_for(const plant::PlantModel& model, const Config& law_config) {
  const LawContext ctx(model.design_model());
  auto law = make_law(law_config, ctx);
  auto* typed = dynamic_cast<IeejBaselineLaw*>(law.get());
  if (typed == nullptr) return nullptr;
  law.release();
  return std::unique_ptr<IeejBaselineLaw>(typed);
}

double radius(const IeejBaselineLaw& law, const plant::PlantModel& model, double extra_gain = 1.0) {
  DiscreteStateSpace k = law.compensator();
  k.C *= extra_gain;
  k.D *= extra_gain;
  return spectral_radius(multirate_closed_loop(k, law.notches().state_space(), model.linear_model(),
                                               model.info().control_substeps));
}

// The realised compensator is C(z) = (72 z^2 - 141.95 z + 70) / ((z^2 - z) 1665) at Ts (20
// frequencies, 1e-12).
TEST(IeejBaseline, CompensatorIsTheBenchmarksCz) {
  auto model = plant_case(0);
  auto law = law_for(*model, Config::load_file(kLawYaml));
  ASSERT_NE(law, nullptr);
  EXPECT_EQ(law->name(), "ieej_baseline");
  const double ts = 60.0 / 7200.0 / 220.0;
  EXPECT_NEAR(law->compensator().sample_time_s, ts, 1e-18);
  for (int i = 0; i < 20; ++i) {
    const double f = 20.0 * std::pow(13000.0 / 20.0, i / 19.0);
    const cd z = std::exp(cd(0.0, 2 * kPi * f * ts));
    const cd expected = (72.0 * z * z - 141.95 * z + 70.0) / ((z * z - z) * 1665.0);
    EXPECT_LT(std::abs(freqresp(law->compensator(), 2 * kPi * f) - expected),
              1e-12 * std::abs(expected))
        << f;
  }
  EXPECT_EQ(law->notches().specs().size(), 4u);
  EXPECT_NEAR(law->notches().state_space().sample_time_s, ts / 2.0, 1e-18);
}

// Closed-loop eigenvalues of the multirate loop (header of controller/ieej_baseline.hpp) inside the
// unit circle on the nominal plant and all 30 cases; the table printed is the report's measurement.
// The design keeps every case stable up to x1.8 loop gain (measured: x1.9); without the notches the
// nominal loop is unstable, so the notches are what stabilises it.
TEST(IeejBaseline, ClosedLoopStableOnAll30Cases) {
  const Config law_config = Config::load_file(kLawYaml);
  double worst = 0.0;
  int worst_case = -1;
  // Loop-gain factor g (compensator scaled by g) up to which the case stays stable, by bisection on
  // [1, 4] (resolution 0.1 %): the gain margin of the multirate loop.
  auto gain_margin = [&](const IeejBaselineLaw& law, const plant::PlantModel& model) {
    double lo = 1.0, hi = 4.0;
    if (radius(law, model, hi) < 1.0) return hi;
    while (hi / lo > 1.001) {
      const double mid = std::sqrt(lo * hi);
      (radius(law, model, mid) < 1.0 ? lo : hi) = mid;
    }
    return lo;
  };
  double worst_gm = 10.0;
  std::printf("case  max|eig|   max|eig| at x1.8 gain  gain margin  %s\n", "variation");
  for (int c = 0; c <= plant::ieej_variation_count(); ++c) {
    auto model = plant_case(c);
    auto law = law_for(*model, law_config);
    const double r = radius(*law, *model), r18 = radius(*law, *model, 1.8);
    const double gm = gain_margin(*law, *model);
    worst_gm = std::min(worst_gm, gm);
    std::printf("%4d  %.6f   %.6f               x%.3f (%4.1f dB)  %s\n", c, r, r18, gm,
                20 * std::log10(gm), plant::ieej_variation_label(c).c_str());
    EXPECT_LT(r, 1.0) << plant::ieej_variation_label(c);
    EXPECT_LT(r18, 1.0) << plant::ieej_variation_label(c);
    if (c > 0 && r > worst) worst = r, worst_case = c;
  }
  std::printf("worst over the 30 cases: max|eig| %.6f (case %d), gain margin x%.3f\n", worst,
              worst_case, worst_gm);
  // No notches: the nominal loop is unstable.
  auto model = plant_case(0);
  IeejBaselineParams p = load_ieej_baseline(law_config, model->info());
  p.notches.clear();
  const DiscreteStateSpace sub_sample = model->linear_model();
  const IeejBaselineLaw bare(p, &sub_sample);
  const double r_bare = radius(bare, *model);
  std::printf("nominal without notches: %.6f\n", r_bare);
  EXPECT_GT(r_bare, 1.0);
}

// The closure Phi against the loop actually run: the law's update() and the plant model's advance()
// from the plant at rest at 1 track (its equilibrium state, delay register 0) and the law at rest
// at 0 with r = 0. y_k = C_p [Phi^k z_0]_p to 1e-9 track over 3000 samples; the error also decays
// (|y| < 1e-3 at the end).
TEST(IeejBaseline, MultirateClosureMatchesTimeSimulation) {
  const Config base = Config::load_file(kPlantYaml);
  const plant::LinearPlantSpec spec = plant::ieej_spec(plant::load_ieej_v1(base));
  plant::LinearPlantModel model(spec);
  auto law = law_for(model, Config::load_file(kLawYaml));
  const DiscreteStateSpace pd = model.linear_model();
  const Eigen::MatrixXd phi =
      multirate_closed_loop(law->compensator(), law->notches().state_space(), pd, 2);
  const int np = pd.order();
  Eigen::VectorXd z = Eigen::VectorXd::Zero(phi.rows());
  z.head(spec.rest_direction.size()) =
      spec.rest_direction;  // plant at rest at 1 track; delay state 0
  model.reset(1.0);
  // The law starts with zero state (no holding current) so that the loop moves.
  IeejBaselineParams p = load_ieej_baseline(Config::load_file(kLawYaml), model.info());
  IeejBaselineLaw bare_start(p, nullptr);
  bare_start.reset(1.0);
  ControlInput in;
  ControlOutput out;
  double max_y = 0.0;
  for (int k = 0; k < 3000; ++k) {
    const double y_phi = Eigen::RowVectorXd(pd.C).dot(z.head(np));
    in.seq = k;
    in.measured = model.position();
    in.reference.position = 0.0;
    ASSERT_NEAR(in.measured, y_phi, 1e-9) << "k = " << k;
    max_y = std::max(max_y, std::abs(in.measured));
    ASSERT_EQ(bare_start.update(in, out), UpdateStatus::ok);
    ASSERT_EQ(out.n_u, 2);
    const double d[2] = {0.0, 0.0};
    model.advance(out.u, d, 2);
    z = phi * z;
  }
  EXPECT_GT(max_y, 0.5);  // it did move
  EXPECT_LT(std::abs(model.position()), 1e-3);
}

// reset(p) starts the law at the plant's holding current p / P(0): with the plant at rest at p and
// r = p the head stays within the delay-register kick (w1 Td p, see
// tests/plant/ieej_model_test.cpp) and settles to p.
TEST(IeejBaseline, ResetHoldsTheHeadAtPosition) {
  auto model = plant_case(0);
  auto law = law_for(*model, Config::load_file(kLawYaml));
  const double p = 100.0;
  EXPECT_GT(law->holding_current_per_track(), 0.0);
  model->reset(p);
  law->reset(p);
  ControlInput in;
  ControlOutput out;
  in.reference.position = p;
  double worst = 0.0;
  for (int k = 0; k < 20000; ++k) {
    in.measured = model->position();
    law->update(in, out);
    const double d[2] = {0.0, 0.0};
    model->advance(out.u, d, 2);
    worst = std::max(worst, std::abs(model->position() - p));
  }
  EXPECT_LT(worst, 2 * kPi * 90.0 * 1e-5 * p);
  EXPECT_LT(std::abs(model->position() - p), 1e-6 * p);
  EXPECT_NEAR(out.u[0], p * law->holding_current_per_track(), 1e-9);
}

// What reset(p) leaves: the equilibrium that holds the head at rest at p. With e = 0 the law's
// outputs (after the notches) are the plant's holding current p / P(0) from the first sample on, to
// 1e-12 relative, whatever the law did before the reset, and they are exactly a freshly built law's
// after the same reset. The benchmark's given notches (four-digit matrices) have a DC gain N(1) =
// 0.9999427, not 1: a compensator and notches both at rest at the holding current would hand the
// plant N(1) times it.
TEST(IeejBaseline, AResetLawsOutputsFromZeroErrorAreTheHoldingCurrent) {
  auto model = plant_case(0);
  auto law = law_for(*model, Config::load_file(kExampleYaml));
  auto fresh = law_for(*model, Config::load_file(kExampleYaml));
  ASSERT_NE(law, nullptr);
  const double dc = law->notches().response(0.0).real();
  ASSERT_GT(std::abs(dc - 1.0), 1e-6) << "notches of DC gain 1 would not tell";
  const double p = 100.0, holding = p * law->holding_current_per_track();
  ASSERT_GT(std::abs(holding), 1e-6);
  ControlInput in;
  ControlOutput out, expected;
  for (int k = 0; k < 200; ++k) {  // the law's state moves away from any rest
    in.seq = k;
    in.measured = 3.0 * std::sin(0.1 * k);
    in.reference.position = 0.0;
    ASSERT_EQ(law->update(in, out), UpdateStatus::ok);
  }
  law->reset(p);
  fresh->reset(p);
  in.measured = in.reference.position = p;
  for (int k = 0; k < 50; ++k) {
    in.seq = k;
    ASSERT_EQ(law->update(in, out), UpdateStatus::ok);
    ASSERT_EQ(fresh->update(in, expected), UpdateStatus::ok);
    for (int i = 0; i < out.n_u; ++i) {
      EXPECT_NEAR(out.u[i], holding, 1e-12 * std::abs(holding)) << k << " " << i;
      EXPECT_EQ(out.u[i], expected.u[i]) << k << " " << i;
    }
  }
}

TEST(IeejBaseline, BadInputNamesFileAndKey) {
  auto model = plant_case(0);
  auto message = [&](const std::string& text) {
    try {
      law_for(*model, Config::parse(text, "law.yaml"));
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string head =
      "law: ieej_baseline\nnumerator: [72.0, -141.95, 70.0]\ndenominator: [1665.0, -1665.0, 0.0]\n";
  const std::string m1 =
      message(head + "notches:\n  - {frequency_hz: 30000, depth_db: 10, width_hz: 100}\n");
  EXPECT_NE(m1.find("law.yaml:5: notches[0].frequency_hz:"), std::string::npos) << m1;
  EXPECT_NE(m1.find("Nyquist"), std::string::npos) << m1;
  EXPECT_NE(message("law: ieej_baseline\nnumerator: [1, 2, 3, 4]\ndenominator: [1, 0]\n")
                .find("numerator: expected a proper"),
            std::string::npos);
  EXPECT_NE(message(head + "notchez: []\n").find("notchez"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// The benchmark's example controller (config/controllers/ieej_baseline.yaml): followdemo.m's
// notches.

// followdemo.m's four notch filters, typed here from the benchmark file (not read from the YAML),
// in signal order (sys_NF = NF_4100 * NF_8200 * NF_12300 * NF_5000: NF_5000 acts first).
struct TypedSection {
  double a11, a12, a21, a22, b1, b2, c1, c2, d;
};
const TypedSection kFollowdemo[4] = {
    {1.533, -0.8506, 1, 0, 0.9308, 0, -0.1097, 0.1333, 0.9308},   // NF_5000
    {0.2247, -0.4117, 1, 0, 0.6945, 0, 0.01887, 0.5033, 0.6945},  // NF_12300
    {0.8627, -0.4936, 1, 0, 0.7434, 0, -0.2204, 0.4382, 0.7434},  // NF_8200
    {1.606, -0.8177, 1, 0, 0.935, 0, -0.1059, 0.1206, 0.935},     // NF_4100
};
// C (zI - A)^{-1} B + D of one 2x2 section, the inverse written out: adj(zI - A) / det(zI - A).
cd typed_response(const TypedSection& s, cd z) {
  const cd m11 = z - s.a11, m12 = -s.a12, m21 = -s.a21, m22 = z - s.a22;
  const cd det = m11 * m22 - m12 * m21;
  const cd x1 = (m22 * s.b1 - m12 * s.b2) / det, x2 = (-m21 * s.b1 + m11 * s.b2) / det;
  return s.c1 * x1 + s.c2 * x2 + s.d;
}

// The chain that runs (its stacked state-space model) and its response() equal the product of the
// four sections evaluated from followdemo.m's matrices at Tc = Ts / 2, at 12 frequencies from 100
// Hz to 26 kHz including the four notch centres (relative 1e-12); the chain runs at Tc.
TEST(IeejExample, NotchesAreFollowdemosMatrices) {
  auto model = plant_case(0);
  auto law = law_for(*model, Config::load_file(kExampleYaml));
  ASSERT_NE(law, nullptr);
  const double tc = 60.0 / 7200.0 / 220.0 / 2.0;
  const NotchChain& chain = law->notches();
  ASSERT_EQ(chain.section_models().size(), 4u);
  EXPECT_EQ(chain.state_space().order(), 8);
  EXPECT_NEAR(chain.state_space().sample_time_s, tc, 1e-18);
  for (const double f : {100.0, 1000.0, 3000.0, 4100.0, 5000.0, 6500.0, 8200.0, 10000.0, 12300.0,
                         15000.0, 20000.0, 26000.0}) {
    const double w = 2 * kPi * f;
    const cd z = std::exp(cd(0.0, w * tc));
    cd expected = 1.0;
    for (const TypedSection& s : kFollowdemo) expected *= typed_response(s, z);
    EXPECT_LT(std::abs(freqresp(chain.state_space(), w) - expected), 1e-12 * std::abs(expected))
        << f << " Hz";
    EXPECT_LT(std::abs(chain.response(w) - expected), 1e-12 * std::abs(expected)) << f << " Hz";
    std::printf("followdemo notches at %7.0f Hz: %7.2f dB\n", f,
                20 * std::log10(std::abs(expected)));
  }
  // The step() that the loop calls runs that model: an impulse through the chain equals the stacked
  // model's Markov parameters D, C B, C A B, ... (1e-15).
  NotchChain run = chain;
  run.reset();
  const DiscreteStateSpace& ss = chain.state_space();
  Vec x = ss.B;
  EXPECT_NEAR(run.step(1.0), ss.D, 1e-15);
  for (int k = 1; k < 50; ++k) {
    EXPECT_NEAR(run.step(0.0), Eigen::RowVectorXd(ss.C).dot(Eigen::VectorXd(x)), 1e-15) << k;
    x = Vec(ss.A * x);
  }
}

// The example closes a stable multirate loop on the nominal plant and all 30 variation cases (max
// |eig| of Phi below 1); the table is the report's measurement.
TEST(IeejExample, ClosedLoopStableOnAll30Cases) {
  const Config law_config = Config::load_file(kExampleYaml);
  double worst = 0.0;
  for (int c = 0; c <= plant::ieej_variation_count(); ++c) {
    auto model = plant_case(c);
    auto law = law_for(*model, law_config);
    const double r = radius(*law, *model);
    EXPECT_LT(r, 1.0) << plant::ieej_variation_label(c);
    if (c > 0) worst = std::max(worst, r);
  }
  std::printf("followdemo example: worst max|eig| over the 30 cases %.6f\n", worst);
}

TEST(IeejExample, GivenSectionErrorsNameFileAndKey) {
  auto model = plant_case(0);
  auto message = [&](const std::string& text) {
    try {
      law_for(*model, Config::parse(text, "law.yaml"));
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string head =
      "law: ieej_baseline\nnumerator: [72.0, -141.95, 70.0]\ndenominator: [1665.0, -1665.0, "
      "0.0]\nnotches:\n";
  // Stated at Ts, not Tc = Ts / 2.
  const std::string m1 =
      message(head +
              "  - {sample_time_s: 3.787878787878788e-05, a: [[1.606, -0.8177], [1, 0]], "
              "b: [0.935, 0], c: [-0.1059, 0.1206], d: 0.935}\n");
  EXPECT_NE(m1.find("law.yaml:5: notches[0].sample_time_s: expected the rate the filters run at"),
            std::string::npos)
      << m1;
  const std::string m2 =
      message(head +
              "  - {sample_time_s: 1.893939393939394e-05, a: [[1.606, -0.8177], [1]], "
              "b: [0.935, 0], c: [-0.1059, 0.1206], d: 0.935}\n");
  EXPECT_NE(m2.find("notches[0].a[1]: expected a row of 2 numbers"), std::string::npos) << m2;
  const std::string m3 =
      message(head +
              "  - {sample_time_s: 1.893939393939394e-05, a: [[2.0, 0], [1, 0]], "
              "b: [1, 0], c: [1, 0], d: 1}\n");
  EXPECT_NE(m3.find("notches[0].a: the section is not stable"), std::string::npos) << m3;
  const std::string m4 =
      message(head +
              "  - {sample_time_s: 1.893939393939394e-05, a: [[0.5, 0], [1, 0]], "
              "b: [1], c: [1, 0], d: 1}\n");
  EXPECT_NE(m4.find("notches[0].b: expected 2 numbers"), std::string::npos) << m4;
}

// monitor/bode: the sampled curves equal freqresp of the discrete model and of the continuous one
// times e^{-jw Td}; phases unwrapped (no step above 180 deg between neighbours); the SVG is
// written.
TEST(Bode, SamplesBothModelsAndWritesSvg) {
  const plant::LinearPlantSpec spec =
      plant::ieej_spec(plant::load_ieej_v1(Config::load_file(kPlantYaml)));
  const plant::LinearPlantModel model(spec);
  const monitor::BodeData b =
      monitor::bode_data(model, &spec.continuous, spec.input_delay_s, 400, 10.0);
  ASSERT_EQ(b.frequency_hz.size(), 400u);
  ASSERT_EQ(b.continuous_db.size(), 400u);
  const double nyquist = 0.5 / model.linear_model().sample_time_s;
  EXPECT_LT(b.frequency_hz.back(), nyquist);
  EXPECT_GT(b.frequency_hz.back(), 0.99 * nyquist);
  for (size_t i = 0; i < b.frequency_hz.size(); i += 37) {
    const double w = 2 * kPi * b.frequency_hz[i];
    const cd gd = freqresp(model.linear_model(), w);
    const cd gc = freqresp(spec.continuous, w) * std::exp(cd(0.0, -w * spec.input_delay_s));
    EXPECT_NEAR(b.discrete_db[i], 20 * std::log10(std::abs(gd)), 1e-9);
    EXPECT_NEAR(b.continuous_db[i], 20 * std::log10(std::abs(gc)), 1e-9);
    // Unwrapped phase equals the principal value modulo 360 deg.
    const double dd = std::remainder(b.discrete_deg[i] - std::arg(gd) * 180 / kPi, 360.0);
    const double dc = std::remainder(b.continuous_deg[i] - std::arg(gc) * 180 / kPi, 360.0);
    EXPECT_NEAR(dd, 0.0, 1e-7);
    EXPECT_NEAR(dc, 0.0, 1e-7);
  }
  for (size_t i = 1; i < b.frequency_hz.size(); ++i) {
    EXPECT_LT(std::abs(b.discrete_deg[i] - b.discrete_deg[i - 1]), 180.0);
    EXPECT_LT(std::abs(b.continuous_deg[i] - b.continuous_deg[i - 1]), 180.0);
  }
  // Well below Nyquist the discrete response is the continuous one x ZOH x delay (aliases
  // negligible at 10 Hz: below 1e-3 dB).
  EXPECT_NEAR(b.discrete_db[0], b.continuous_db[0], 1e-3);
  const std::string path = std::string(HDD_BINARY_DIR) + "/ieej_v1_bode_test.svg";
  monitor::write_bode_plot(path, model, &spec.continuous, spec.input_delay_s);
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_NE(ss.str().find("<svg"), std::string::npos);
  EXPECT_NE(ss.str().find("ieej_v1"), std::string::npos);
  std::filesystem::remove(path);
}

TEST(Bode, UnwrapPhase) {
  const std::vector<double> u = monitor::unwrap_phase({3.0, -3.0, 3.1, -3.1});
  EXPECT_NEAR(u[1], -3.0 + 2 * kPi, 1e-12);
  EXPECT_NEAR(u[2], 3.1, 1e-12);
  EXPECT_NEAR(u[3], -3.1 + 2 * kPi, 1e-12);
}

}  // namespace
}  // namespace hddservo::controller
