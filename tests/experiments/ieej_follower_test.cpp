// The IEEJ follower (experiments/ieej_follower_design.hpp, config/controllers/ieej_follower.yaml):
// - its margins on every Ver.1 case, recomputed here from the plant's continuous frequency response
//   P(jw) = Kp sum_i k_i / (s^2 + 2 zeta_i w_i s + w_i^2) e^{-s Td} (the benchmark's modal form),
//   sampled with the hold at Tu by the aliasing sum and lifted to Ts by its polyphase split, and
//   from the law file's own numbers, agree with `servo loop`'s (controller/loop_model.hpp) and are
//   no worse than the example's;
// - the design's grid response (P) equals the lifted law model's; the design is deterministic;
// - the batch and the nodes agree on the law; its nominal NRPE is below the example's.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <complex>
#include <numbers>

#include "controller/law.hpp"
#include "controller/loop_model.hpp"
#include "experiments/ieej_batch.hpp"
#include "experiments/ieej_follower_design.hpp"
#include "fast_vs_nodes.hpp"
#include "plant/ieej_model.hpp"
#include "plant/model.hpp"
#include "scenario/run.hpp"

namespace hddservo::experiments {
using namespace hddservo::scenario;
namespace {

using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;
const std::string kExample = std::string(HDD_SOURCE_DIR) + "/config/scenarios/ieej_follow.yaml";
const std::string kBest = std::string(HDD_SOURCE_DIR) + "/config/scenarios/ieej_follow_best.yaml";

Config plant_case(const Config& plant, int c) {
  YAML::Node n = YAML::Clone(plant.node());
  n["variation_case"] = c;
  return Config(n, plant.file(), plant.path());
}

// The sub-sample plant G(e^{j w Tu}) of the held input: (1/Tu) sum_m P(j w_m) (1 - e^{-j w_m Tu}) /
// (j w_m), w_m = w + 2 pi m / Tu. Terms fall as 1/m^3; |m| <= 400 leaves a relative error of a few
// 1e-6.
cd sampled_plant(const plant::IeejParams& p, double w, double tu) {
  const double kp = p.acceleration_constant();
  cd sum = 0.0;
  for (int m = -400; m <= 400; ++m) {
    const double wm = w + 2 * kPi * m / tu;
    const cd s(0.0, wm);
    cd pm = 0.0;
    for (const auto& mode : p.modes) {
      const double wi = 2 * kPi * mode.frequency_hz;
      pm += mode.gain / (s * s + 2 * mode.damping * wi * s + wi * wi);
    }
    sum += kp * pm * std::exp(-s * p.input_delay_s) * (1.0 - std::exp(-s * tu)) / s;
  }
  return sum / tu;
}

// A law file's sections and compensator, evaluated from its numbers.
struct LawNumbers {
  std::vector<double> num, den;
  struct Section {
    Eigen::MatrixXd a;
    Eigen::VectorXd b, c;
    double d;
  };
  std::vector<Section> sections;
};
LawNumbers law_numbers(const Config& law) {
  LawNumbers l;
  l.num = law.numbers("numerator"), l.den = law.numbers("denominator");
  const Config list = law.at("notches");
  for (size_t i = 0; i < list.size(); ++i) {
    const Config item = list.at(i);
    const YAML::Node n = YAML::Clone(item.node());
    LawNumbers::Section s;
    const size_t order = n["b"].size();
    s.a = Eigen::MatrixXd(order, order), s.b = Eigen::VectorXd(order), s.c = Eigen::VectorXd(order);
    for (size_t r = 0; r < order; ++r) {
      for (size_t q = 0; q < order; ++q) s.a(r, q) = n["a"][r][q].as<double>();
      s.b(r) = n["b"][r].as<double>(), s.c(r) = n["c"][r].as<double>();
    }
    s.d = n["d"].as<double>();
    l.sections.push_back(s);
  }
  return l;
}
cd poly(const std::vector<double>& c, cd z) {
  cd v = 0.0;
  for (double x : c) v = v * z + x;
  return v;
}

// The lifted plant P_0, P_1 at z = e^{jwT} from the polyphase split of G (y_k = y_{2k}: P_0 the
// even part, P_1 the odd part, u_{k,1} one sub-sample later).
std::array<cd, 2> lifted_plant(const plant::IeejParams& p, double f, double T) {
  const double tu = T / 2, w = 2 * kPi * f;
  const cd zu = std::polar(1.0, w * tu);
  const cd g_p = sampled_plant(p, w, tu),
           g_m = sampled_plant(p, w + kPi / tu, tu);  // G(z_u), G(-z_u)
  return {(g_p + g_m) / 2.0, (g_p - g_m) / (2.0 * zu)};
}

// L(e^{jwT}) = sum_i P_i C N_i with the polyphase split of the held chain H (1 + z_u^{-1}).
cd open_loop_independent(const std::array<cd, 2>& pl, const LawNumbers& law, double f, double T) {
  const cd zu = std::polar(1.0, kPi * f * T), z = zu * zu;
  auto chain = [&](cd x) {
    cd h = 1.0 + 1.0 / x;
    for (const auto& s : law.sections) {
      const Eigen::MatrixXcd m =
          x * Eigen::MatrixXcd::Identity(s.a.rows(), s.a.cols()) - s.a.cast<cd>();
      h *= (s.c.cast<cd>().transpose() * m.inverse() * s.b.cast<cd>())(0) + s.d;
    }
    return h;
  };
  const cd h_p = chain(zu), h_m = chain(-zu);
  const cd n0 = (h_p + h_m) / 2.0, n1 = zu * (h_p - h_m) / 2.0;
  const cd c = poly(law.num, z) / poly(law.den, z);
  return c * (pl[0] * n0 + pl[1] * n1);
}

struct Margins {
  double crossover_hz = 0, pm_deg = 1e9, gm_db = 1e9, peak_s_db = -1e9;
};
// Margins of two laws on one plant case, on a log grid 100 Hz .. Nyquist: gain crossovers by
// bisection, phase crossovers by linear interpolation, max |S| refined by golden-section search.
std::array<Margins, 2> margins_independent(const plant::IeejParams& p, const LawNumbers& law_a,
                                           const LawNumbers& law_b, double T) {
  std::array<Margins, 2> out;
  std::array<cd, 2> prev{};
  std::array<bool, 2> crossed{};
  std::array<double, 2> peak_hz{};
  double f_prev = 0;
  const int n = 2500;
  for (int k = 0; k < n; ++k) {
    const double f = 100.0 * std::pow(0.4999 / T / 100.0, k / (n - 1.0));
    const std::array<cd, 2> pl = lifted_plant(p, f, T);
    for (int which = 0; which < 2; ++which) {
      Margins& m = out[static_cast<size_t>(which)];
      const cd l = open_loop_independent(pl, which == 0 ? law_a : law_b, f, T);
      m.peak_s_db = std::max(m.peak_s_db, -20 * std::log10(std::abs(1.0 + l)));
      const cd lp = prev[static_cast<size_t>(which)];
      if (k > 0) {
        const double a0 = std::abs(lp), a1 = std::abs(l);
        if ((a0 - 1) * (a1 - 1) < 0) {
          // |L| = 1 between the grid points, found by bisection (a resonance turns L fast within a
          // cell).
          const LawNumbers& law = which == 0 ? law_a : law_b;
          auto gain = [&](double fx) {
            return std::abs(open_loop_independent(lifted_plant(p, fx, T), law, fx, T)) - 1.0;
          };
          double lo = f_prev, hi = f;
          const bool lo_above = gain(lo) > 0;
          for (int i = 0; i < 40; ++i) {
            const double mid = 0.5 * (lo + hi);
            if ((gain(mid) > 0) == lo_above)
              lo = mid;
            else
              hi = mid;
          }
          const double fx = 0.5 * (lo + hi);
          // The crossover nearest -1: least |arg(-L)|.
          const double v =
              std::arg(-open_loop_independent(lifted_plant(p, fx, T), law, fx, T)) * 180 / kPi;
          if (std::abs(v) < std::abs(m.pm_deg)) m.pm_deg = v;
          if (!crossed[static_cast<size_t>(which)] && a0 > 1)
            m.crossover_hz = fx, crossed[static_cast<size_t>(which)] = true;
        }
        const cd m0 = -lp, m1 = -l;
        if (m0.imag() * m1.imag() < 0) {
          const cd mc = m0 + m0.imag() / (m0.imag() - m1.imag()) * (m1 - m0);
          if (mc.real() > 0 && std::abs(mc) < 1)
            m.gm_db = std::min(m.gm_db, -20 * std::log10(std::abs(mc)));
        }
      }
      prev[static_cast<size_t>(which)] = l;
    }
    f_prev = f;
    for (int which = 0; which < 2; ++which)
      if (const double v =
              -20 * std::log10(std::abs(
                        1.0 + open_loop_independent(pl, which == 0 ? law_a : law_b, f, T)));
          v >= out[static_cast<size_t>(which)].peak_s_db)
        peak_hz[static_cast<size_t>(which)] = f;
  }
  // max |S| refined by golden-section search over the grid cell either side of the grid's largest
  // value (the lightly damped resonances make peaks narrower than the grid).
  const double ratio = std::pow(0.4999 / T / 100.0, 1.0 / (n - 1.0));
  for (int which = 0; which < 2; ++which) {
    const LawNumbers& law = which == 0 ? law_a : law_b;
    auto s_db = [&](double f) {
      return -20 *
             std::log10(std::abs(1.0 + open_loop_independent(lifted_plant(p, f, T), law, f, T)));
    };
    double a = peak_hz[static_cast<size_t>(which)] / ratio,
           b = std::min(peak_hz[static_cast<size_t>(which)] * ratio, 0.4999 / T);
    const double g = (std::sqrt(5.0) - 1) / 2;
    double c = b - g * (b - a), d = a + g * (b - a), fc = s_db(c), fd = s_db(d);
    for (int i = 0; i < 40; ++i) {
      if (fc > fd)
        b = d, d = c, fd = fc, c = b - g * (b - a), fc = s_db(c);
      else
        a = c, c = d, fc = fd, d = a + g * (b - a), fd = s_db(d);
    }
    out[static_cast<size_t>(which)].peak_s_db =
        std::max(out[static_cast<size_t>(which)].peak_s_db, s_db(0.5 * (a + b)));
  }
  return out;
}

controller::LoopMargins project_margins(const Config& plant, int c, const Config& law_config) {
  const auto model = plant::make_plant_model(plant_case(plant, c));
  const auto law = controller::make_law(law_config, controller::LawContext(model->design_model()));
  return controller::analyze_loop(controller::lift_plant(model->linear_model(), 2),
                                  *controller::linear_law_model(*law))
      .margins;
}

TEST(IeejFollower, MarginsOnEveryCaseRecomputedFromThePlantAreNoWorseThanTheExamples) {
  const ScenarioSpec ex = load_scenario(kExample), best = load_scenario(kBest);
  const LawNumbers ex_law = law_numbers(ex.controller_config),
                   new_law = law_numbers(best.controller_config);
  const double T = ex.sample_time_s;
  for (int c = 1; c <= 30; ++c) {
    const plant::IeejParams p = plant::load_ieej_v1(plant_case(ex.plant_config, c));
    const std::array<Margins, 2> ab = margins_independent(p, ex_law, new_law, T);
    const Margins &a = ab[0], &b = ab[1];
    // The project's loop analysis (state-space lifting, refined crossings) on the same case.
    const controller::LoopMargins pa = project_margins(ex.plant_config, c, ex.controller_config);
    const controller::LoopMargins pb =
        project_margins(best.plant_config, c, best.controller_config);
    EXPECT_NEAR(b.crossover_hz, pb.crossover_hz, 0.5) << "case " << c;
    EXPECT_NEAR(b.pm_deg, pb.phase_margin_deg, 0.05) << "case " << c;
    EXPECT_NEAR(b.gm_db, pb.gain_margin_db, 0.02) << "case " << c;
    EXPECT_NEAR(b.peak_s_db, pb.peak_sensitivity_db, 0.02) << "case " << c;
    // The example's resonance crossings of 0 dB (cases 13-18, 25-30: the loop crosses 0 dB several
    // times) come in pairs narrower than this grid, so its phase margin is cross-checked where it
    // crosses once; below, the designed law must beat the larger of both estimates.
    if (pa.gain_crossovers == 1) {
      EXPECT_NEAR(a.pm_deg, pa.phase_margin_deg, 0.05) << "case " << c;
    }
    EXPECT_NEAR(a.peak_s_db, pa.peak_sensitivity_db, 0.02) << "case " << c;
    EXPECT_TRUE(pb.stable) << "case " << c;
    EXPECT_GE(b.crossover_hz, a.crossover_hz) << "case " << c;
    EXPECT_GE(std::abs(b.pm_deg), std::max(std::abs(a.pm_deg), std::abs(pa.phase_margin_deg)))
        << "case " << c;
    EXPECT_GE(b.gm_db, a.gm_db) << "case " << c;
    EXPECT_LE(b.peak_s_db, a.peak_s_db) << "case " << c;
  }
}

TEST(IeejFollower, StableOnEveryVer2Case) {
  const ScenarioSpec v2 =
      load_scenario(std::string(HDD_SOURCE_DIR) + "/config/scenarios/ieej_v2_follow.yaml");
  const ScenarioSpec best = load_scenario(kBest);
  for (int c = 1; c <= 54; ++c)
    EXPECT_TRUE(project_margins(v2.plant_config, c, best.controller_config).stable) << "case " << c;
}

TEST(IeejFollower, GridResponseEqualsTheLiftedLawModel) {
  const ScenarioSpec ex = load_scenario(kExample);
  const NrroSpectra s = nrro_spectra(ex);
  FollowerParams p;
  p.gain = 1.3, p.zero_radius = 0.98, p.zero_hz = 120, p.pole = 0.2;
  p.biquads = {{950, 0.05, 900, 0.01}, {250, 0.7, 300, 0.4}};
  const std::vector<Response> k = follower_law_response(p, ex.controller_config, s);
  const Config law(follower_law_node(p, ex.controller_config, s.sample_time_s, s.substeps),
                   "<test>", "");
  const auto model = plant::make_plant_model(ex.plant_config);
  const auto built = controller::make_law(law, controller::LawContext(model->design_model()));
  const auto lin = controller::linear_law_model(*built);
  ASSERT_TRUE(lin.has_value());
  for (size_t j = 0; j < s.frequency_hz.size(); j += 97) {
    const cd z = std::polar(1.0, 2 * kPi * s.frequency_hz[j] * s.sample_time_s);
    const int n = static_cast<int>(lin->A.rows());
    const Eigen::VectorXcd x = (z * Eigen::MatrixXcd::Identity(n, n) - lin->A.cast<cd>())
                                   .partialPivLu()
                                   .solve(lin->B.cast<cd>());
    for (int i = 0; i < 2; ++i) {
      const cd ki = (lin->C.row(i).cast<cd>() * x)(0) + lin->D(i);
      EXPECT_LT(std::abs(ki - k[static_cast<size_t>(i)][j]), 1e-9 * std::abs(ki))
          << s.frequency_hz[j] << " Hz, i " << i;
    }
  }
}

// The design's spectra take the scenario's disturbances as its plant builds them: the force
// noise's sigma per sub-sample (force_noise_sigma_at: sample, the benchmark's sigma at Ts, is
// sigma sqrt(n_u) per sub-sample; substep is sigma itself), and every key checked by the plant's
// own parse: a misspelt name or key is refused at its line, not read past.
TEST(IeejFollower, SpectraTakeTheDisturbancesTheScenarioPlantBuilds) {
  ScenarioSpec ex = load_scenario(kExample);
  EXPECT_DOUBLE_EQ(nrro_spectra(ex).force_sigma_per_substep, 1.0e-4 * std::sqrt(2.0));
  auto with = [&](const std::string& yaml) {
    ex.disturbances = Config::parse("disturbances:\n" + yaml, "d.yaml").at("disturbances");
    return ex;
  };
  EXPECT_DOUBLE_EQ(
      nrro_spectra(with("  force_noise_sigma: 1.0e-4\n  force_noise_sigma_at: substep\n"))
          .force_sigma_per_substep,
      1.0e-4);
  auto error = [&](const std::string& yaml) {
    try {
      nrro_spectra(with(yaml));
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error("  force_noise_sigma: 1.0e-4\n  force_noise_sigma_at: per_sample\n"),
            "d.yaml:3: disturbances.force_noise_sigma_at: expected one of substep, sample, got "
            "\"per_sample\"");
  EXPECT_EQ(error("  flutter: { preset: ieej_v2 }\n"),
            "d.yaml:2: disturbances.flutter.preset: expected one of ieej_v1, got \"ieej_v2\"");
  EXPECT_EQ(
      error("  flutter: { preset: ieej_v1, noise_pds: 1.0e-5 }\n"),
      "d.yaml:2: disturbances.flutter.noise_pds: unknown key; expected one of: preset, modes, "
      "noise_psd, scale");
}

TEST(IeejFollower, TheDesignIsDeterministic) {
  const ScenarioSpec ex = load_scenario(kExample);
  FollowerDesignOptions o;
  o.evaluations = 150;
  const FollowerDesign a = design_ieej_follower(ex, o), b = design_ieej_follower(ex, o);
  const NrroSpectra s = nrro_spectra(ex);
  EXPECT_EQ(follower_law_yaml(a.params, ex.controller_config, s.sample_time_s, 2, ""),
            follower_law_yaml(b.params, ex.controller_config, s.sample_time_s, 2, ""));
  EXPECT_EQ(a.evaluations, b.evaluations);
}

TEST(IeejFollower, BatchAndNodesAgree) {
  for (int c : {1, 14, 27}) {
    const FastAndNodes both = fast_and_nodes(kBest, c, 0.1);
    ASSERT_EQ(both.fast.measured[0].size(), both.nodes.trace.measured.size());
    EXPECT_LT(both.max_abs_diff, 1e-12) << "case " << c;
  }
}

TEST(IeejFollower, NominalNrpeBelowTheExamples) {
  auto nominal = [](const std::string& path) {
    const ScenarioSpec spec = load_scenario(path);
    const IeejBatch b(spec, {1});
    return b.run(b.record()).metrics[0].nrpe_3sigma_pct_tp;
  };
  const double ex = nominal(kExample), best = nominal(kBest);
  std::printf("nominal NRPE 3 sigma: example %.3f, ieej_follower %.3f %% TP\n", ex, best);
  EXPECT_LT(best, ex);
}

// The run-out compensation's identified harmonics (controller/harmonic_identification.hpp): after
// the scenario's 1001 revolutions, each case's estimate PS_hat_n of its own process sensitivity
// must give a converging learning, rho_n = |1 - g PS_n / PS_hat_n| < 1 at every identified harmonic
// (g the law file's identified_gain), PS_n = (P_0 + P_1) / (1 + L) computed here from the case's
// continuous-time plant (a current added to both sub-samples) and the law's numbers. With the
// nominal in place of the estimate rho_n > 1 on some case (that is why the harmonics are
// identified).
TEST(IeejFollower, IdentifiedProcessSensitivityGivesAConvergingLearningOnEveryCase) {
  const ScenarioSpec best = load_scenario(kBest);
  const Config rro = best.controller_config.at("runout_compensation");
  const LawNumbers law = law_numbers(best.controller_config);
  const double T = best.sample_time_s;
  const int N = static_cast<int>(rro.at("sectors").as_number());
  const double g = rro.at("identified_gain").as_number();
  std::vector<int> all;
  for (int c = 1; c <= 30; ++c) all.push_back(c);
  const IeejBatch batch(best, all);
  const BatchResult r = batch.run(batch.record());
  ASSERT_EQ(r.identified_ps.size(), 30u);
  // The identified harmonics: those of identified_bands_hz, 1 <= n < N / 2.
  std::vector<int> harmonics;
  const Config bands = rro.at("identified_bands_hz");
  for (int n = 1; 2 * n < N; ++n) {
    const double f = n / (N * T);
    for (size_t b = 0; b < bands.size(); ++b)
      if (f >= bands.at(b).at(0).as_number() && f <= bands.at(b).at(1).as_number()) {
        harmonics.push_back(n);
        break;
      }
  }
  ASSERT_EQ(r.identified_ps[0].size(), harmonics.size());
  const plant::IeejParams nominal_plant = plant::load_ieej_v1(best.plant_config);
  double worst = 0.0, worst_nominal = 0.0;
  int worst_case = 0, worst_n = 0;
  for (int c = 1; c <= 30; ++c) {
    const plant::IeejParams p = plant::load_ieej_v1(plant_case(best.plant_config, c));
    for (size_t h = 0; h < harmonics.size(); ++h) {
      const double f = harmonics[h] / (N * T);
      const std::array<cd, 2> pl = lifted_plant(p, f, T), pn = lifted_plant(nominal_plant, f, T);
      const cd ps = (pl[0] + pl[1]) / (1.0 + open_loop_independent(pl, law, f, T));
      const cd ps_nominal = (pn[0] + pn[1]) / (1.0 + open_loop_independent(pn, law, f, T));
      const double rho = std::abs(1.0 - g * ps / r.identified_ps[static_cast<size_t>(c - 1)][h]);
      if (rho > worst) worst = rho, worst_case = c, worst_n = harmonics[h];
      worst_nominal = std::max(worst_nominal, std::abs(1.0 - g * ps / ps_nominal));
    }
  }
  std::printf(
      "identified PS on the 30 cases: worst rho = |1 - g PS / PS_hat| %.6f (case %d, harmonic %d); "
      "with the nominal: worst |1 - g PS / PS_nom| %.6f\n",
      worst, worst_case, worst_n, worst_nominal);
  EXPECT_LT(worst, 1.0);
  EXPECT_GT(worst_nominal, 1.0);
}

}  // namespace
}  // namespace hddservo::experiments
