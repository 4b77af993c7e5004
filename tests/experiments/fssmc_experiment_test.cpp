// `servo reproduce fssmc` checked against an independent model of the loop and the paper.
//
// The independent model (LoopModel below) never runs the loop: the plant is its linear sub-sample
// model lifted to the PES rate, the law is probed open loop with a small impulse of the measured
// position, and the sensitivity S from an output disturbance (or sensor noise) to the PES is
// 1 / (1 - P C) at each frequency. From |S| and the spectra of the disturbances the PES 3-sigma a
// run should show is predicted without running it; the experiment's runs (run_follow, the lockstep
// loop) must agree with it, and its reductions must reach the paper's.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <filesystem>
#include <sstream>

#include "controller/law.hpp"
#include "experiments/fssmc_experiment.hpp"
#include "monitor/spectrum.hpp"
#include "plant/model.hpp"
#include "scenario/scenario.hpp"

namespace hddservo::experiments {
using namespace hddservo::scenario;
namespace {

using cd = std::complex<double>;
const std::string kRoot = HDD_SOURCE_DIR;
constexpr double kPi = 3.14159265358979323846;

Config fssmc_at(double hz, double b = std::nan(""), double phase_deg = std::nan("")) {
  const Config base = Config::load_file(kRoot + "/config/controllers/fssmc.yaml");
  YAML::Node n = YAML::Clone(base.node());
  YAML::Node list(YAML::NodeType::Sequence);
  list.push_back(hz);
  n["peak_filter"]["peaks_hz"] = list;
  if (!std::isnan(b)) n["peak_filter"]["b"] = b;
  if (!std::isnan(phase_deg)) n["peak_filter"]["phase_deg"] = phase_deg;
  return Config(n, base.file(), base.path());
}

// The loop in the frequency domain at the PES rate 1/T, with n_u control sub-samples per sample.
// Plant (PlantModel::linear_model, one sub-sample T/n_u: x <- A x + B u_i, y = C x): over a sample
//   x(k+1) = A^n x(k) + sum_i A^(n-1-i) B u_i(k),  so  P_i(z) = C (z I - A^n)^-1 A^(n-1-i) B,
// y(k) read before u(k) is applied (the plant node steps with u(k-1), then publishes y(k)).
// Law: u_i(k) = sum_m h_i(m) y_meas(k - m), h from an impulse of eps track on the measured position
// (the law linear: eps keeps sat(s / phi) of eq. (8) far inside its boundary layer), C_i(z) = sum
// h_i(m) z^-m. Loop: y_meas = y + d, y = P u, u = C y_meas  =>  y_meas = d / (1 - sum_i P_i C_i) =
// S d.
class LoopModel {
 public:
  LoopModel(const Config& plant_config, const Config& law_config) {
    auto model = plant::make_plant_model(plant_config);
    info_ = model->info();
    const DiscreteStateSpace sub = model->linear_model();
    const int n = info_.control_substeps, order = sub.order();
    Eigen::MatrixXd An = Eigen::MatrixXd::Identity(order, order);
    b_.assign(static_cast<size_t>(n), Eigen::VectorXd());
    for (int i = n - 1; i >= 0; --i) {  // b_i = A^(n-1-i) B
      b_[static_cast<size_t>(i)] = An * Eigen::VectorXd(sub.B);
      An = Eigen::MatrixXd(sub.A) * An;
    }
    An_ = An;
    c_ = Eigen::RowVectorXd(sub.C);
    auto law = controller::make_law(law_config, controller::LawContext(model->design_model()));
    law->reset(0.0);
    h_.assign(static_cast<size_t>(n), std::vector<double>(kImpulseSamples, 0.0));
    for (int k = 0; k < kImpulseSamples; ++k) {
      controller::ControlInput in;
      in.seq = k;
      in.measured = k == 0 ? kEps : 0.0;
      ControlOutput out;
      EXPECT_EQ(law->update(in, out), controller::UpdateStatus::ok);
      EXPECT_EQ(out.n_u, n);
      for (int i = 0; i < n; ++i)
        h_[static_cast<size_t>(i)][static_cast<size_t>(k)] = out.u[i] / kEps;
    }
  }

