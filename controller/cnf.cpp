#include "controller/cnf.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace hddservo::controller {

CnfDesignModel rigid_body_design_model(double a, double T, double u_max) {
  CnfDesignModel m;
  m.A = Eigen::MatrixXd{{1.0, T}, {0.0, 1.0}};
  m.B = Eigen::VectorXd{{a * T * T / 2.0, a * T}};
  m.C = Eigen::RowVectorXd{{1.0, 0.0}};
  m.sample_time_s = T;
  m.u_max = u_max;
  return m;
}

namespace {
double spectral_radius(const Eigen::MatrixXd& M) { return M.eigenvalues().cwiseAbs().maxCoeff(); }
std::vector<std::complex<double>> eig(const Eigen::MatrixXd& M) {
  const Eigen::VectorXcd ev = M.eigenvalues();
  return {ev.data(), ev.data() + ev.size()};
}
}  // namespace

Eigen::MatrixXd solve_discrete_lyapunov(const Eigen::MatrixXd& Acl, const Eigen::MatrixXd& W) {
  const Eigen::Index n = Acl.rows();
  if (n < 1 || n > 6 || Acl.cols() != n || W.rows() != n || W.cols() != n)
    throw std::invalid_argument("solve_discrete_lyapunov: need square n x n matrices, n <= 6");
  if (!(spectral_radius(Acl) < 1.0))
    throw std::invalid_argument("solve_discrete_lyapunov: A + BF is not Schur stable");
  // vec(X P Y) = (Y' (x) X) vec(P) (column-major vec); here X = Acl', Y = Acl, so the entry of
  // (Acl' (x) Acl') at (r1 + c1 n, r2 + c2 n) is Acl(c2, c1) Acl(r2, r1).
  const Eigen::Index n2 = n * n;
  Eigen::MatrixXd K = Eigen::MatrixXd::Identity(n2, n2);
  for (Eigen::Index c1 = 0; c1 < n; ++c1)
    for (Eigen::Index r1 = 0; r1 < n; ++r1)
      for (Eigen::Index c2 = 0; c2 < n; ++c2)
        for (Eigen::Index r2 = 0; r2 < n; ++r2)
          K(r1 + c1 * n, r2 + c2 * n) -= Acl(c2, c1) * Acl(r2, r1);
  const Eigen::VectorXd w = Eigen::Map<const Eigen::VectorXd>(Eigen::MatrixXd(W).data(), n2);
  const Eigen::VectorXd p = K.fullPivLu().solve(w);
  Eigen::MatrixXd P = Eigen::Map<const Eigen::MatrixXd>(p.data(), n, n);
  return 0.5 * (P + P.transpose());
}

Eigen::RowVectorXd place_poles(const Eigen::MatrixXd& A, const Eigen::VectorXd& B,
                               const std::vector<std::complex<double>>& poles) {
  const Eigen::Index n = A.rows();
  if (static_cast<Eigen::Index>(poles.size()) != n)
    throw std::invalid_argument("place_poles: need n poles");
  // phi(z) = prod (z - p_i), coefficients c[0..n] in ascending powers (imaginary parts cancel in
  // pairs).
  std::vector<std::complex<double>> c(1, 1.0);
  for (const auto& p : poles) {
    std::vector<std::complex<double>> next(c.size() + 1, 0.0);
    for (size_t k = 0; k < c.size(); ++k) {
      next[k + 1] += c[k];
      next[k] -= p * c[k];
    }
    c = next;
  }
  Eigen::MatrixXd phi = Eigen::MatrixXd::Zero(n, n), Ak = Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd ctrb(n, n);
  Eigen::VectorXd col = B;
  for (Eigen::Index k = 0; k < n; ++k) {
    ctrb.col(k) = col;
    col = A * col;
  }
  for (Eigen::Index k = 0; k <= n; ++k) {
    phi += c[static_cast<size_t>(k)].real() * Ak;
    Ak = Ak * A;
  }
  Eigen::FullPivLU<Eigen::MatrixXd> lu(ctrb);
  if (!lu.isInvertible()) throw std::invalid_argument("place_poles: (A, B) is not controllable");
  Eigen::RowVectorXd en = Eigen::RowVectorXd::Zero(n);
  en(n - 1) = 1.0;
  return -(en * lu.inverse() * phi);
}

