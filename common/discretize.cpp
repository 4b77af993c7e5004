#include "common/discretize.hpp"

#include <cmath>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

namespace hddservo {
namespace {

// Diagonal balancing by powers of two (Parlett & Reinsch 1969, LAPACK dgebal without permutation):
// returns d with D^-1 M D better scaled, D = diag(d). Powers of two make the similarity exact.
Eigen::VectorXd balance(const Eigen::MatrixXd& M) {
  const Eigen::Index n = M.rows();
  Eigen::VectorXd d = Eigen::VectorXd::Ones(n);
  Eigen::MatrixXd B = M;
  for (int sweep = 0; sweep < 100; ++sweep) {
    bool changed = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double c = B.col(i).cwiseAbs().sum() - std::abs(B(i, i));
      const double r = B.row(i).cwiseAbs().sum() - std::abs(B(i, i));
      if (c == 0.0 || r == 0.0) continue;
      double f = 1.0;
      double cc = c;
      while (cc < r / 2.0) {
        cc *= 2.0;
        f *= 2.0;
      }
      while (cc >= r * 2.0) {
        cc /= 2.0;
        f /= 2.0;
      }
      if ((cc + r / f) < 0.95 * (c + r)) {
        d(i) *= f;
        B.col(i) *= f;
        B.row(i) /= f;
        changed = true;
      }
    }
    if (!changed) break;
  }
  return d;
}

// exp([[A, B], [0, 0]] t) -> (e^{At}, int_0^t e^{As} ds B).
// The integral is linear in B, so B is normalised before the exponential and rescaled after; the
// augmented matrix is then balanced. Without both, Pade scaling-and-squaring on a plant such as
// y'' = 3.7e9 u at T = 38 us loses about 1e-12 relative in e^{AT} (measured: tests/common).
std::pair<Eigen::MatrixXd, Eigen::VectorXd> zoh_blocks(const Eigen::MatrixXd& A,
                                                       const Eigen::VectorXd& B, double t) {
  const Eigen::Index n = A.rows();
  const double b_norm = B.norm();
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + 1, n + 1);
  M.topLeftCorner(n, n) = A * t;
  if (b_norm > 0.0) M.topRightCorner(n, 1) = B * (t / b_norm);
  const Eigen::VectorXd d = balance(M);
  const Eigen::MatrixXd Mb = d.cwiseInverse().asDiagonal() * M * d.asDiagonal();
  const Eigen::MatrixXd E = d.asDiagonal() * Mb.exp() * d.cwiseInverse().asDiagonal();
  return {E.topLeftCorner(n, n), E.topRightCorner(n, 1) * b_norm};
}

void check_system(const ContinuousStateSpace& sys) {
  const auto n = sys.A.rows();
  if (n == 0 || sys.A.cols() != n || sys.B.size() != n || sys.C.size() != n)
    throw std::invalid_argument("state-space dimensions disagree: A is " +
                                std::to_string(sys.A.rows()) + "x" + std::to_string(sys.A.cols()) +
                                ", B has " + std::to_string(sys.B.size()) + " rows, C has " +
                                std::to_string(sys.C.size()) + " columns");
}

using Poly = std::vector<double>;  // descending powers

Poly poly_mul(const Poly& a, const Poly& b) {
  Poly r(a.size() + b.size() - 1, 0.0);
  for (size_t i = 0; i < a.size(); ++i)
    for (size_t j = 0; j < b.size(); ++j) r[i + j] += a[i] * b[j];
  return r;
}

Poly poly_pow(const Poly& p, int n) {
  Poly r{1.0};
  for (int i = 0; i < n; ++i) r = poly_mul(r, p);
  return r;
}

Poly poly_add(const Poly& a, const Poly& b) {
  Poly r(std::max(a.size(), b.size()), 0.0);
  for (size_t i = 0; i < a.size(); ++i) r[r.size() - a.size() + i] += a[i];
  for (size_t i = 0; i < b.size(); ++i) r[r.size() - b.size() + i] += b[i];
  return r;
}