  double sample_time_s() const { return info_.sample_time_s; }
  int substeps() const { return info_.control_substeps; }

  // Largest |h_i(m)| over the last 10 % of the probe relative to the largest over all of it: the
  // impulse response must have died out for C(z) from it to be the law's transfer function.
  double impulse_tail_ratio() const {
    double all = 0.0, tail = 0.0;
    for (const auto& h : h_)
      for (int m = 0; m < kImpulseSamples; ++m) {
        all = std::max(all, std::abs(h[static_cast<size_t>(m)]));
        if (m >= kImpulseSamples * 9 / 10)
          tail = std::max(tail, std::abs(h[static_cast<size_t>(m)]));
      }
    return tail / all;
  }

  cd plant(int i, cd z) const {
    const Eigen::MatrixXcd M =
        z * Eigen::MatrixXcd::Identity(An_.rows(), An_.cols()) - An_.cast<cd>();
    const Eigen::VectorXcd x = M.partialPivLu().solve(b_[static_cast<size_t>(i)].cast<cd>());
    return (c_.cast<cd>() * x)(0);
  }
  cd law(int i, cd z) const {
    cd sum = 0.0, zm = 1.0;
    const cd zinv = 1.0 / z;
    for (int m = 0; m < kImpulseSamples; ++m, zm *= zinv)
      sum += h_[static_cast<size_t>(i)][static_cast<size_t>(m)] * zm;
    return sum;
  }
  cd sensitivity(double f_hz) const {
    const cd z = std::polar(1.0, 2.0 * kPi * f_hz * sample_time_s());
    cd loop = 0.0;
    for (int i = 0; i < substeps(); ++i) loop += plant(i, z) * law(i, z);
    return 1.0 / (1.0 - loop);
  }
  // |S P_i| summed in power over the sub-samples: a white force disturbance drawn per sub-sample
  // reaches the PES through each P_i and then S.
  double force_gain_squared(double f_hz) const {
    const cd z = std::polar(1.0, 2.0 * kPi * f_hz * sample_time_s());
    const double s = std::norm(sensitivity(f_hz));
    double sum = 0.0;
    for (int i = 0; i < substeps(); ++i) sum += s * std::norm(plant(i, z));
    return sum;
  }

  // Predicted PES 3-sigma [track] of a run whose output disturbance over the measured samples was
  // `vibration`, with white sensor noise sigma_n [track] and white force noise sigma_f [A] per
  // sub-sample: 3 sqrt(sum over the Welch bins of
  //   (|S|^2 (ASD_vib^2 + 2 T sigma_n^2) + sum_i |S P_i|^2 2 T sigma_f^2) df),
  // 2 T sigma^2 being the one-sided PSD of white noise of variance sigma^2 sampled at 1/T.
  double predicted_3sigma(const std::vector<double>& vibration, double sigma_n,
                          double sigma_f) const {
    const double T = sample_time_s();
    const monitor::Spectrum v = monitor::welch_spectrum(vibration, T, 1024);
    double var = 0.0;
    for (size_t k = 0; k < v.frequency_hz.size(); ++k) {
      const double f = v.frequency_hz[k];
      if (f <= 0.0) continue;  // S(0) = 0: the loop's double integrator
      const double psd = std::norm(sensitivity(f)) *
                             (v.amplitude[k] * v.amplitude[k] + 2.0 * T * sigma_n * sigma_n) +
                         force_gain_squared(f) * 2.0 * T * sigma_f * sigma_f;
      var += psd * v.resolution_hz;
    }
    return 3.0 * std::sqrt(var);
  }

  // max |S(f)| over f in [lo, hi] on a grid of step df [Hz]; {gain, frequency}.
  std::pair<double, double> max_sensitivity(double lo, double hi, double df) const {
    std::pair<double, double> best{0.0, 0.0};
    for (double f = lo; f <= hi; f += df)
      if (const double g = std::abs(sensitivity(f)); g > best.first) best = {g, f};
    return best;
  }

