// The loop analysis (controller/loop_model.hpp, scenario/loop.hpp) against independent
// computations:
//  - a simulated sine response: the law's own update() closed around the plant model's own
//  advance(), a
//    sine added to the measurement; the complex ratio measured/disturbance over whole periods after
//    the transient equals S = 1/(1 + L) at that frequency;
//  - the closed-loop eigenvalues of the loop stepped sub-sample by sub-sample (not lifted): stable
//  at the
//    loop's gain, a pole crossing the unit circle when the gain is scaled by the gain margin, and a
//    pole on the circle at the crossover when the loop is rotated by the phase margin; for
//    ieej_baseline also the eigenvalues of controller::multirate_closed_loop, written separately
//    for that law;
//  - the report's loop section shows loop.json's numbers, and loop.json is what `servo loop`
//  computes.
#include "scenario/loop.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <complex>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <regex>
#include <set>

#include "controller/ieej_baseline.hpp"
#include "plant/model.hpp"
#include "report/report.hpp"
#include "scenario/run.hpp"

namespace hddservo::scenario {
namespace {

using cd = std::complex<double>;
using nlohmann::json;
const std::string kSource = HDD_SOURCE_DIR;

ScenarioSpec scenario(const std::string& name, const std::string& controller = "") {
  ScenarioSpec s = load_scenario(kSource + "/config/scenarios/" + name + ".yaml");
  if (!controller.empty())
    s.controller_config =
        Config::load_file(kSource + "/config/controllers/" + controller + ".yaml");
  return s;
}

struct Loop {
  std::unique_ptr<plant::PlantModel> model;
  std::unique_ptr<controller::ControlLaw> law;
  controller::LinearLawModel linear;
  controller::LiftedPlant lifted;
  controller::LoopAnalysis analysis;
};

Loop build(const ScenarioSpec& spec) {
  Loop l;
  l.model = plant::make_plant_model(spec.plant_config);
  l.law =
      controller::make_law(spec.controller_config, controller::LawContext(l.model->design_model()));
  auto linear = controller::linear_law_model(*l.law);
  EXPECT_TRUE(linear.has_value()) << spec.name;
  l.linear = *linear;
  l.lifted = controller::lift_plant(l.model->linear_model(), l.model->info().control_substeps);
  l.analysis = controller::analyze_loop(l.lifted, l.linear);
  return l;
}

// Runs the law and the plant model in closed loop with y_k = position_k + a sin(2 pi f k T) and
// returns sum y_k e^{-j w k T} / sum d_k e^{-j w k T} over the last `periods` whole periods (f = m
// / (N T)).
cd simulated_sensitivity(const Loop& l, double f_wanted, double settle_s) {
  const double T = l.model->info().sample_time_s;
  const int n_u = l.model->info().control_substeps;
  const int window = static_cast<int>(std::lround(0.05 / T));  // 50 ms of whole periods
  const int cycles = std::max(1, static_cast<int>(std::lround(f_wanted * window * T)));
  const double f = cycles / (window * T), w = 2.0 * std::numbers::pi * f;
  const int settle = static_cast<int>(std::lround(settle_s / T));
  const double amplitude = 0.01;  // [track]: inside every boundary layer, far from saturation
  l.model->reset(0.0);
  l.law->reset(0.0);
  controller::ControlInput in;
  controller::ControlOutput out;
  const double zeros[kMaxSubsteps] = {};
  cd Y = 0.0, D = 0.0;
  for (int k = 0; k < settle + window; ++k) {
    const double d = amplitude * std::sin(w * k * T);
    in.seq = k;
    in.measured = l.model->position() + d;
    EXPECT_EQ(l.law->update(in, out), controller::UpdateStatus::ok);
    EXPECT_EQ(out.n_u, n_u);
    l.model->advance(out.u, zeros, out.n_u);
    if (k >= settle) {
      const cd e = std::polar(1.0, -w * k * T);
      Y += in.measured * e;
      D += d * e;
    }
  }
  return Y / D;
}

double sensitivity_db(const Loop& l, double f) {
  return -20.0 * std::log10(std::abs(1.0 + controller::open_loop(l.lifted, l.linear, f)));
}

struct Case {
  const char* scenario;
  const char* controller;  // "" = the scenario's
  double settle_s;
};
const Case kCases[] = {{"demo", "", 0.2},           {"ieej_follow", "", 0.5},
                       {"fssmc_follow", "", 0.5},   {"fssmc_follow", "smc", 0.5},
                       {"shim_seek_ieej", "", 0.5}, {"ieej_follow_pd_lead", "", 0.6}};

// The tolerance: 1e-3 of |S| on the complex ratio. What is left of the slowest closed-loop pole
// after the settling time (spectral radius^samples) is below 1e-5 for every case; the window's
// leakage at whole periods is zero. A law model off by one sample, a wrong sign or gain gives
// errors of order 1.
TEST(Loop, SimulatedSineResponseEqualsSensitivity) {
  for (const Case& c : kCases) {
    const Loop l = build(scenario(c.scenario, c.controller));
    const controller::LoopMargins& m = l.analysis.margins;
    ASSERT_TRUE(m.stable) << c.scenario << " " << c.controller;
    const double T = l.model->info().sample_time_s;
    EXPECT_LT(std::pow(m.spectral_radius, c.settle_s / T), 1e-5) << c.scenario;
    // Below the crossover, at the peak of |S|, and between the peak and Nyquist.
    for (double f :
         {0.3 * m.crossover_hz, m.peak_sensitivity_hz, 0.5 * (m.peak_sensitivity_hz + 0.5 / T)}) {
      const double window = std::lround(0.05 / T) * T;
      const double f_run =
          std::max(1.0, std::round(f * window)) / window;  // as simulated_sensitivity rounds it
      const cd measured = simulated_sensitivity(l, f, c.settle_s);
      const cd expected = 1.0 / (1.0 + controller::open_loop(l.lifted, l.linear, f_run));
      EXPECT_LT(std::abs(measured - expected), 1e-3 * std::abs(expected))
          << c.scenario << " " << c.controller << " at " << f_run << " Hz: |S| simulated "
          << std::abs(measured) << ", computed " << std::abs(expected);
    }
    // The reported peak is a maximum of |S| on a fine grid (the refinement found it, it did not
    // guess).
    for (double r = 0.9; r <= 1.1; r += 0.005)
      EXPECT_LE(sensitivity_db(l, m.peak_sensitivity_hz * r), m.peak_sensitivity_db + 1e-9)
          << c.scenario;
  }
}

// Phi of the loop stepped one sub-sample at a time on z = [x_p (at Tu); x_law], the law's input
// scaled by `gain`: column i is z_{k+1} for z_k = e_i. Uses the plant's sub-sample model directly
// (no lifting).
Eigen::MatrixXcd stepped_closed_loop(const Loop& l, cd gain) {
  const DiscreteStateSpace p = l.model->linear_model();
  const int np = p.order(), nc = static_cast<int>(l.linear.A.rows()), n_u = l.linear.substeps();
  const Eigen::MatrixXcd Ap = Eigen::MatrixXd(p.A).cast<cd>();
  const Eigen::VectorXcd Bp = Eigen::VectorXd(p.B).cast<cd>();
  const Eigen::RowVectorXcd Cp = Eigen::RowVectorXd(p.C).cast<cd>();
  Eigen::MatrixXcd phi(np + nc, np + nc);
  for (int i = 0; i < np + nc; ++i) {
    Eigen::VectorXcd z = Eigen::VectorXcd::Zero(np + nc);
    z(i) = 1.0;
    Eigen::VectorXcd xp = z.head(np), xc = z.tail(nc);
    const cd y = gain * (Cp * xp)(0);
    const Eigen::VectorXcd xc_next = l.linear.A.cast<cd>() * xc + l.linear.B.cast<cd>() * y;
    for (int j = 0; j < n_u; ++j) {
      const cd u = (l.linear.C.row(j).cast<cd>() * xc)(0) + l.linear.D(j) * y;
      xp = Ap * xp + Bp * u;
    }
    phi.col(i) << xp, xc_next;
  }
  return phi;
}

double radius(const Eigen::MatrixXcd& phi) { return phi.eigenvalues().cwiseAbs().maxCoeff(); }

TEST(Loop, MarginsAgreeWithClosedLoopEigenvalues) {
  for (const Case& c : kCases) {
    const Loop l = build(scenario(c.scenario, c.controller));
    const controller::LoopMargins& m = l.analysis.margins;
    const std::string what = std::string(c.scenario) + " " + c.controller;
    EXPECT_NEAR(radius(stepped_closed_loop(l, 1.0)), m.spectral_radius, 1e-9) << what;
    EXPECT_LT(m.spectral_radius, 1.0) << what;
    // Gain margin: the loop stays stable up to the margin and loses it just beyond.
    ASSERT_TRUE(std::isfinite(m.gain_margin_db)) << what;
    const double g = std::pow(10.0, m.gain_margin_db / 20.0);
    EXPECT_LT(radius(stepped_closed_loop(l, g * (1.0 - 1e-3))), 1.0) << what;
    EXPECT_GT(radius(stepped_closed_loop(l, g * (1.0 + 1e-3))), 1.0) << what;
    // Phase margin: rotated by e^{-j PM}, 1 + e^{-j PM} L has a root at the crossover, so the loop
    // has a pole on the unit circle at z = e^{j 2 pi f T} there.
    const double T = l.lifted.sample_time_s;
    const cd zc = std::polar(1.0, 2.0 * std::numbers::pi * m.phase_margin_hz * T);
    const Eigen::VectorXcd poles =
        stepped_closed_loop(l, std::polar(1.0, -m.phase_margin_deg * std::numbers::pi / 180.0))
            .eigenvalues();
    double nearest = INFINITY;
    for (int i = 0; i < poles.size(); ++i) nearest = std::min(nearest, std::abs(poles(i) - zc));
    EXPECT_LT(nearest, 1e-6) << what << ": no pole at the crossover " << m.phase_margin_hz << " Hz";
    // A first crossover below the phase-margin one, or the same.
    EXPECT_LE(m.crossover_hz, m.phase_margin_hz * (1.0 + 1e-12)) << what;
  }
}

// pd_lead_ieej.yaml's design (PD/lead on ieej_v1, nominal plant) meets the bounds its file states,
// as `servo loop` computes them (analyze_scenario_loop, the tool's numbers;
// MarginsAgreeWithClosedLoopEigenvalues checks those against the closed loop's eigenvalues for this
// scenario): a crossover of several hundred Hz, phase margin >= 35 deg, gain margin >= 4 dB, max
// |S| <= 6 dB, stable; one gain crossover (the 4.1 kHz arm mode stays below 0 dB: gain-stabilised,
// not only phase-stabilised).
TEST(Loop, PdLeadIeejDesignMeetsItsStatedMargins) {
  const ScenarioLoop loop = analyze_scenario_loop(scenario("ieej_follow_pd_lead"));
  ASSERT_TRUE(loop.linear) << loop.why_not;
  EXPECT_EQ(loop.law, "pd_lead");
  EXPECT_EQ(loop.plant_model, "ieej_v1");
  const controller::LoopMargins& m = loop.analysis.margins;
  EXPECT_LT(m.spectral_radius, 1.0);
  EXPECT_GE(m.crossover_hz, 300.0);
  EXPECT_LE(m.crossover_hz, 1000.0);
  EXPECT_EQ(m.gain_crossovers, 1);
  EXPECT_GE(m.phase_margin_deg, 35.0);
  EXPECT_GE(m.gain_margin_db, 4.0);
  EXPECT_LE(m.peak_sensitivity_db, 6.0);
  std::printf(
      "pd_lead_ieej: crossover %.6g Hz, phase margin %.6g deg, gain margin %.6g dB at %.6g Hz, max "
      "|S| %.6g dB\n",
      m.crossover_hz, m.phase_margin_deg, m.gain_margin_db, m.gain_margin_hz,
      m.peak_sensitivity_db);
}

TEST(Loop, IeejBaselineEigenvaluesEqualTheLawsOwnMultirateClosure) {
  const Loop l = build(scenario("ieej_follow"));
  const auto& law = dynamic_cast<const controller::IeejBaselineLaw&>(*l.law);
  const double own = controller::spectral_radius(
      controller::multirate_closed_loop(law.compensator(), law.notches().state_space(),
                                        l.model->linear_model(), l.model->info().control_substeps));
  EXPECT_NEAR(l.analysis.margins.spectral_radius, own, 1e-9);
}

std::string temp_dir(const std::string& name) {
  const std::string d =
      std::string(HDD_BINARY_DIR) + "/loop_test_" + name + "_" + std::to_string(::getpid());
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// A sim run directory (summary, trace, run record with loop.json), as `servo sim` leaves it.
std::string sim_directory(const std::string& name, const ScenarioSpec& spec) {
  const std::string dir = temp_dir(name);
  write_run_record(dir, spec);
  const SimResult r = simulate(spec);
  monitor::write_json(dir + "/summary.json", r.summary);
  return dir;
}

TEST(Loop, ReportShowsTheToolsNumbers) {
  Overrides o;
  o.duration_s = 0.05;
  const ScenarioSpec spec = load_scenario(kSource + "/config/scenarios/ieej_follow.yaml", o);
  const std::string dir = sim_directory("report", spec);
  const json tool = loop_json(analyze_scenario_loop(spec));  // what `servo loop` prints and writes
  std::ifstream in(dir + "/loop.json");
  const json file = json::parse(in);
  EXPECT_EQ(file["margins"], json::parse(tool["margins"].dump()))
      << "loop.json is the tool's analysis";
  const std::string html = report::render_report(report::read_run_directory(dir));
  const std::regex span("<span class='nl' data-key='([^']*)'( data-null='1')?>([^<]*)</span>");
  std::set<std::string> keys;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), span); it != std::sregex_iterator();
       ++it) {
    const std::string key = (*it)[1];
    keys.insert(key);
    const json& v = tool.at(json::json_pointer(key));
    if ((*it)[2].matched) {
      EXPECT_TRUE(v.is_null()) << key;
    } else if (v.is_boolean()) {
      EXPECT_EQ((*it)[3].str(), v.get<bool>() ? "yes" : "no") << key;
    } else {
      const double shown = std::stod((*it)[3]), expected = v.get<double>();
      EXPECT_NEAR(shown, expected, 5e-6 * std::abs(expected)) << key;  // 6 significant digits
    }
  }
  for (const auto& [k, v] : tool["margins"].items())
    EXPECT_TRUE(keys.count("/margins/" + k)) << k << " not on the page";
  EXPECT_NE(html.find("<section id='loop'>"), std::string::npos);
  // The tool's text carries the same numbers.
  const std::string text = loop_text(tool);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g deg", tool["margins"]["phase_margin_deg"].get<double>());
  EXPECT_NE(text.find(buf), std::string::npos) << text;
}

