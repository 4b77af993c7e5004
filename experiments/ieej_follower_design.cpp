#include "experiments/ieej_follower_design.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "controller/ieej_baseline.hpp"
#include "controller/law.hpp"
#include "controller/notch.hpp"
#include "plant/disturbance_sources.hpp"
#include "plant/ieej_model.hpp"
#include "plant/model.hpp"

namespace hddservo::experiments {
namespace {

using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;

Config with_case(const Config& plant_config, int c) {
  YAML::Node node = YAML::Clone(plant_config.node());
  node["variation_case"] = c;
  return Config(node, plant_config.file(), plant_config.path());
}

// C (zI - A)^{-1} B + D of a section (any order; the example's are 2).
cd section_response(const DiscreteStateSpace& s, cd z) {
  const int n = s.order();
  const Eigen::MatrixXcd M = z * Eigen::MatrixXcd::Identity(n, n) - Eigen::MatrixXd(s.A).cast<cd>();
  const Eigen::VectorXcd x = M.partialPivLu().solve(Eigen::VectorXd(s.B).cast<cd>());
  return (Eigen::RowVectorXd(s.C).cast<cd>() * x)(0) + s.D;
}

TransferFunction biquad_tf(const Biquad& b, double tu) {
  const double wn = 2 * kPi * b.wn_hz, wd = 2 * kPi * b.wd_hz;
  return tustin({{1.0, 2 * b.zn * wn, wn * wn}, {1.0, 2 * b.zd * wd, wd * wd}}, tu, wd);
}

TransferFunction compensator_tf(const FollowerParams& p, double c0, double T) {
  const double th = 2 * kPi * p.zero_hz * T, r = p.zero_radius;
  return {{p.gain * c0, -p.gain * c0 * 2 * r * std::cos(th), p.gain * c0 * r * r},
          {1.0, -(1.0 + p.pole), p.pole}};
}

// The example's compensator gain c0 = b_0 / a_0 and its numerator's zeros as (r, theta).
struct ExampleCompensator {
  double c0 = 0.0, r = 0.0, zero_hz = 0.0, pole = 0.0;
};
ExampleCompensator example_compensator(const Config& law, double T) {
  const std::vector<double> num = law.numbers("numerator"), den = law.numbers("denominator");
  if (num.size() != 3 || den.size() != 3 || den[0] == 0.0 || num[0] == 0.0)
    law.fail(
        "numerator",
        "the follower design starts from a compensator b(z)/a(z) with three coefficients each");
  // a(z) = a0 (z - 1)(z - p): a1 / a0 = -(1 + p), a2 / a0 = p.
  const double p = den[2] / den[0];
  if (std::abs(den[1] / den[0] + 1.0 + p) > 1e-12)
    law.fail("denominator", "expected (z - 1)(z - p): an integrator and one real pole");
  const double b1 = num[1] / num[0], b2 = num[2] / num[0];
  if (b1 * b1 >= 4 * b2) law.fail("numerator", "expected a complex zero pair");
  ExampleCompensator e;
  e.c0 = num[0] / den[0];
  e.r = std::sqrt(b2);
  e.zero_hz = std::acos(-b1 / (2 * e.r)) / (2 * kPi * T);
  e.pole = p;
  return e;
}

std::vector<DiscreteStateSpace> example_sections(const Config& law, double T, int n_u) {
  const controller::NotchChain chain(controller::load_notch_list(law, T, n_u), T / n_u);
  return chain.section_models();
}

double lerp(double a, double b, double t) { return a + (b - a) * t; }

// Nelder-Mead minimisation (reflection 1, expansion 2, contraction 1/2, shrink 1/2), deterministic.
template <typename F>
std::vector<double> nelder_mead(F&& f, std::vector<double> x0, const std::vector<double>& step,
                                int budget, int& used, double& best) {
  const size_t n = x0.size();
  std::vector<std::vector<double>> pts(n + 1, x0);
  std::vector<double> val(n + 1);
  for (size_t i = 0; i < n; ++i) pts[i + 1][i] += step[i];
  for (size_t i = 0; i <= n; ++i) val[i] = f(pts[i]), ++used;
  int local = static_cast<int>(n) + 1;
  while (local < budget) {
    std::vector<size_t> idx(n + 1);
    for (size_t i = 0; i <= n; ++i) idx[i] = i;
    std::stable_sort(idx.begin(), idx.end(), [&](size_t a, size_t b) { return val[a] < val[b]; });
    const size_t lo = idx[0], hi = idx[n], nh = idx[n - 1];
    if (std::abs(val[hi] - val[lo]) < 1e-10 * (1 + std::abs(val[lo]))) break;
    std::vector<double> cen(n, 0.0);
    for (size_t i = 0; i <= n; ++i)
      if (i != hi)
        for (size_t d = 0; d < n; ++d) cen[d] += pts[i][d] / static_cast<double>(n);
    auto along = [&](double t) {
      std::vector<double> x(n);
      for (size_t d = 0; d < n; ++d) x[d] = cen[d] + t * (pts[hi][d] - cen[d]);
      return x;
    };
    const std::vector<double> xr = along(-1.0);
    const double fr = f(xr);
    ++local;
    if (fr < val[lo]) {
      const std::vector<double> xe = along(-2.0);
      const double fe = f(xe);
      ++local;
      if (fe < fr)
        pts[hi] = xe, val[hi] = fe;
      else
        pts[hi] = xr, val[hi] = fr;
    } else if (fr < val[nh]) {
      pts[hi] = xr, val[hi] = fr;
    } else {
      const std::vector<double> xc = fr < val[hi] ? along(-0.5) : along(0.5);
      const double fc = f(xc);
      ++local;
      if (fc < std::min(fr, val[hi])) {
        pts[hi] = xc, val[hi] = fc;
      } else {
        for (size_t i = 0; i <= n; ++i) {
          if (i == lo) continue;
          for (size_t d = 0; d < n; ++d) pts[i][d] = pts[lo][d] + 0.5 * (pts[i][d] - pts[lo][d]);
          val[i] = f(pts[i]);
          ++local;
        }
      }
    }
  }
  used += local - static_cast<int>(n) - 1;
  size_t b = 0;
  for (size_t i = 1; i <= n; ++i)
    if (val[i] < val[b]) b = i;
  best = val[b];
  return pts[b];
}

std::string num17(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

}  // namespace

NrroSpectra nrro_spectra(const scenario::ScenarioSpec& spec) {
  NrroSpectra s;
  const auto model = plant::make_plant_model(spec.plant_config);
  s.sample_time_s = model->info().sample_time_s;
  s.substeps = model->info().control_substeps;
  const double T = s.sample_time_s, fn = 0.5 / T;
  double sensor_sigma = 0.0;
  std::vector<plant::ResonantMode> modes;
  if (spec.disturbances) {
    const Config& d = *spec.disturbances;
    for (const std::string& key : d.keys())
      if (key != "sensor_noise_sigma" && key != "force_noise_sigma" &&
          key != "force_noise_sigma_at" && key != "flutter" && key != "rro")
        throw std::invalid_argument(
            spec.file + ": disturbances." + key +
            ": the follower design knows sensor noise, force noise, flutter and the rro only");
    // The sources as the scenario's plant builds them (scenario::build_plant), every key checked
    // and typed there: the sensor noise's sigma per sample, the force noise's per sub-sample (a
    // sigma "at sample" already scaled by sqrt(n_u)) and the flutter's modes with their rms.
    const plant::DisturbanceSet set =
        plant::make_disturbances(spec.disturbances, model->info(), spec.seed);
    for (const auto& source : set.sensor)
      if (const auto* w = dynamic_cast<const plant::WhiteNoise*>(source.get()))
        sensor_sigma = w->sigma();
    for (const auto& source : set.input)
      if (const auto* w = dynamic_cast<const plant::WhiteNoise*>(source.get()))
        s.force_sigma_per_substep = w->sigma();
    for (const auto& source : set.output)  // the flutter; the rro is a RepeatingTable
      if (const auto* r = dynamic_cast<const plant::ResonantNoise*>(source.get()))
        modes = r->modes();
  }
  // Grid: log-spaced 1 Hz .. f_N, uniform, and dense about each flutter mode (+-12 half-power
  // half-widths).
  std::vector<double> f;
  const int n_log = 2400, n_lin = 2000, n_mode = 161;
  for (int i = 0; i < n_log; ++i)
    f.push_back(std::exp(lerp(std::log(1.0), std::log(fn * 0.9999), i / (n_log - 1.0))));
  for (int i = 1; i < n_lin; ++i) f.push_back(fn * i / n_lin);
  for (const auto& m : modes)
    for (int i = 0; i < n_mode; ++i)
      f.push_back(m.frequency_hz * (1.0 + 12.0 * m.zeta * (2.0 * i / (n_mode - 1.0) - 1.0)));
  std::sort(f.begin(), f.end());
  f.erase(std::unique(f.begin(), f.end(),
                      [](double a, double b) { return std::abs(a - b) < 1e-9 * b; }),
          f.end());
  f.erase(std::remove_if(f.begin(), f.end(), [&](double v) { return v <= 0.0 || v >= fn; }),
          f.end());
  s.frequency_hz = f;
  const size_t n = f.size();
  s.weight.assign(n, 0.0);
  for (size_t k = 0; k + 1 < n; ++k) {
    const double h = f[k + 1] - f[k];
    s.weight[k] += 2 * T * h / 2, s.weight[k + 1] += 2 * T * h / 2;
  }
  s.output_psd.assign(n, sensor_sigma * sensor_sigma);
  for (const auto& m : modes) {
    // plant/disturbance_sources.hpp: x = [q, q'/w], A = [[0, w], [-w, -2 zeta w]], A_d = e^{AT},
    // cov e = sigma^2 (I - A_d A_d^T).
    const double w = 2 * kPi * m.frequency_hz;
    ContinuousStateSpace c;
    c.A = Eigen::MatrixXd(2, 2);
    c.A << 0, w, -w, -2 * m.zeta * w;
    c.B = Eigen::VectorXd::Zero(2);
    c.C = Eigen::RowVectorXd::Zero(2);
    const Eigen::MatrixXd Ad = Eigen::MatrixXd(zoh(c, T).A);
    const Eigen::MatrixXd Q =
        m.rms * m.rms * (Eigen::MatrixXd::Identity(2, 2) - Ad * Ad.transpose());
    for (size_t k = 0; k < n; ++k) {
      const cd z = std::polar(1.0, 2 * kPi * f[k] * T);
      const Eigen::Matrix2cd M = z * Eigen::Matrix2cd::Identity() - Ad.cast<cd>();
      const Eigen::RowVector2cd r = M.transpose().inverse().col(0).transpose();  // e_1^T M^{-1}
      s.output_psd[k] += (r * Q.cast<cd>() * r.adjoint())(0).real();
    }
  }
  return s;
}

CaseResponse case_response(const Config& plant_config, int variation_case, const NrroSpectra& s) {
  CaseResponse c;
  c.variation_case = variation_case;
  const auto model = plant::make_plant_model(with_case(plant_config, variation_case));
  const controller::LiftedPlant lp =
      controller::lift_plant(model->linear_model(), model->info().control_substeps);
  const int n = static_cast<int>(lp.A.rows()), nu = static_cast<int>(lp.B.cols());
  c.p.assign(static_cast<size_t>(nu), Response(s.frequency_hz.size()));
  for (size_t k = 0; k < s.frequency_hz.size(); ++k) {
    const cd z = std::polar(1.0, 2 * kPi * s.frequency_hz[k] * s.sample_time_s);
    const Eigen::MatrixXcd M = z * Eigen::MatrixXcd::Identity(n, n) - lp.A.cast<cd>();
    const Eigen::MatrixXcd X = M.partialPivLu().solve(lp.B.cast<cd>());
    const Eigen::RowVectorXcd y = lp.C.cast<cd>() * X;
    for (int i = 0; i < nu; ++i) c.p[static_cast<size_t>(i)][k] = y(i);
  }
  return c;
}

GridLoop grid_loop(const CaseResponse& c, const std::vector<Response>& k, const NrroSpectra& s) {
  GridLoop g;
  const size_t n = s.frequency_hz.size();
  double var = 0.0, peak_s = 0.0;
  double pm = std::numeric_limits<double>::infinity(), gm = 1e9;
  bool have_crossover = false;
  cd prev_l{};
  for (size_t j = 0; j < n; ++j) {
    cd l = 0.0, pp = 0.0;
    double p2 = 0.0;
    for (size_t i = 0; i < c.p.size(); ++i) {
      pp = c.p[i][j];
      l -= pp * k[i][j];
      p2 += std::norm(pp);
    }
    const double s2 = 1.0 / std::norm(1.0 + l);
    var += s.weight[j] * s2 *
           (s.output_psd[j] + s.force_sigma_per_substep * s.force_sigma_per_substep * p2);
    peak_s = std::max(peak_s, s2);
    if (j > 0) {
      const double a0 = std::abs(prev_l), a1 = std::abs(l);
      if ((a0 - 1.0) * (a1 - 1.0) < 0.0) {  // gain crossover between j-1 and j
        const double t = (1.0 - a0) / (a1 - a0);
        const cd lc = prev_l + t * (l - prev_l);
        // As controller::analyze_loop: the crossover whose arg(-L) is nearest 0, the one nearest
        // -1.
        if (const double v = std::arg(-lc) * 180.0 / kPi; std::abs(v) < std::abs(pm)) pm = v;
        if (!have_crossover && a0 > 1.0) {
          g.crossover_hz = s.frequency_hz[j - 1] + t * (s.frequency_hz[j] - s.frequency_hz[j - 1]);
          have_crossover = true;
        }
      }
      // Phase crossover: -L crosses the positive real axis (Im(-L) changes sign with Re(-L) > 0).
      const cd m0 = -prev_l, m1 = -l;
      if (m0.imag() * m1.imag() < 0.0) {
        const double t = m0.imag() / (m0.imag() - m1.imag());
        const cd mc = m0 + t * (m1 - m0);
        if (mc.real() > 0.0 && std::abs(mc) < 1.0)
          gm = std::min(gm, -20.0 * std::log10(std::abs(mc)));
      }
    }
    prev_l = l;
  }
  g.sigma = std::sqrt(var);
  g.phase_margin_deg = std::isfinite(pm) ? pm : 180.0;
  g.gain_margin_db = gm;
  g.peak_sensitivity_db = 10.0 * std::log10(peak_s);
  return g;
}

namespace {

// The example's notch chain times the hold, H_n(z_u)(1 + z_u^{-1}), at z_u and -z_u on the grid:
// fixed through the design, so computed once.
struct FixedChain {
  Response at_plus, at_minus;
};
FixedChain fixed_chain(const Config& example_law, const NrroSpectra& s) {
  const std::vector<DiscreteStateSpace> notch =
      example_sections(example_law, s.sample_time_s, s.substeps);
  FixedChain f;
  for (size_t j = 0; j < s.frequency_hz.size(); ++j) {
    const cd zu = std::polar(1.0, kPi * s.frequency_hz[j] * s.sample_time_s);
    auto chain = [&](cd x) {
      cd h = 1.0 + 1.0 / x;  // the hold over the two sub-samples
      for (const auto& sec : notch) h *= section_response(sec, x);
      return h;
    };
    f.at_plus.push_back(chain(zu)), f.at_minus.push_back(chain(-zu));
  }
  return f;
}

std::vector<Response> law_response(const FollowerParams& p, double c0, const FixedChain& fixed,
                                   const NrroSpectra& s) {
  const double T = s.sample_time_s, tu = T / s.substeps;
  const TransferFunction comp = compensator_tf(p, c0, T);
  std::vector<TransferFunction> bq;
  for (const Biquad& b : p.biquads) bq.push_back(biquad_tf(b, tu));
  std::vector<Response> k(2, Response(s.frequency_hz.size()));
  for (size_t j = 0; j < s.frequency_hz.size(); ++j) {
    const cd zu = std::polar(1.0, kPi * s.frequency_hz[j] * T), z = zu * zu;
    cd gp = fixed.at_plus[j], gm = fixed.at_minus[j];
    for (const auto& t : bq) gp *= evaluate(t, zu), gm *= evaluate(t, -zu);
    const cd c = evaluate(comp, z);
    k[0][j] = -c * (gp + gm) / 2.0;
    k[1][j] = -c * zu * (gp - gm) / 2.0;
  }
  return k;
}

}  // namespace

std::vector<Response> follower_law_response(const FollowerParams& p, const Config& example_law,
                                            const NrroSpectra& s) {
  if (s.substeps != 2)
    throw std::invalid_argument("follower design: the polyphase split (P) is written for n_u = 2");
  return law_response(p, example_compensator(example_law, s.sample_time_s).c0,
                      fixed_chain(example_law, s), s);
}

YAML::Node follower_law_node(const FollowerParams& p, const Config& example_law, double T,
                             int n_u) {
  const ExampleCompensator ex = example_compensator(example_law, T);
  const TransferFunction comp = compensator_tf(p, ex.c0, T);
  YAML::Node n;
  n["law"] = "ieej_baseline";
  n["source"] = "servo design-follower (docs/follower_design.md)";
  for (double v : comp.num) n["numerator"].push_back(v);
  for (double v : comp.den) n["denominator"].push_back(v);
  const double tu = T / n_u;
  auto add_section = [&](const std::string& name, const DiscreteStateSpace& s) {
    YAML::Node item;
    item["name"] = name;
    item["sample_time_s"] = tu;
    for (int r = 0; r < s.order(); ++r) {
      YAML::Node row;
      for (int col = 0; col < s.order(); ++col) row.push_back(s.A(r, col));
      item["a"].push_back(row);
      item["b"].push_back(s.B(r));
      item["c"].push_back(s.C(r));
    }
    item["d"] = s.D;
    n["notches"].push_back(item);
  };
  for (size_t i = 0; i < p.biquads.size(); ++i) {
    std::string name = "BQ_";
    name += std::to_string(static_cast<int>(std::lround(p.biquads[i].wd_hz)));
    add_section(name, realize(biquad_tf(p.biquads[i], tu), tu));
  }
  const std::vector<controller::NotchSpec> specs = controller::load_notch_list(example_law, T, n_u);
  const std::vector<DiscreteStateSpace> secs = example_sections(example_law, T, n_u);
  for (size_t i = 0; i < secs.size(); ++i)
    add_section(
        specs[i].name.empty() ? std::string("N").append(std::to_string(i + 1)) : specs[i].name,
        secs[i]);
  n["use_feedforward"] = true;
  return n;
}

std::string follower_law_yaml(const FollowerParams& p, const Config& example_law, double T, int n_u,
                              const std::string& header) {
  const YAML::Node n = follower_law_node(p, example_law, T, n_u);
  std::ostringstream o;
  o << header;
  o << "law: ieej_baseline\n";
  o << "source: \"" << n["source"].as<std::string>() << "\"\n";
  auto list = [&](const YAML::Node& v) {
    std::string s = "[";
    for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num17(v[i].as<double>());
    return s + "]";
  };
  o << "numerator: " << list(n["numerator"]) << "\n";
  o << "denominator: " << list(n["denominator"]) << "\n";
  o << "notches:\n";
  for (const auto& item : n["notches"]) {
    o << "  - name: " << item["name"].as<std::string>() << "\n";
    o << "    sample_time_s: " << num17(item["sample_time_s"].as<double>()) << "\n";
    o << "    a: [";
    for (size_t r = 0; r < item["a"].size(); ++r) o << (r ? ", " : "") << list(item["a"][r]);
    o << "]\n";
    o << "    b: " << list(item["b"]) << "\n";
    o << "    c: " << list(item["c"]) << "\n";
    o << "    d: " << num17(item["d"].as<double>()) << "\n";
  }
  o << "use_feedforward: true\n";
  return o.str();
}

FollowerDesign design_ieej_follower(const scenario::ScenarioSpec& spec,
                                    const FollowerDesignOptions& o) {
  const NrroSpectra s = nrro_spectra(spec);
  const Config& example = spec.controller_config;
  if (example.string("law") != "ieej_baseline")
    example.fail("law",
                 "the follower design starts from an ieej_baseline law (the benchmark's example)");
  const double T = s.sample_time_s;
  const int n_cases = plant::ieej_variation_count(1);
  std::vector<CaseResponse> cases;
  std::vector<controller::LiftedPlant> lifted;
  for (int c = 1; c <= n_cases; ++c) {
    cases.push_back(case_response(spec.plant_config, c, s));
    const auto model = plant::make_plant_model(with_case(spec.plant_config, c));
    lifted.push_back(controller::lift_plant(model->linear_model(), model->info().control_substeps));
  }
  const ExampleCompensator ex = example_compensator(example, T);
  FollowerParams start;
  start.zero_radius = ex.r, start.zero_hz = ex.zero_hz, start.pole = ex.pole;
  // Biquad starts, from the example's loop on the 30 cases (`servo loop --case N`): its worst cases
  // (14, 17: model 5/6 at +10 %) peak at 7.0 kHz, where the 8.2 kHz arm mode moved -15 % leaves
  // NF_8200, so the first starts as a shallow notch there (-14 dB); the others start as unity (wn =
  // wd, zn = zd) at the 3 kHz weak mode that peaks cases 25-30 (2.85 kHz), the flutter cluster
  // about the crossover (900 Hz) and the 5 kHz weak mode under the 5 kHz flutter mode.
  const Biquad start_biquads[] = {{7000.0, 0.05, 7000.0, 0.25},
                                  {2900.0, 0.3, 2900.0, 0.3},
                                  {900.0, 0.3, 900.0, 0.3},
                                  {5000.0, 0.3, 5000.0, 0.3}};
  for (int i = 0; i < std::min(o.biquads, 4); ++i) start.biquads.push_back(start_biquads[i]);

  FollowerParams ex_params = start;
  ex_params.biquads.clear();
  const FixedChain fixed = fixed_chain(example, s);
  const std::vector<Response> k_ex = law_response(ex_params, ex.c0, fixed, s);
  std::vector<GridLoop> ref;
  for (const auto& c : cases) ref.push_back(grid_loop(c, k_ex, s));

  auto decode = [&](const std::vector<double>& x) {
    FollowerParams p = start;
    p.gain = std::exp(x[0]);
    p.zero_radius = 1.0 - std::exp(x[1]);
    p.zero_hz = std::exp(x[2]);
    p.pole = 0.95 * std::tanh(x[3]);
    for (size_t i = 0; i < p.biquads.size(); ++i) {
      p.biquads[i].wn_hz = std::exp(x[4 + 4 * i]);
      p.biquads[i].zn = std::exp(x[5 + 4 * i]);
      p.biquads[i].wd_hz = std::exp(x[6 + 4 * i]);
      p.biquads[i].zd = std::exp(x[7 + 4 * i]);
    }
    return p;
  };
  std::vector<double> x0 = {0.0, std::log(1.0 - ex.r), std::log(ex.zero_hz),
                            std::atanh(ex.pole / 0.95)};
  std::vector<double> step = {0.1, 0.2, 0.2, 0.2};
  for (const auto& b : start.biquads) {
    x0.insert(x0.end(), {std::log(b.wn_hz), std::log(b.zn), std::log(b.wd_hz), std::log(b.zd)});
    step.insert(step.end(), {0.1, 0.3, 0.1, 0.3});
  }
  // Stability of the multirate loop on every case (closed-loop eigenvalues), of Ver.1 and of the
  // optional further plant (Ver.2), checked on candidates that would become the best so far. The
  // law's linear model does not depend on the plant (the model only sets its holding current), so
  // it is built once per check.
  std::vector<controller::LiftedPlant> must_hold = lifted;
  if (o.also_stable_on) {
    const int version = plant::ieej_benchmark_version(plant::plant_model_kind(*o.also_stable_on));
    for (int c = 1; c <= plant::ieej_variation_count(version); ++c) {
      const auto model = plant::make_plant_model(with_case(*o.also_stable_on, c));
      must_hold.push_back(
          controller::lift_plant(model->linear_model(), model->info().control_substeps));
    }
  }
  const auto nominal_model = plant::make_plant_model(spec.plant_config);
  auto stable_everywhere = [&](const FollowerParams& p) {
    const Config law(follower_law_node(p, example, T, s.substeps), "<follower design>", "");
    const auto l = controller::make_law(law, controller::LawContext(nominal_model->design_model()));
    const auto lin = controller::linear_law_model(*l);
    if (!lin) return false;
    for (const auto& plant : must_hold)
      if (controller::closed_loop_matrix(plant, *lin).eigenvalues().cwiseAbs().maxCoeff() >= 1.0)
        return false;
    return true;
  };
  double best_so_far = std::numeric_limits<double>::infinity();
  auto objective = [&](const std::vector<double>& x) {
    const FollowerParams p = decode(x);
    double penalty = 0.0;
    const double fmax = 0.45 / (T / s.substeps);
    auto bound = [&](double v, double lo, double hi) {
      if (v < lo) penalty += 100.0 * std::pow(std::log(lo / v), 2) + 1.0;
      if (v > hi) penalty += 100.0 * std::pow(std::log(v / hi), 2) + 1.0;
    };
    bound(p.zero_hz, 5.0, 2000.0);
    for (const auto& b : p.biquads) {
      bound(b.wn_hz, 20.0, fmax), bound(b.wd_hz, 20.0, fmax), bound(b.zn, 1e-3, 3.0),
          bound(b.zd, 1e-2, 3.0);
    }
    if (penalty > 0.0) return 1e3 + penalty;
    const std::vector<Response> k = law_response(p, ex.c0, fixed, s);
    double worst = 0.0, sum = 0.0;
    for (size_t c = 0; c < cases.size(); ++c) {
      const GridLoop g = grid_loop(cases[c], k, s);
      const GridLoop& r = ref[c];
      const double v_pm =
          std::max(0.0, std::abs(r.phase_margin_deg) + 0.3 - std::abs(g.phase_margin_deg));
      const double v_gm = 10.0 * std::max(0.0, r.gain_margin_db + 0.05 - g.gain_margin_db);
      const double v_s =
          20.0 * std::max(0.0, g.peak_sensitivity_db - (r.peak_sensitivity_db - 0.02));
      const double v_x =
          100.0 * std::max(0.0, (r.crossover_hz * 1.002 - g.crossover_hz) / r.crossover_hz);
      penalty += v_pm * v_pm + v_gm * v_gm + v_s * v_s + v_x * v_x;
      const double nrpe = 300.0 * g.sigma;
      worst = std::max(worst, nrpe), sum += nrpe;
    }
    double j = worst + sum / static_cast<double>(cases.size()) + 10.0 * penalty;
    if (j < best_so_far) {
      if (!stable_everywhere(p)) return 1e3 + j;
      best_so_far = j;
    }
    return j;
  };
  FollowerDesign d;
  int used = 0;
  std::vector<double> x = x0;
  double best = objective(x);
  const int rounds = 4;
  for (int round = 0; round < rounds && used < o.evaluations; ++round) {
    double b = 0.0;
    std::vector<double> sc = step;
    for (double& v : sc) v *= std::pow(0.5, round);
    x = nelder_mead(objective, x, sc, (o.evaluations - used) / (rounds - round), used, b);
    best = b;
  }
  d.params = decode(x);
  d.objective = best;
  d.evaluations = used;
  const std::vector<Response> k = follower_law_response(d.params, example, s);
  for (size_t c = 0; c < cases.size(); ++c)
    d.cases.push_back({cases[c].variation_case, ref[c], grid_loop(cases[c], k, s)});
  return d;
}

}  // namespace hddservo::experiments