 private:
  static constexpr int kImpulseSamples = 4096;  // 0.16 s at 26.4 kHz
  static constexpr double kEps = 1e-6;          // [track]
  PlantInfo info_;
  Eigen::MatrixXd An_;
  std::vector<Eigen::VectorXd> b_;
  Eigen::RowVectorXd c_;
  std::vector<std::vector<double>> h_;
};

double db(double g) { return 20.0 * std::log10(g); }

const Config& ieej_plant() {
  static const Config p = Config::load_file(kRoot + "/config/plants/ieej_v1.yaml");
  return p;
}
const Config& smc_law() {
  static const Config c = Config::load_file(kRoot + "/config/controllers/smc.yaml");
  return c;
}

// The paper's total-PES reductions of FSSMC against SMC per audio-vibration set (Zheng, Chen &
// Tomizuka, Sec. 5: "about 20 %", "26 %", "13 %" for sets 1, 2, 3) [%].
constexpr double kPaperReductionPct[3] = {20.0, 26.0, 13.0};

TEST(FssmcExperiment, LoopModelMatchesTheLockstepRunAndFssmcReachesThePapersReductions) {
  // Tolerance on the predicted 3-sigma: 5 % (measured 0.7 to 3.1 %). The prediction uses the run's
  // own vibration samples, so what is left is the estimate of the noise terms over 0.25 s (~6600
  // samples: ~2 %), the Welch bins' leakage and the boundary layer (sat(s/phi) may leave its
  // linear region on a few samples). A loop 5 % off the independent model is a different loop.
  const FollowOptions base;
  for (int v : {1, 2, 3}) {
    FollowOptions o;
    o.vibration = v;
    o.duration_s = 0.3;
    const double f0 = vibration_main_peak_hz(v);
    const Config fssmc = fssmc_at(f0);
    const LoopModel smc_model(ieej_plant(), smc_law()), fssmc_model(ieej_plant(), fssmc);
    ASSERT_LT(smc_model.impulse_tail_ratio(), 1e-6);
    ASSERT_LT(fssmc_model.impulse_tail_ratio(), 1e-6);
    const FollowResult a = run_follow(ieej_plant(), smc_law(), o);
    const FollowResult b = run_follow(ieej_plant(), fssmc, o);
    ASSERT_TRUE(a.finite && b.finite) << "vibration " << v;
    const double pa =
        smc_model.predicted_3sigma(a.vibration, base.sensor_noise_sigma, base.force_noise_sigma);
    const double pb =
        fssmc_model.predicted_3sigma(b.vibration, base.sensor_noise_sigma, base.force_noise_sigma);
    EXPECT_NEAR(a.total_3sigma / pa, 1.0, 0.05)
        << "SMC, vibration " << v << ": run " << a.total_3sigma;
    EXPECT_NEAR(b.total_3sigma / pb, 1.0, 0.05)
        << "FSSMC, vibration " << v << ": run " << b.total_3sigma;
    // The peak filter at f0 lowers |S(f0)|, so the PES amplitude at the main peak, by the paper's
    // "about 50 %": asserted at least 40 % (the model gives 84, 80 and 47 %; above the ~1 kHz
    // crossover the surface roots (32) limit the peak's gain).
    EXPECT_LT(std::abs(fssmc_model.sensitivity(f0)), 0.6 * std::abs(smc_model.sensitivity(f0)))
        << "vibration " << v;
    // The paper's reduction, reached by the run and predicted by the model (2 points for the 0.3 s
    // estimate; measured 70, 48, 39 %), and the two agree within 3 points.
    const double run_reduction = 100.0 * (1.0 - b.total_3sigma / a.total_3sigma);
    const double model_reduction = 100.0 * (1.0 - pb / pa);
    EXPECT_GE(run_reduction, kPaperReductionPct[v - 1] - 2.0) << "vibration " << v;
    EXPECT_GE(model_reduction, kPaperReductionPct[v - 1] - 2.0) << "vibration " << v;
    EXPECT_NEAR(run_reduction, model_reduction, 3.0) << "vibration " << v;
  }
}

TEST(FssmcExperiment, MeasuredPeakSensitivityIsTheLoopModelsMaxOfS) {
  // measure_peak_sensitivity (white sensor noise through the loop, Welch, 1024-sample segments)
  // against max |S| of the loop model on the Welch bins' grid (25.8 Hz) over 100 Hz .. 10 kHz.
  // Tolerance 1 dB (measured 0.23 and 0.39 dB): the Welch estimate over 2 s averages ~100 segments
  // (~0.4 dB standard deviation per bin). A noise level off by sqrt(2) (a missing factor 2 of the
  // one-sided PSD) is 3 dB.
  for (double phase : {0.0, 120.0}) {
    const Config law = fssmc_at(1200.0, 0.2, phase);
    const LoopModel m(ieej_plant(), law);
    const double df = 1.0 / (1024 * m.sample_time_s());
    const auto [g, f] = m.max_sensitivity(std::ceil(100.0 / df) * df, 10000.0, df);
    const PeakSensitivity measured = measure_peak_sensitivity(ieej_plant(), law);
    EXPECT_NEAR(measured.db(), db(g), 1.0) << "phase " << phase << ": model max at " << f << " Hz";
    // And where: within 150 Hz of the model's peak (the |S| hump is several hundred Hz wide).
    EXPECT_NEAR(measured.frequency_hz, f, 150.0) << "phase " << phase;
  }
}

TEST(FssmcExperiment, PapersPeakFormRaisesTheSensitivityAboveCrossoverAndThePhaseRotationFixesIt) {
  // Independent of the runs: with the loop model, eq. (20) as printed (phase 0, b = 0.2) at 1200 Hz
  // raises max |S| by more than 2 dB over SMC's (the waterbed: the peak filter's phase lag near
  // crossover), the configured 120 deg rotation keeps it below SMC's. At 2500 Hz (above the ~1 kHz
  // crossover, vibration set 3) the paper's form makes |S(2500 Hz)| no better than SMC's while the
  // rotated peak lowers it (model: SMC 9.5 dB, paper's form 15.6 dB, rotated 8.3 dB; at 2500 Hz
  // |S| = 1.45, 1.91, 1.31).
  const LoopModel smc(ieej_plant(), smc_law());
  const double smc_max = smc.max_sensitivity(100.0, 10000.0, 10.0).first;
  const LoopModel paper(ieej_plant(), fssmc_at(1200.0, 0.2, 0.0)),
      rotated(ieej_plant(), fssmc_at(1200.0, 0.2, 120.0));
  EXPECT_GT(db(paper.max_sensitivity(100.0, 10000.0, 10.0).first), db(smc_max) + 2.0);
  EXPECT_LT(rotated.max_sensitivity(100.0, 10000.0, 10.0).first, smc_max);
  const LoopModel paper3(ieej_plant(), fssmc_at(2500.0, 0.2, 0.0)),
      rotated3(ieej_plant(), fssmc_at(2500.0, 0.2, 120.0));
  EXPECT_GT(std::abs(paper3.sensitivity(2500.0)), 1.2 * std::abs(smc.sensitivity(2500.0)));
  EXPECT_LT(std::abs(rotated3.sensitivity(2500.0)), 0.95 * std::abs(smc.sensitivity(2500.0)));
}

TEST(FssmcExperiment, WritesTheReproductionJsonAndFigures) {
  // The whole experiment through the same code as `servo reproduce fssmc`, shortened (runs of 0.3
  // s, a 2 x 2 design scan that holds the configured design, 2 plant variations): the JSON's shape,
  // its numbers against the loop model and the paper, the scan's rule on its own rows.
  const std::string out = (std::filesystem::temp_directory_path() / "hddservo_fssmc_test").string();
  const Config fssmc = Config::load_file(kRoot + "/config/controllers/fssmc.yaml");
  const double b_cfg = fssmc.at("peak_filter").number("b"),
               phase_cfg = fssmc.at("peak_filter").number("phase_deg");
  FssmcExperimentOptions opt;
  opt.comparison_s = 0.3;
  opt.three_peak_s = 0.1;
  opt.tuning_s = 0.3;
  opt.sensitivity_s = 0.5;
  opt.scan_b = {0.2, b_cfg};
  opt.scan_phase_deg = {0.0, phase_cfg};
  opt.adaptive_s = 0.3;
  opt.adaptive_drop_s = 0.1;
  opt.variation_cases = 2;
  opt.variation_s = 0.1;
  std::ostringstream log;
  const nlohmann::json j = run_fssmc_experiment(kRoot, out, log, opt);
  ASSERT_TRUE(std::filesystem::exists(out + "/reproduce_fssmc.json"));
  ASSERT_EQ(j["rows"].size(), 3u);
  for (int v = 1; v <= 3; ++v) {
    const auto& r = j["rows"][v - 1];
    EXPECT_EQ(r["vibration"], v);
    const double smc3 = r["smc_3sigma_track"].get<double>(),
                 fssmc3 = r["fssmc_3sigma_track"].get<double>();
    EXPECT_NEAR(r["reduction_pct"].get<double>(), 100.0 * (1.0 - fssmc3 / smc3), 1e-9);
    EXPECT_GE(r["reduction_pct"].get<double>(), kPaperReductionPct[v - 1] - 2.0)
        << "vibration " << v;
    // The peak picked from the SMC PES spectrum is the preset's main peak (within two 6.4 Hz bins).
    const double f0 = vibration_main_peak_hz(v);
    const double picked = j["paper"][v - 1]["fssmc_peak_hz_from_smc_pes"].get<double>();
    EXPECT_NEAR(picked, f0, 13.0);
    // The PES amplitude reduction at the main peak is the loop model's 1 - |S_fssmc(f0)| /
    // |S_smc(f0)| (the vibration is narrow-band at f0, so the PES peak there is |S(f0)| times the
    // vibration's), within 3 points (measured 0.03, 0.2 and 1.6).
    const LoopModel smc_model(ieej_plant(), smc_law()), fssmc_model(ieej_plant(), fssmc_at(picked));
    const double predicted =
        100.0 * (1.0 - std::abs(fssmc_model.sensitivity(f0)) / std::abs(smc_model.sensitivity(f0)));
    EXPECT_NEAR(r["peak_reduction_pct"].get<double>(), predicted, 3.0) << "vibration " << v;
  }
  for (int f = 6; f <= 8; ++f)
    EXPECT_TRUE(std::filesystem::exists(out + "/fig" + std::to_string(f) + "_pes_spectrum_vib" +
                                        std::to_string(f - 5) + ".svg"));
  EXPECT_TRUE(std::filesystem::exists(out + "/fig9_sensitivity_vib3.svg"));
  // The scan's rule on its own rows: the pick is the admissible row (max|S| <= SMC's, surface roots
  // <= 0.98) of largest worst-set reduction.
  const auto& scan = j["design_scan"];
  ASSERT_EQ(scan["rows"].size(), 4u);
  double best = -1e300, best_b = 0.0, best_phase = 0.0;
  for (const auto& row : scan["rows"]) {
    if (row["peak_sensitivity_db"].is_null() ||
        row["peak_sensitivity_db"].get<double>() > scan["smc_peak_sensitivity_db"].get<double>() ||
        row["surface_worst_root_abs"].get<double>() > 0.98)
      continue;
    double worst = 1e300;
    for (const auto& x : row["reduction_pct"])
      worst = std::min(worst, x.is_number() ? x.get<double>() : -1e300);
    if (worst > best) {
      best = worst;
      best_b = row["b"].get<double>();
      best_phase = row["phase_deg"].get<double>();
    }
  }
  EXPECT_EQ(scan["pick"]["b"].get<double>(), best_b);
  EXPECT_EQ(scan["pick"]["phase_deg"].get<double>(), best_phase);
  // The paper's three-peak filter is refused at configure time by the surface check.
  EXPECT_NE(j["paper_filter"]["a0.03_b3_check"].get<std::string>().find("unstable sliding surface"),
            std::string::npos);
  EXPECT_EQ(j["variations"]["rows"].size(), 2u);
  EXPECT_EQ(j["adaptive"].size(), 3u);
}

TEST(FssmcExperiment, FollowScenarioLoadsAndBuilds) {
  const ScenarioSpec spec = load_scenario(kRoot + "/config/scenarios/fssmc_follow.yaml");
  const ScenarioParts parts = build_parts(spec);
  EXPECT_EQ(parts.law->name(), "fssmc");
  EXPECT_EQ(parts.plant->info().control_substeps, 2);
}

}  // namespace
}  // namespace hddservo::experiments