TEST(Loop, NonlinearLawIsRecordedWithTheReason) {
  const ScenarioSpec spec = load_scenario(kSource + "/config/scenarios/cnf_seek.yaml");
  const json j = loop_json(analyze_scenario_loop(spec));
  EXPECT_FALSE(j["linear"].get<bool>());
  EXPECT_NE(j["why_not"].get<std::string>().find("cnf"), std::string::npos);
  const std::string dir = temp_dir("nonlinear");
  write_run_record(dir, spec);
  std::ifstream in(dir + "/loop.json");
  EXPECT_EQ(json::parse(in)["linear"], false);
}

// loop.json and `servo loop`'s lines on a loop with two gain crossovers, against the hand-computed
// margins (the loop of tests/controller/loop_model_test.cpp: P = 1/z, K = -g (1 + beta z^-2), g =
// 0.8, beta = -0.5, T = 1e-4 s): |L| rises through 1 at theta_1 and falls through it at theta_2 =
// pi - theta_1, cos 2 theta_1 = (1/g^2 - 1 - beta^2) / (2 beta); the phase margin is arg(-L) at
// theta_2 (31.77 deg), the gain margin -20 log10(0.4 sqrt 3) = 3.19 dB at 5 pi / 6; no lower gain
// margin.
TEST(Loop, TwoGainCrossoversReachLoopJsonAndTheTextWithTheHandComputedMargins) {
  constexpr double T = 1e-4, g = 0.8, beta = -0.5, pi = std::numbers::pi;
  controller::LiftedPlant p;
  p.A = Eigen::MatrixXd::Zero(1, 1);
  p.B = Eigen::MatrixXd::Ones(1, 1);
  p.C = Eigen::RowVectorXd::Ones(1);
  p.sample_time_s = T;
  controller::LinearLawModel k;
  k.A = Eigen::MatrixXd::Zero(2, 2);
  k.A(1, 0) = 1.0;
  k.B = Eigen::VectorXd::Zero(2);
  k.B(0) = 1.0;
  k.C = Eigen::MatrixXd::Zero(1, 2);
  k.C(0, 1) = -g * beta;
  k.D = Eigen::VectorXd::Constant(1, -g);
  k.sample_time_s = T;
  ScenarioLoop loop;
  loop.scenario = "two_crossovers";
  loop.plant_model = "delay";
  loop.law = "two_tap";
  loop.linear = true;
  loop.validity = "everywhere";
  loop.analysis = controller::analyze_loop(p, k);
  const nlohmann::json j = loop_json(loop);
  const auto hand_loop = [&](double theta) {
    const std::complex<double> z1 = std::exp(std::complex<double>(0.0, -theta));
    return g * z1 * (1.0 + beta * z1 * z1);
  };
  const double theta2 = pi - std::acos((1.0 / (g * g) - 1.0 - beta * beta) / (2.0 * beta)) / 2.0;
  const double f2 = theta2 / (2.0 * pi * T), pm = std::arg(-hand_loop(theta2)) * 180.0 / pi;
  const double gm = -20.0 * std::log10(0.4 * std::sqrt(3.0)), f_gm = (5.0 / 12.0) / T;
  const nlohmann::json& m = j["margins"];
  EXPECT_EQ(m["gain_crossovers"], 2);
  EXPECT_NEAR(m["crossover_hz"].get<double>(), f2, 1e-3);
  EXPECT_NEAR(m["phase_margin_deg"].get<double>(), pm, 1e-3);
  EXPECT_NEAR(m["phase_margin_hz"].get<double>(), f2, 1e-3);
  EXPECT_NEAR(m["gain_margin_db"].get<double>(), gm, 1e-4);
  EXPECT_NEAR(m["gain_margin_hz"].get<double>(), f_gm, 1e-2);
  EXPECT_TRUE(m["lower_gain_margin_db"].is_null());
  EXPECT_TRUE(m["stable"].get<bool>());
  const std::string text = loop_text(j);
  char expected[200];
  std::snprintf(expected, sizeof expected, "%.6g deg at %.6g Hz",
                m["phase_margin_deg"].get<double>(), m["phase_margin_hz"].get<double>());
  EXPECT_NE(text.find(expected), std::string::npos) << text;
  EXPECT_NE(text.find("lower gain margin          none"), std::string::npos) << text;
  EXPECT_NEAR(std::stod(text.substr(text.find("phase margin") + 27)), pm, 1e-3) << text;
  // The curves loop.json plots, at every frequency of the grid, against the hand loop L = g z^-1 (1
  // + beta z^-2): |L|, the sensitivity |1 / (1 + L)| and the complementary sensitivity |L / (1 +
  // L)| in dB.
  const auto& curves = j["curves"];
  const auto& f_hz = curves["frequency_hz"];
  ASSERT_GT(f_hz.size(), 10u);
  for (size_t i = 0; i < f_hz.size(); ++i) {
    const std::complex<double> l = hand_loop(2.0 * pi * f_hz[i].get<double>() * T);
    SCOPED_TRACE("f = " + std::to_string(f_hz[i].get<double>()) + " Hz");
    EXPECT_NEAR(curves["open_loop_db"][i].get<double>(), 20.0 * std::log10(std::abs(l)), 1e-9);
    EXPECT_NEAR(curves["sensitivity_db"][i].get<double>(),
                20.0 * std::log10(std::abs(1.0 / (1.0 + l))), 1e-9);
    EXPECT_NEAR(curves["complementary_db"][i].get<double>(),
                20.0 * std::log10(std::abs(l / (1.0 + l))), 1e-9);
  }
}

}  // namespace
}  // namespace hddservo::scenario