std::vector<std::complex<double>> damped_pair(double zeta, double wn, double T) {
  if (!(zeta > 0.0 && zeta < 1.0 && wn > 0.0))
    throw std::invalid_argument("damped_pair: need 0 < zeta < 1, wn > 0");
  const std::complex<double> s(-zeta * wn, wn * std::sqrt(1.0 - zeta * zeta));
  return {std::exp(s * T), std::exp(std::conj(s) * T)};
}

double pole_damping(std::complex<double> z, double T) {
  const std::complex<double> s = std::log(z) / T;
  return -s.real() / std::abs(s);
}
double pole_natural_freq(std::complex<double> z, double T) { return std::abs(std::log(z) / T); }

CnfGains cnf_gains(const CnfDesignModel& m, const Eigen::RowVectorXd& F, const Eigen::MatrixXd& W,
                   double beta) {
  const Eigen::Index n = m.A.rows();
  CnfGains g;
  g.F = F;
  g.W = W;
  g.beta = beta;
  const Eigen::MatrixXd Acl = m.A + m.B * F;
  const Eigen::MatrixXd M = (Eigen::MatrixXd::Identity(n, n) - Acl).inverse();  // (I - A - BF)^{-1}
  const double dc = (m.C * M * m.B)(0);
  if (!std::isfinite(dc) || std::abs(dc) < 1e-300)
    throw std::invalid_argument("cnf_gains: invariant zero at z = 1");
  g.G = 1.0 / dc;                                       // (8)
  g.Ge = M * m.B * g.G;                                 // (13)
  g.H = (1.0 + (F * M * m.B)(0)) * g.G;                 // (12)
  g.P = solve_discrete_lyapunov(Acl, W);                // (9)
  g.N = m.B.transpose() * g.P * Acl;                    // B'P(A + BF), (25)
  g.rho_star = 2.0 / (m.B.transpose() * g.P * m.B)(0);  // Theorem 1
  // Dominant (slowest) closed-loop pole of A + BF.
  std::complex<double> dom = 0.0;
  for (const auto& z : eig(Acl))
    if (std::abs(z) > std::abs(dom)) dom = z;
  g.damping = pole_damping(dom, m.sample_time_s);
  g.natural_freq_rad_s = pole_natural_freq(dom, m.sample_time_s);
  return g;
}

Eigen::MatrixXd fit_diagonal_w(const CnfDesignModel& m, const Eigen::RowVectorXd& F,
                               const Eigen::RowVectorXd& N) {
  if (m.A.rows() != 2) throw std::invalid_argument("fit_diagonal_w: order 2 only");
  const Eigen::MatrixXd Acl = m.A + m.B * F;
  Eigen::Matrix2d M;
  for (int i = 0; i < 2; ++i) {
    Eigen::MatrixXd Ei = Eigen::MatrixXd::Zero(2, 2);
    Ei(i, i) = 1.0;
    // N is linear in W: N(W) = sum_i w_i B'P(E_i)(A + BF).
    M.col(i) = (m.B.transpose() * solve_discrete_lyapunov(Acl, Ei) * Acl).transpose();
  }
  const Eigen::Vector2d w = M.fullPivLu().solve(N.transpose());
  if (!(w(0) > 0.0 && w(1) > 0.0))
    throw std::invalid_argument("fit_diagonal_w: no positive definite diagonal W gives this N");
  return Eigen::MatrixXd(w.asDiagonal());
}

std::vector<std::complex<double>> cnf_poles(const CnfDesignModel& m, const CnfGains& g,
                                            double rho) {
  return eig(m.A + m.B * (g.F + rho * g.N));  // (38)
}

namespace {
// The slower real pole as |s| = -ln(z) / T, or -1 when the pair is still complex.
double slow_real_pole(const CnfDesignModel& m, const CnfGains& g, double beta) {
  double zmax = -1.0;
  for (const auto& z : cnf_poles(m, g, -beta)) {
    if (std::abs(z.imag()) > 1e-12) return -1.0;
    zmax = std::max(zmax, z.real());
  }
  if (!(zmax > 0.0)) return std::numeric_limits<double>::infinity();
  return -std::log(zmax) / m.sample_time_s;
}
}  // namespace

