#include "controller/loop_model.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "controller/fssmc.hpp"
#include "controller/ieej_baseline.hpp"
#include "controller/notch.hpp"
#include "controller/pd_lead.hpp"
#include "controller/runout_compensator.hpp"
#include "controller/smc.hpp"
#include "controller/state_space.hpp"
#include "controller/two_dof.hpp"

namespace hddservo::controller {
namespace {

using Eigen::MatrixXd;
using Eigen::RowVectorXd;
using Eigen::VectorXd;
using cd = std::complex<double>;

// A chain at Tu run n_u steps on a held input c, from its state w at the sample instant:
//   u_j = Cw_j w + G_j c,  Cw_j = C_n A_n^j,  G_j = C_n sum_{m<j} A_n^{j-1-m} B_n + D_n,
//   w_{k+1} = A_n^{n_u} w + H c,  H = sum_{m<n_u} A_n^{n_u-1-m} B_n.
struct LiftedChain {
  MatrixXd Cw;  // n_u x n_n
  VectorXd G;   // n_u
  MatrixXd An;  // A_n^{n_u}
  VectorXd H;
};

LiftedChain lift_chain(const DiscreteStateSpace& chain, int substeps) {
  const int nn = chain.order();
  const MatrixXd A = chain.A;
  const VectorXd B = chain.B;
  const RowVectorXd C = chain.C;
  LiftedChain l;
  l.Cw = MatrixXd::Zero(substeps, nn);
  l.G = VectorXd::Zero(substeps);
  MatrixXd Aj = MatrixXd::Identity(nn, nn);  // A_n^j
  VectorXd forced = VectorXd::Zero(nn);      // w_j - A_n^j w_0 for c = 1: sum_{m<j} A_n^{j-1-m} B_n
  for (int j = 0; j < substeps; ++j) {
    l.Cw.row(j) = C * Aj;
    l.G(j) = (nn > 0 ? C.dot(forced) : 0.0) + chain.D;
    forced = A * forced + B;
    Aj = A * Aj;
  }
  l.An = Aj;
  l.H = forced;
  return l;
}

// The SMC family's part at T (smc.hpp, fssmc.hpp), r = 0 and sat(s/phi) = s/phi, state
// [e_w; xbar_1; xbar_2] (peak-filter state, the estimator's prediction for this sample):
//   xhat_1 = (1 - l1) xbar_1 + l1 y,  xhat_2 = xbar_2 - l2 xbar_1 + l2 y        (correction)
//   c = g_w e_w + g_1 y + g_2 xhat_2                                           (eq. (8), linear)
//   e_w' = A_w e_w + B_w y,  xbar_1' = xhat_1 + T xhat_2 + B_1 c,  xbar_2' = xhat_2 + B_2 c
//   (prediction)
// with rho = 1 - qT - (eps T + beta) / phi, u = (rho s - Ht At E) / (Ht Bt) and
//   s = C_w e_w + D_w e_1 + h2 e_2,  Ht At E = C_w (A_w e_w + B_w e_1) + D_w (e_1 + T e_2) + h2
//   e_2: g_w = C_w (rho I - A_w) / HB,  g_1 = (rho D_w - C_w B_w - D_w) / HB,  g_2 = (rho h2 - D_w
//   T - h2) / HB.
LinearLawModel smc_family(const SmcParams& p, double beta, double hb,
                          const DiscreteStateSpace& filter, const std::string& name) {
  const NominalErrorModel m(p);
  const double T = p.sample_time_s;
  const double rho = 1.0 - p.q * T - (p.epsilon * T + beta) / p.phi;
  const int o = filter.order();
  const MatrixXd Aw = filter.A;
  const VectorXd Bw = filter.B;
  const RowVectorXd Cw = filter.C;
  const double Dw = filter.D;
  const RowVectorXd g_w =
      o > 0 ? RowVectorXd((Cw * (rho * MatrixXd::Identity(o, o) - Aw)) / hb) : RowVectorXd(0);
  const double g_1 = (rho * Dw - (o > 0 ? Cw.dot(Bw) : 0.0) - Dw) / hb;
  const double g_2 = (rho * p.h2 - Dw * T - p.h2) / hb;
  const int n = o + 2;
  RowVectorXd pos_c = RowVectorXd::Zero(n), vel_c = RowVectorXd::Zero(n),
              c_row = RowVectorXd::Zero(n);
  pos_c(o) = 1.0 - m.l1;
  vel_c(o) = -m.l2;
  vel_c(o + 1) = 1.0;
  const double pos_d = m.l1, vel_d = m.l2;
  c_row.head(o) = g_w;
  c_row += g_2 * vel_c;
  const double c_d = g_1 + g_2 * vel_d;
  MatrixXd A = MatrixXd::Zero(n, n);
  VectorXd B = VectorXd::Zero(n);
  if (o > 0) {
    A.topLeftCorner(o, o) = Aw;
    B.head(o) = Bw;
  }
  A.row(o) = pos_c + T * vel_c + m.B1 * c_row;
  B(o) = pos_d + T * vel_d + m.B1 * c_d;
  A.row(o + 1) = vel_c + m.B2 * c_row;
  B(o + 1) = vel_d + m.B2 * c_d;
  const NotchChain notches(p.notches, T / p.substeps);
  LinearLawModel law = lift_with_chain(A, B, c_row, c_d, notches.state_space(), p.substeps, T);
  law.law = name;
  char buf[160];
  std::snprintf(buf, sizeof buf,
                "inside the boundary layer |s| <= phi = %g (sat(s/phi) = s/phi), no saturation",
                p.phi);
  law.validity = buf;
  return law;
}

// pd_lead.hpp with r = 0 (e = -y), state [e_{k-1}; d_{k-1}; i_{k-1}], a = exp(-2 pi f_d T):
//   d_k = a d_{k-1} + (1 - a)(e_k - e_{k-1}) / T,  i_k = i_{k-1} + T e_k,  u = kp e_k + kd d_k + ki
//   i_k.
LinearLawModel pd_lead_model(const PdLeadLaw& law) {
  const PdLeadParams& p = law.params();
  const double T = p.sample_time_s;
  const double a = p.derivative_filter_hz > 0.0
                       ? std::exp(-2.0 * std::numbers::pi * p.derivative_filter_hz * T)
                       : 0.0;
  const double g = (1.0 - a) / T;
  // Without an integral gain the integral state is outside the loop (an unobservable pole at z =
  // 1): left out.
  const int n = p.ki != 0.0 ? 3 : 2;
  MatrixXd A = MatrixXd::Zero(n, n);
  A(1, 0) = -g;
  A(1, 1) = a;
  VectorXd B(n);
  B.head(2) << -1.0, -g;
  RowVectorXd C(n);
  C.head(2) << -p.kd * g, p.kd * a;
  if (n == 3) {
    A(2, 2) = 1.0;
    B(2) = -T;
    C(2) = p.ki;
  }
  const double D = -(p.kp + p.kd * g + p.ki * T);
  DiscreteStateSpace through;  // u_{k,i} = u_k: a chain that passes its input
  through.A = Mat::Zero(0, 0);
  through.B = Vec::Zero(0);
  through.C = RowVec::Zero(0);
  through.D = 1.0;
  LinearLawModel m = lift_with_chain(A, B, C, D, through, p.substeps, T);
  m.law = law.name();
  m.validity = "no saturation";
  return m;
}

// ieej_baseline.hpp with r = 0: c = C(z) e, e = -y, then the notch chain at Tu.
LinearLawModel ieej_model(const IeejBaselineLaw& law) {
  const DiscreteStateSpace& k = law.compensator();
  const int substeps =
      static_cast<int>(std::lround(k.sample_time_s / law.notches().state_space().sample_time_s));
  LinearLawModel m = lift_with_chain(MatrixXd(k.A), -VectorXd(k.B), RowVectorXd(k.C), -k.D,
                                     law.notches().state_space(), substeps, k.sample_time_s);
  m.law = law.name();
  m.validity = "no saturation";
  return m;
}

// two_dof.hpp's feedback with r = 0 and no saturation, state [xbar; w] (the estimator's prediction
// for this sample, the input notch chain's state):
//   xhat = (I - L C) xbar + L y,  f = -K xhat,  u_j = Cw_j w + G_j f,  w' = A_n^{n_u} w + H f,
//   xbar' = A^{n_u} xhat + sum_j A^{n_u-1-j} B u_j.
LinearLawModel two_dof_model(const TwoDofLaw& law) {
  const TwoDofParams& p = law.params();
  const int n_u = p.substeps;
  const LiftedPlant est = lift_plant(p.plant, n_u);
  const NotchChain notches(p.notches, p.plant.sample_time_s);
  const LiftedChain ch = lift_chain(notches.state_space(), n_u);
  const int np = p.plant.order(), nn = static_cast<int>(ch.An.rows()), ns = np + nn;
  const VectorXd L = p.L;
  const RowVectorXd K = p.K;
  MatrixXd Xh = MatrixXd::Zero(np, ns);
  Xh.leftCols(np) = MatrixXd::Identity(np, np) - L * est.C;
  const RowVectorXd F = -K * Xh;
  const double f_d = -K.dot(L);
  LinearLawModel m;
  m.A = MatrixXd::Zero(ns, ns);
  m.B = VectorXd::Zero(ns);
  m.C = MatrixXd::Zero(n_u, ns);
  m.D = VectorXd::Zero(n_u);
  m.A.topRows(np) = est.A * Xh;
  m.B.head(np) = est.A * L;
  for (int j = 0; j < n_u; ++j) {
    RowVectorXd U = ch.G(j) * F;
    U.tail(nn) += ch.Cw.row(j);
    m.C.row(j) = U;
    m.D(j) = ch.G(j) * f_d;
    m.A.topRows(np) += est.B.col(j) * U;
    m.B.head(np) += est.B.col(j) * m.D(j);
  }
  m.A.bottomRows(nn) = ch.H * F;
  m.A.bottomRightCorner(nn, nn) += ch.An;
  m.B.tail(nn) = ch.H * f_d;
  m.sample_time_s = est.sample_time_s;
  m.law = law.name();
  m.validity = "feedback part (reference and feed-forward at 0), no saturation";
  return m;
}

// state_space.hpp with r = 0 and no feed-forward: its inputs are error = -y, reference = 0,
// measurement = y, feedforward = 0, so B_y = B s and D_y = D s with s_j = -1, 0, 1, 0. One output:
// held and notched like ieej_baseline (lift_with_chain). One output per sub-sample, state [x; w] (w
// the notch chain's state at Tu), sub-sample i: v_i = C_i x + D_{y,i} y, u_i = C_n w_i + D_n v_i,
// w_{i+1} = A_n w_i + B_n v_i, w' = w_{n_u}, x' = A x + B_y y.
LinearLawModel state_space_model(const StateSpaceLaw& law) {
  const StateSpaceParams& p = law.params();
  VectorXd s = VectorXd::Zero(static_cast<long>(p.inputs.size()));
  for (size_t j = 0; j < p.inputs.size(); ++j)
    s(static_cast<long>(j)) = p.inputs[j] == StateSpaceSignal::error         ? -1.0
                              : p.inputs[j] == StateSpaceSignal::measurement ? 1.0
                                                                             : 0.0;
  const MatrixXd A = p.A;
  const VectorXd By = MatrixXd(p.B) * s;
  const MatrixXd C = p.C;
  const VectorXd Dy = MatrixXd(p.D) * s;
  const DiscreteStateSpace& chain = law.notches().state_space();
  LinearLawModel m;
  if (p.outputs() == 1) {
    m = lift_with_chain(A, By, C.row(0), Dy(0), chain, p.substeps, p.sample_time_s);
  } else {
    const int nx = p.order(), nn = chain.order(), n = nx + nn, n_u = p.substeps;
    const MatrixXd An = chain.A;
    const VectorXd Bn = chain.B;
    const RowVectorXd Cn = chain.C;
    m.A = MatrixXd::Zero(n, n);
    m.B = VectorXd::Zero(n);
    m.C = MatrixXd::Zero(n_u, n);
    m.D = VectorXd::Zero(n_u);
    MatrixXd W = MatrixXd::Zero(nn, n);  // w_i = W [x; w] + w_y y
    W.rightCols(nn) = MatrixXd::Identity(nn, nn);
    VectorXd w_y = VectorXd::Zero(nn);
    for (int i = 0; i < n_u; ++i) {
      RowVectorXd V = RowVectorXd::Zero(n);  // v_i = V [x; w] + v_y y
      V.head(nx) = C.row(i);
      const double v_y = Dy(i);
      m.C.row(i) = (nn > 0 ? RowVectorXd(Cn * W) : RowVectorXd::Zero(n)) + chain.D * V;
      m.D(i) = (nn > 0 ? Cn.dot(w_y) : 0.0) + chain.D * v_y;
      if (nn > 0) {
        W = An * W + Bn * V;
        w_y = An * w_y + Bn * v_y;
      }
    }
    m.A.topLeftCorner(nx, nx) = A;
    m.B.head(nx) = By;
    m.A.bottomRows(nn) = W;
    m.B.tail(nn) = w_y;
    m.sample_time_s = p.sample_time_s;
  }
  m.law = law.name();
  m.validity = "no saturation (reference and feed-forward at 0)";
  return m;
}

}  // namespace

LinearLawModel lift_with_chain(const MatrixXd& A, const VectorXd& B, const RowVectorXd& C, double D,
                               const DiscreteStateSpace& chain, int substeps,
                               double sample_time_s) {
  if (substeps < 1) throw std::invalid_argument("lift_with_chain: substeps must be >= 1");
  const LiftedChain ch = lift_chain(chain, substeps);
  const int nx = static_cast<int>(A.rows()), nn = static_cast<int>(ch.An.rows()), n = nx + nn;
  LinearLawModel m;
  m.A = MatrixXd::Zero(n, n);
  m.A.topLeftCorner(nx, nx) = A;
  m.A.bottomLeftCorner(nn, nx) = ch.H * C;
  m.A.bottomRightCorner(nn, nn) = ch.An;
  m.B = VectorXd::Zero(n);
  m.B.head(nx) = B;
  m.B.tail(nn) = ch.H * D;
  m.C = MatrixXd::Zero(substeps, n);
  m.C.leftCols(nx) = ch.G * C;
  m.C.rightCols(nn) = ch.Cw;
  m.D = ch.G * D;
  m.sample_time_s = sample_time_s;
  return m;
}

std::optional<LinearLawModel> linear_law_model(const ControlLaw& law, std::string* why_not) {
  // Run-out compensation is outside the feedback loop's frequency response: it acts only at the
  // revolution's harmonics, through its own learning (controller/runout_compensator.hpp).
  if (const auto* l = dynamic_cast<const RunoutCompensatedLaw*>(&law)) {
    auto m = linear_law_model(l->inner(), why_not);
    if (m) m->validity += "; the feedback law without its run-out compensation";
    return m;
  }
  if (const auto* l = dynamic_cast<const PdLeadLaw*>(&law)) return pd_lead_model(*l);
  if (const auto* l = dynamic_cast<const IeejBaselineLaw*>(&law)) return ieej_model(*l);
  if (const auto* l = dynamic_cast<const SmcLaw*>(&law))
    return smc_family(l->params(), l->beta(), l->HB(),
                      DiscreteStateSpace{Mat::Zero(0, 0), Vec::Zero(0), RowVec::Zero(0), 1.0, 0.0},
                      l->name());
  if (const auto* l = dynamic_cast<const FssmcLaw*>(&law)) {
    LinearLawModel m =
        smc_family(l->params().smc, l->beta(), l->HB(), l->filter().realization(), l->name());
    if (l->params().adaptive)
      m.validity += "; the adaptive law's filter as configured (before any retune)";
    return m;
  }
  if (const auto* l = dynamic_cast<const TwoDofLaw*>(&law)) return two_dof_model(*l);
  if (const auto* l = dynamic_cast<const StateSpaceLaw*>(&law)) return state_space_model(*l);
  if (why_not != nullptr)
    *why_not = "law '" + law.name() + "' is nonlinear in track following (no linear loop model)";
  return std::nullopt;
}

LiftedPlant lift_plant(const DiscreteStateSpace& p, int substeps) {
  if (p.D != 0.0)
    throw std::invalid_argument("lift_plant: the sampled plant must be strictly proper (D = 0)");
  if (substeps < 1) throw std::invalid_argument("lift_plant: substeps must be >= 1");
  const int n = p.order();
  const MatrixXd A = p.A;
  const VectorXd B = p.B;
  LiftedPlant l;
  l.B = MatrixXd::Zero(n, substeps);
  MatrixXd Aj = MatrixXd::Identity(n, n);
  for (int i = substeps - 1; i >= 0; --i) {  // column i: A^{n_u-1-i} B
    l.B.col(i) = Aj * B;
    Aj = A * Aj;
  }
  l.A = Aj;
  l.C = p.C;
  l.sample_time_s = p.sample_time_s * substeps;
  return l;
}

std::complex<double> open_loop(const LiftedPlant& plant, const LinearLawModel& law,
                               double frequency_hz) {
  const double T = plant.sample_time_s;
  const cd z = std::polar(1.0, 2.0 * std::numbers::pi * frequency_hz * T);
  const int np = static_cast<int>(plant.A.rows()), nc = static_cast<int>(law.A.rows());
  const Eigen::MatrixXcd Zp = z * Eigen::MatrixXcd::Identity(np, np) - plant.A.cast<cd>();
  const Eigen::RowVectorXcd P = plant.C.cast<cd>() * Zp.partialPivLu().solve(plant.B.cast<cd>());
  Eigen::VectorXcd K = law.D.cast<cd>();
  if (nc > 0) {
    const Eigen::MatrixXcd Zc = z * Eigen::MatrixXcd::Identity(nc, nc) - law.A.cast<cd>();
    K += law.C.cast<cd>() * Zc.partialPivLu().solve(law.B.cast<cd>());
  }
  return -(P * K)(0);
}

std::complex<double> process_sensitivity(const LiftedPlant& plant, const LinearLawModel& law,
                                         double frequency_hz) {
  const cd z = std::polar(1.0, 2.0 * std::numbers::pi * frequency_hz * plant.sample_time_s);
  const int np = static_cast<int>(plant.A.rows());
  const Eigen::MatrixXcd Zp = z * Eigen::MatrixXcd::Identity(np, np) - plant.A.cast<cd>();
  const Eigen::VectorXcd b_ff = plant.B.rowwise().sum().cast<cd>();
  const cd p_ff = (plant.C.cast<cd>() * Zp.partialPivLu().solve(b_ff))(0);
  return p_ff / (1.0 + open_loop(plant, law, frequency_hz));
}

Eigen::MatrixXcd closed_loop_matrix(const LiftedPlant& plant, const LinearLawModel& law,
                                    std::complex<double> gain) {
  const int np = static_cast<int>(plant.A.rows()), nc = static_cast<int>(law.A.rows());
  Eigen::MatrixXcd phi(np + nc, np + nc);
  const Eigen::MatrixXcd Bl = plant.B.cast<cd>();
  const Eigen::RowVectorXcd Cp = plant.C.cast<cd>();
  phi.topLeftCorner(np, np) = plant.A.cast<cd>() + gain * Bl * law.D.cast<cd>() * Cp;
  phi.topRightCorner(np, nc) = Bl * law.C.cast<cd>();
  phi.bottomLeftCorner(nc, np) = gain * law.B.cast<cd>() * Cp;
  phi.bottomRightCorner(nc, nc) = law.A.cast<cd>();
  return phi;
}

namespace {

// Bisection on a sign change of f between log-frequencies a and b (f(a) f(b) < 0).
template <class F>
double bisect(F&& f, double a, double b) {
  double fa = f(a);
  for (int i = 0; i < 80; ++i) {
    const double m = 0.5 * (a + b), fm = f(m);
    if ((fm < 0.0) == (fa < 0.0)) {
      a = m;
      fa = fm;
    } else {
      b = m;
    }
  }
  return 0.5 * (a + b);
}

// Golden-section search for the maximum of f on [a, b].
template <class F>
double golden_max(F&& f, double a, double b) {
  const double r = (std::sqrt(5.0) - 1.0) / 2.0;
  double c = b - r * (b - a), d = a + r * (b - a), fc = f(c), fd = f(d);
  for (int i = 0; i < 100; ++i) {
    if (fc > fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - r * (b - a);
      fc = f(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + r * (b - a);
      fd = f(d);
    }
  }
  return 0.5 * (a + b);
}

std::vector<double> log_grid(double lo, double hi, int n) {
  std::vector<double> f(n);
  for (int i = 0; i < n; ++i) f[i] = lo * std::pow(hi / lo, static_cast<double>(i) / (n - 1));
  return f;
}

}  // namespace

LoopAnalysis analyze_loop(const LiftedPlant& plant, const LinearLawModel& law, int points,
                          double f_lo_hz, int search_points) {
  const double T = plant.sample_time_s;
  if (std::abs(law.sample_time_s / T - 1.0) > 1e-9)
    throw std::invalid_argument("analyze_loop: the law runs at " +
                                std::to_string(law.sample_time_s) + " s, the lifted plant at " +
                                std::to_string(T) + " s");
  if (law.C.cols() != law.A.rows() || plant.B.cols() != law.substeps())
    throw std::invalid_argument("analyze_loop: law and plant disagree on the sub-steps per sample");
  const double nyquist = 0.5 / T;
  if (!(f_lo_hz > 0.0 && f_lo_hz < nyquist) || points < 2 || search_points < 2)
    throw std::invalid_argument("analyze_loop: need 0 < f_lo < Nyquist and at least 2 points");
  auto L = [&](double f) { return open_loop(plant, law, f); };
  LoopAnalysis a;
  a.sample_time_s = T;
  a.substeps = law.substeps();
  a.plant_order = static_cast<int>(plant.A.rows());
  a.law_order = static_cast<int>(law.A.rows());
  a.frequency_hz = log_grid(f_lo_hz, nyquist, points);
  for (double f : a.frequency_hz) a.open_loop.push_back(L(f));

  LoopMargins& m = a.margins;
  m.spectral_radius = closed_loop_matrix(plant, law).eigenvalues().cwiseAbs().maxCoeff();
  m.stable = m.spectral_radius < 1.0;

  // The search runs on log10 f so that bisection and golden sections are uniform per decade.
  const double x_lo = std::log10(f_lo_hz), x_hi = std::log10(nyquist);
  std::vector<double> x(search_points);
  std::vector<cd> l(search_points);
  for (int i = 0; i < search_points; ++i) {
    x[i] = x_lo + (x_hi - x_lo) * i / (search_points - 1);
    l[i] = L(std::pow(10.0, x[i]));
  }
  auto gain_log = [&](double xv) { return std::log(std::abs(L(std::pow(10.0, xv)))); };
  auto imag_part = [&](double xv) { return L(std::pow(10.0, xv)).imag(); };
  double best_pm = INFINITY;
  for (int i = 0; i + 1 < search_points; ++i) {
    const double g0 = std::log(std::abs(l[i])), g1 = std::log(std::abs(l[i + 1]));
    if ((g0 < 0.0) != (g1 < 0.0)) {
      const double xc = bisect(gain_log, x[i], x[i + 1]);
      const double f = std::pow(10.0, xc);
      ++m.gain_crossovers;
      if (g0 > 0.0 && std::isnan(m.crossover_hz)) m.crossover_hz = f;
      const double pm = std::arg(-L(f)) * 180.0 / std::numbers::pi;
      if (std::abs(pm) < std::abs(best_pm)) {
        best_pm = pm;
        m.phase_margin_deg = pm;
        m.phase_margin_hz = f;
      }
    }
    // A phase crossover: L real and negative. At Nyquist (z = -1) L is real, so the last point
    // counts too.
    const bool last = i + 2 == search_points;
    const bool straddles = (l[i].imag() < 0.0) != (l[i + 1].imag() < 0.0) && l[i].real() < 0.0 &&
                           l[i + 1].real() < 0.0;
    if (straddles || (last && L(nyquist).real() < 0.0)) {
      const double f = straddles ? std::pow(10.0, bisect(imag_part, x[i], x[i + 1])) : nyquist;
      const double gm = -20.0 * std::log10(std::abs(L(f)));
      if (gm > 0.0 && (std::isnan(m.gain_margin_db) || gm < m.gain_margin_db)) {
        m.gain_margin_db = gm;
        m.gain_margin_hz = f;
      }
      if (gm < 0.0 && (std::isnan(m.lower_gain_margin_db) || gm > m.lower_gain_margin_db)) {
        m.lower_gain_margin_db = gm;
        m.lower_gain_margin_hz = f;
      }
    }
  }
  // Peaks of |S| and |T|: the largest grid value, refined between its neighbours.
  auto peak = [&](auto&& mag, double& db, double& hz) {
    int best = 0;
    for (int i = 1; i < search_points; ++i)
      if (mag(l[i]) > mag(l[best])) best = i;
    const double a0 = x[std::max(best - 1, 0)], b0 = x[std::min(best + 1, search_points - 1)];
    const double xm = golden_max([&](double xv) { return mag(L(std::pow(10.0, xv))); }, a0, b0);
    double value = mag(L(std::pow(10.0, xm)));
    hz = std::pow(10.0, xm);
    if (mag(l[best]) > value) {  // at an end of the grid the refinement may fall short
      value = mag(l[best]);
      hz = std::pow(10.0, x[best]);
    }
    db = 20.0 * std::log10(value);
  };
  peak([](cd v) { return 1.0 / std::abs(1.0 + v); }, m.peak_sensitivity_db, m.peak_sensitivity_hz);
  peak([](cd v) { return std::abs(v / (1.0 + v)); }, m.peak_complementary_db,
       m.peak_complementary_hz);
  return a;
}

}  // namespace hddservo::controller