// Substitute s = c (z - 1)/(z + 1) in p(s) and multiply by (z + 1)^n:
// sum_i p_i c^{d-i} (z - 1)^{d-i} (z + 1)^{n-d+i}, d = deg p.
Poly bilinear_substitute(const Poly& p, double c, int n) {
  const int d = static_cast<int>(p.size()) - 1;
  Poly r{0.0};
  for (int i = 0; i <= d; ++i) {
    const int power = d - i;
    Poly term = poly_mul(poly_pow({1.0, -1.0}, power), poly_pow({1.0, 1.0}, n - power));
    const double scale = p[i] * std::pow(c, power);
    for (double& v : term) v *= scale;
    r = poly_add(r, term);
  }
  return r;
}

}  // namespace

DiscreteStateSpace zoh(const ContinuousStateSpace& sys, double T) {
  check_system(sys);
  if (!(T > 0.0))
    throw std::invalid_argument("zoh: sample time must be positive, got " + std::to_string(T));
  if (sys.A.rows() > kMaxOrder)
    throw std::invalid_argument("zoh: order " + std::to_string(sys.A.rows()) +
                                " exceeds kMaxOrder");
  auto [Ad, Bd] = zoh_blocks(sys.A, sys.B, T);
  DiscreteStateSpace d;
  d.A = Ad;
  d.B = Bd;
  d.C = sys.C;
  d.D = sys.D;
  d.sample_time_s = T;
  return d;
}

DiscreteStateSpace zoh_with_input_delay(const ContinuousStateSpace& sys, double T, double tau) {
  check_system(sys);
  if (!(T > 0.0)) throw std::invalid_argument("zoh: sample time must be positive");
  if (!(tau >= 0.0) || !std::isfinite(tau))
    throw std::invalid_argument("zoh: input delay must be >= 0");
  if (tau == 0.0) return zoh(sys, T);
  const Eigen::Index n = sys.A.rows();
  const int whole = static_cast<int>(std::floor(tau / T + 1e-12));
  double frac = tau - whole * T;
  if (frac < 1e-12 * T) frac = 0.0;
  const int m = whole + (frac > 0.0 ? 1 : 0);  // past inputs held as states
  if (n + m > kMaxOrder)
    throw std::invalid_argument("zoh: order with delay states exceeds kMaxOrder");

  // Coefficient of u_{k-d} in x_{k+1}, d = 0..m.
  std::vector<Eigen::VectorXd> coef(m + 1, Eigen::VectorXd::Zero(n));
  auto [Ad, Bd] = zoh_blocks(sys.A, sys.B, T);
  if (frac == 0.0) {
    coef[whole] = Bd;
  } else {
    auto [A_rest, B0] = zoh_blocks(sys.A, sys.B, T - frac);
    auto [A_frac, B_frac] = zoh_blocks(sys.A, sys.B, frac);
    coef[whole] = B0;
    coef[whole + 1] = A_rest * B_frac;
  }
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n + m, n + m);
  Eigen::VectorXd B = Eigen::VectorXd::Zero(n + m);
  A.topLeftCorner(n, n) = Ad;
  B.head(n) = coef[0];
  for (int j = 1; j <= m; ++j) A.block(0, n + j - 1, n, 1) = coef[j];
  // Shift register: w_1' = u_k, w_{j+1}' = w_j.
  B(n) = 1.0;
  for (int j = 1; j < m; ++j) A(n + j, n + j - 1) = 1.0;
  DiscreteStateSpace d;
  d.A = A;
  d.B = B;
  d.C = RowVec::Zero(n + m);
  d.C.head(n) = sys.C;
  d.D = sys.D;
  d.sample_time_s = T;
  return d;
}