double root_locus_beta(const CnfDesignModel& m, const CnfGains& g, double ratio) {
  const double target = ratio * g.natural_freq_rad_s;
  const double bmax = g.rho_star;
  // Break-in: the first beta at which both poles are real.
  constexpr int kScan = 2000;
  double lo = 0.0, hi = -1.0;
  for (int i = 1; i <= kScan; ++i) {
    const double b = bmax * i / kScan;
    if (slow_real_pole(m, g, b) >= 0.0) {
      hi = b;
      break;
    }
    lo = b;
  }
  if (hi < 0.0)
    return bmax;  // never real within Theorem 1's bound: the most damped admissible choice
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (slow_real_pole(m, g, mid) >= 0.0 ? hi : lo) = mid;
  }
  const double b_in = hi;
  if (slow_real_pole(m, g, b_in) <= target) return b_in;
  if (slow_real_pole(m, g, bmax) >= target) return bmax;
  lo = b_in;
  hi = bmax;
  for (int i = 0; i < 80; ++i) {
    const double mid = 0.5 * (lo + hi);
    (slow_real_pole(m, g, mid) > target ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

CnfGains design_cnf(const CnfDesignModel& m, double seek_length, const CnfDesignSpec& spec) {
  if (m.A.rows() != 2)
    throw std::invalid_argument("design_cnf: the design model must be of order 2 (x = [y, v])");
  if (!(spec.input_fraction > 0.0 && spec.input_fraction <= 1.0 && spec.max_natural_freq_hz > 0.0 &&
        spec.velocity_weight > 0.0 && spec.slow_pole_ratio > 0.0))
    throw std::invalid_argument("design_cnf: bad design spec");
  const double T = m.sample_time_s;
  const double r = std::abs(seek_length);
  auto feedback = [&](double wn) {
    return place_poles(m.A, m.B, damped_pair(spec.damping, wn, T));
  };
  // |F (x0 - x_e)| at the seek start, x0 at rest at 0 and x_e = Ge r (Lemma 1, (10) and (14)).
  auto start_input = [&](double wn) {
    const CnfGains g = cnf_gains(m, feedback(wn), Eigen::MatrixXd::Identity(2, 2), 0.0);
    return std::abs((g.F * (-g.Ge * r))(0));
  };
  double wn = 2.0 * std::numbers::pi * spec.max_natural_freq_hz;
  const double limit = spec.input_fraction * m.u_max;
  if (r > 0.0 && start_input(wn) > limit) {
    double lo = 2.0 * std::numbers::pi * 0.01, hi = wn;
    if (start_input(lo) > limit)
      throw std::invalid_argument("design_cnf: seek too long for any linear part within u_max");
    for (int i = 0; i < 100; ++i) {
      const double mid = std::sqrt(lo * hi);
      (start_input(mid) > limit ? hi : lo) = mid;
    }
    wn = lo;
  }
  const Eigen::MatrixXd W = Eigen::Vector2d(1.0, spec.velocity_weight / (wn * wn)).asDiagonal();
  CnfGains g = cnf_gains(m, feedback(wn), W, 0.0);
  g.beta = root_locus_beta(m, g, spec.slow_pole_ratio);
  g.design_seek = r;
  return g;
}

CnfGains paper_cnf_gains(const CnfDesignModel& m, int seek_um) {
  Eigen::RowVectorXd F, N;
  double beta = 0.0;
  if (seek_um == 100) {  // eq. (43)
    F = Eigen::RowVectorXd{{-0.013481, -9.2629e-6}};
    N = Eigen::RowVectorXd{{0.0135, 2.58562e-5}};
    beta = 1.36;
  } else if (seek_um == 300) {  // eq. (44)
    F = Eigen::RowVectorXd{{-9.7076e-3, -7.7886e-6}};
    N = Eigen::RowVectorXd{{9.6646e-3, 2.1593e-5}};
    beta = 1.4;
  } else {
    throw std::invalid_argument("paper_cnf_gains: the paper prints gains for 100 and 300 um only");
  }
  CnfGains g = cnf_gains(m, F, fit_diagonal_w(m, F, N), beta);
  g.N = N;  // use the printed digits exactly (the fitted W reproduces them to rounding)
  g.design_seek = seek_um;
  return g;
}

double cnf_rho(double beta, double eps) noexcept {
  // (39) with 1.5820 = 1 / (1 - e^{-1}) and 0.3679 = e^{-1}; clipped at 0 (see the header).
  constexpr double kInvE = 0.36787944117144233;
  const double shape = (std::exp(-std::abs(eps)) - kInvE) / (1.0 - kInvE);
  return -beta * std::max(0.0, shape);
}

namespace {
std::vector<double> seek_lengths(const Config& c) {
  const Config s = c.at("seek_lengths");
  if (s.is_sequence()) return c.numbers("seek_lengths", Range::positive());
  s.expect_only({"from", "to", "count"});
  const double from = s.number("from", Range::positive());
  const double to = s.number("to", Range{from, 1e12});
  const long n = s.integer("count", 2, 200);
  std::vector<double> out;
  for (long i = 0; i < n; ++i)
    out.push_back(from * std::pow(to / from, static_cast<double>(i) / static_cast<double>(n - 1)));
  return out;
}
}  // namespace

CnfLawConfig load_cnf(const Config& c, const LawContext& ctx) {
  c.expect_only(
      {"law", "acceleration_constant", "u_max", "gains", "design", "estimator", "source"});
  CnfLawConfig out;
  out.sample_time_s = ctx.plant.sample_time_s;
  out.substeps = ctx.plant.control_substeps;
  out.input_limit = ctx.plant.input_limit;
  const SaturatedRigidBody body = load_saturated_rigid_body(c, ctx.model, ctx.plant);
  const double a = body.acceleration_constant;
  out.u_max = body.u_max;
  const CnfDesignModel m = rigid_body_design_model(a, ctx.plant.sample_time_s, out.u_max);
  const bool has_gains = c.has("gains"), has_design = c.has("design");
  if (has_gains == has_design) c.fail("expected exactly one of 'gains' and 'design'");
  if (has_gains) {
    const Config list = c.at("gains");
    if (!list.is_sequence() || list.size() == 0)
      c.fail("gains", "expected a non-empty list of {seek_length, F, H, beta}");
    for (size_t i = 0; i < list.size(); ++i) {
      const Config e = list.at(i);
      e.expect_only({"seek_length", "F", "H", "beta"});
      const std::vector<double> f = e.numbers("F"), h = e.numbers("H");
      if (f.size() != 2) e.fail("F", "expected 2 numbers [position, velocity]");
      if (h.size() != 2) e.fail("H", "expected 2 numbers [position, velocity]");
      const Eigen::RowVectorXd F = Eigen::RowVectorXd{{f[0], f[1]}},
                               N = Eigen::RowVectorXd{{h[0], h[1]}};
      CnfGains g;
      try {
        g = cnf_gains(m, F, fit_diagonal_w(m, F, N), 0.0);
      } catch (const std::invalid_argument& err) {
        e.fail(std::string("cannot use these gains: ") + err.what());
      }
      g.N = N;
      g.design_seek = e.number("seek_length", Range::non_negative());
      g.beta = e.number("beta", Range{0.0, g.rho_star});
      out.schedule.push_back(g);
    }
  } else {
    const Config d = c.at("design");
    d.expect_only({"damping", "max_natural_freq_hz", "input_fraction", "velocity_weight",
                   "slow_pole_ratio", "seek_lengths"});
    CnfDesignSpec spec;
    spec.damping = d.number("damping", spec.damping, Range{0.05, 0.95});
    spec.max_natural_freq_hz =
        d.number("max_natural_freq_hz", Range{0.0, 0.05 / ctx.plant.sample_time_s, true});
    spec.input_fraction = d.number("input_fraction", spec.input_fraction, Range{0.0, 1.0, true});
    spec.velocity_weight = d.number("velocity_weight", spec.velocity_weight, Range::positive());
    spec.slow_pole_ratio =
        d.number("slow_pole_ratio", spec.slow_pole_ratio, Range{0.0, 10.0, true});
    for (double r : seek_lengths(d)) {
      try {
        out.schedule.push_back(design_cnf(m, r, spec));
      } catch (const std::invalid_argument& err) {
        d.fail("seek_lengths",
               std::string("design failed at ") + std::to_string(r) + ": " + err.what());
      }
    }
  }
  std::stable_sort(
      out.schedule.begin(), out.schedule.end(),
      [](const CnfGains& x, const CnfGains& y) { return x.design_seek < y.design_seek; });
  out.estimator = load_velocity_estimator(c.find("estimator"), a, ctx.plant.sample_time_s);
  return out;
}

CnfLaw::CnfLaw(const CnfLawConfig& c) : c_(c), state_(c.estimator) {
  if (c_.schedule.empty()) throw std::invalid_argument("CnfLaw: empty gain schedule");
  for (const CnfGains& g : c_.schedule) {
    if (g.F.size() != 2 || g.N.size() != 2 || g.Ge.size() != 2)
      throw std::invalid_argument("CnfLaw: gains must be for x = [y, v] (order 2)");
    rt_.push_back(RtGains{{g.F(0), g.F(1)}, {g.N(0), g.N(1)}, {g.Ge(0), g.Ge(1)}, g.H, g.beta});
  }
}

void CnfLaw::select(double length) noexcept {
  active_ = c_.schedule.size() - 1;
  for (size_t i = 0; i < c_.schedule.size(); ++i)
    if (c_.schedule[i].design_seek >= length) {
      active_ = i;
      break;
    }
}

void CnfLaw::reset(double position) {
  state_.reset(position);
  u_prev_sat_ = 0.0;
  start_ = target_ = position;
  seek_id_ = 0;
  rho_ = 0.0;
  select(0.0);
}

UpdateStatus CnfLaw::update(const ControlInput& in, ControlOutput& out) noexcept {
  out.n_u = c_.substeps;
  if (!std::isfinite(in.measured) || !std::isfinite(in.reference.target)) {
    for (int i = 0; i < out.n_u; ++i) out.u[i] = 0.0;
    return UpdateStatus::bad_input;
  }
  double y = 0.0, v = 0.0;
  state_.update(in.measured, u_prev_sat_, in.state, in.skipped, y, v);
  // A new seek (the law plans the motion itself from a step reference): x0 is the state now.
  if (in.reference.seek_id != seek_id_ || in.reference.target != target_) {
    seek_id_ = in.reference.seek_id;
    start_ = y;
    target_ = in.reference.target;
    select(std::abs(target_ - start_));
  }
  const RtGains& g = rt_[active_];
  const double r = target_;
  const double xt0 = y - g.Ge[0] * r, xt1 = v - g.Ge[1] * r;  // x~ = x - x_e, (13)
  const double span = target_ - start_;
  const double eps = span != 0.0 ? (target_ - y) / span : 0.0;
  rho_ = linear_only_ ? 0.0 : cnf_rho(g.beta, eps);          // (39)
  const double u_l = g.F[0] * xt0 + g.F[1] * xt1 + g.H * r;  // (15)
  const double u_n = rho_ * (g.N[0] * xt0 + g.N[1] * xt1);   // (25)
  const double u_raw = u_l + u_n;                            // (26)
  const double u = std::clamp(u_raw, -c_.u_max, c_.u_max);   // sat, (6)
  u_prev_sat_ = c_.input_limit > 0.0 ? std::clamp(u, -c_.input_limit, c_.input_limit) : u;
  for (int i = 0; i < out.n_u; ++i) out.u[i] = u;
  out.saturated = std::abs(u_raw) > c_.u_max;
  out.mode = rho_ > -0.5 * g.beta ? LawMode::seek
                                  : (std::abs(eps) > 0.01 ? LawMode::settle : LawMode::follow);
  return UpdateStatus::ok;
}

}  // namespace hddservo::controller