std::complex<double> freqresp(const ContinuousStateSpace& sys, double w) {
  const Eigen::Index n = sys.A.rows();
  const Eigen::MatrixXcd M = std::complex<double>(0.0, w) * Eigen::MatrixXcd::Identity(n, n) -
                             sys.A.cast<std::complex<double>>();
  const Eigen::VectorXcd x = M.partialPivLu().solve(sys.B.cast<std::complex<double>>());
  return (sys.C.cast<std::complex<double>>() * x)(0) + sys.D;
}

std::complex<double> freqresp(const DiscreteStateSpace& sys, double w) {
  const Eigen::Index n = sys.A.rows();
  const std::complex<double> z = std::exp(std::complex<double>(0.0, w * sys.sample_time_s));
  const Eigen::MatrixXcd M =
      z * Eigen::MatrixXcd::Identity(n, n) - Eigen::MatrixXd(sys.A).cast<std::complex<double>>();
  const Eigen::VectorXcd x =
      M.partialPivLu().solve(Eigen::VectorXd(sys.B).cast<std::complex<double>>());
  return (Eigen::RowVectorXd(sys.C).cast<std::complex<double>>() * x)(0) + sys.D;
}

TransferFunction tustin(const TransferFunction& c, double T, double prewarp) {
  if (c.den.empty() || c.num.empty()) throw std::invalid_argument("tustin: empty polynomial");
  if (c.num.size() > c.den.size())
    throw std::invalid_argument("tustin: improper transfer function");
  if (!(T > 0.0)) throw std::invalid_argument("tustin: sample time must be positive");
  const double k = prewarp > 0.0 ? prewarp / std::tan(prewarp * T / 2.0) : 2.0 / T;
  const int n = static_cast<int>(c.den.size()) - 1;
  TransferFunction d{bilinear_substitute(c.num, k, n), bilinear_substitute(c.den, k, n)};
  // bilinear_substitute pads to degree n; drop the leading zero it may add when deg num < n.
  while (d.num.size() > d.den.size()) d.num.erase(d.num.begin());
  const double a0 = d.den.front();
  if (a0 == 0.0) throw std::invalid_argument("tustin: pole at s = 2/T, transform undefined");
  for (double& v : d.num) v /= a0;
  for (double& v : d.den) v /= a0;
  return d;
}

std::complex<double> evaluate(const TransferFunction& tf, std::complex<double> x) {
  auto horner = [&](const std::vector<double>& p) {
    std::complex<double> r = 0.0;
    for (double c : p) r = r * x + c;
    return r;
  };
  return horner(tf.num) / horner(tf.den);
}

DiscreteStateSpace realize(const TransferFunction& tf, double T) {
  if (tf.den.empty() || tf.den.front() == 0.0)
    throw std::invalid_argument("realize: leading denominator is zero");
  if (tf.num.size() > tf.den.size())
    throw std::invalid_argument("realize: improper transfer function");
  const int n = static_cast<int>(tf.den.size()) - 1;
  if (n > kMaxOrder) throw std::invalid_argument("realize: order exceeds kMaxOrder");
  std::vector<double> a = tf.den, b(tf.den.size(), 0.0);
  for (size_t i = 0; i < tf.num.size(); ++i) b[b.size() - tf.num.size() + i] = tf.num[i];
  const double a0 = a[0];
  for (double& v : a) v /= a0;
  for (double& v : b) v /= a0;
  DiscreteStateSpace d;
  d.sample_time_s = T;
  d.D = b[0];
  d.A = Mat::Zero(n, n);
  d.B = Vec::Zero(n);
  d.C = RowVec::Zero(n);
  if (n == 0) return d;
  // Controllable canonical form: x1 is the oldest, x_n the newest internal state.
  for (int i = 0; i < n - 1; ++i) d.A(i, i + 1) = 1.0;
  for (int i = 0; i < n; ++i) d.A(n - 1, i) = -a[n - i];
  d.B(n - 1) = 1.0;
  for (int i = 0; i < n; ++i) d.C(i) = b[n - i] - a[n - i] * b[0];
  return d;
}

}  // namespace hddservo
