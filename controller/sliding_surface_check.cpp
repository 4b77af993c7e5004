#include "controller/sliding_surface_check.hpp"

#include <unsupported/Eigen/Polynomials>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>

namespace hddservo::controller {
namespace {

using Poly = std::array<double, 2 * kMaxPeaks + 2>;  // descending powers, degree <= 2 kMaxPeaks + 1

// Roots of the polynomial of degree `deg` (descending powers) by the Aberth-Ehrlich iteration
// (simultaneous Newton steps with mutual repulsion; cubic convergence for simple roots), on fixed
// arrays so that it can run in the real-time path. Starting points on a circle of the Cauchy-bound
// radius, slightly rotated so that no start is on the real axis. sliding_surface_roots_reference()
// computes the same roots with Eigen's PolynomialSolver (companion matrix eigenvalues) for the
// tests and the configure-time report.
void solve(const Poly& desc, int deg, SurfaceRoots& out) noexcept {
  using C = std::complex<double>;
  out.count = 0;
  if (deg < 1 || deg > 2 * kMaxPeaks + 1 || desc[0] == 0.0) return;
  std::array<double, 2 * kMaxPeaks + 2> a{};
  for (int i = 0; i <= deg; ++i) a[i] = desc[i] / desc[0];  // monic
  double bound = 0.0;
  for (int i = 1; i <= deg; ++i) bound = std::max(bound, std::abs(a[i]));
  const double radius = std::min(1.0 + bound, 10.0) * 0.9;
  std::array<C, 2 * kMaxPeaks + 1> z{};
  for (int i = 0; i < deg; ++i)
    z[i] = std::polar(radius, 2.0 * std::numbers::pi * (i + 0.25) / deg + 0.4);
  for (int iter = 0; iter < 500; ++iter) {
    double biggest = 0.0;
    for (int i = 0; i < deg; ++i) {
      C p = 1.0, dp = 0.0;  // Horner for p and p'
      for (int k = 1; k <= deg; ++k) {
        dp = dp * z[i] + p;
        p = p * z[i] + a[k];
      }
      if (p == C(0.0)) continue;
      const C ratio = p / dp;
      C repulse = 0.0;
      for (int j = 0; j < deg; ++j)
        if (j != i) repulse += 1.0 / (z[i] - z[j]);
      const C w = ratio / (1.0 - ratio * repulse);
      z[i] -= w;
      biggest = std::max(biggest, std::abs(w) / std::max(1.0, std::abs(z[i])));
    }
    if (biggest < 1e-15) break;
  }
  for (int i = 0; i < deg; ++i) out.roots[i] = z[i];
  out.count = deg;
}

}  // namespace

namespace {
// P(z) of eq. (32) in descending powers; returns its degree.
int surface_polynomial(const PeakFilter& f, double h2, Poly& p) noexcept {
  const int m = f.order();
  const double c = f.sample_time_s() / (2.0 * h2);
  const auto& A = f.denominator();
  const auto& B = f.numerator();
  p.fill(0.0);
  for (int i = 0; i <= m; ++i) {
    p[i] += A[i] + c * B[i];
    p[i + 1] += -A[i] + c * B[i];
  }
  return m + 1;
}

void finish_discrete(SurfaceRoots& r, int deg) {
  r.worst = 0.0;
  for (int i = 0; i < r.count; ++i) r.worst = std::max(r.worst, std::abs(r.roots[i]));
  r.stable = r.count == deg && r.worst < 1.0;
}
}  // namespace

SurfaceRoots sliding_surface_roots_reference(const PeakFilter& f, double h2) {
  Poly p{};
  const int deg = surface_polynomial(f, h2, p);
  Eigen::VectorXd asc(deg + 1);
  for (int i = 0; i <= deg; ++i) asc(i) = p[deg - i];
  Eigen::PolynomialSolver<double, Eigen::Dynamic> solver(asc);
  SurfaceRoots r;
  r.count = static_cast<int>(solver.roots().size());
  for (int i = 0; i < r.count; ++i) r.roots[i] = solver.roots()(i);
  finish_discrete(r, deg);
  return r;
}

SurfaceRoots sliding_surface_roots(const PeakFilter& f, double h2) noexcept {
  // P(z) = (z - 1) A_d(z) + c (z + 1) B_d(z),  c = T / (2 h2); A_d, B_d of degree m = 2n.
  Poly p{};
  const int deg = surface_polynomial(f, h2, p);
  SurfaceRoots r;
  solve(p, deg, r);
  finish_discrete(r, deg);
  return r;
}

SurfaceRoots sliding_surface_roots_continuous(const PeakSpec* peaks, int n, double h2) noexcept {
  // p A(p) + (1/h2) B(p); A = prod (p^2 + 2 a w p + w^2), B = prod (p^2 + 2 b w p + w^2).
  n = std::clamp(n, 0, kMaxPeaks);
  Poly A{}, B{};
  A[0] = B[0] = 1.0;
  for (int i = 0; i < n; ++i) {
    const double w = 2.0 * std::numbers::pi * peaks[i].frequency_hz;
    const double psi =
        peaks[i].phase_deg * std::numbers::pi / 180.0;  // phase-rotated numerator, peak_filter.hpp
    const double c = peaks[i].a + (peaks[i].b - peaks[i].a) * std::cos(psi);
    const double g = 1.0 - 2.0 * (peaks[i].b - peaks[i].a) * std::sin(psi);
    Poly a2{}, b2{};
    for (int j = 0; j <= 2 * i; ++j) {
      a2[j] += A[j];
      a2[j + 1] += A[j] * 2.0 * peaks[i].a * w;
      a2[j + 2] += A[j] * w * w;
      b2[j] += B[j];
      b2[j + 1] += B[j] * 2.0 * c * w;
      b2[j + 2] += B[j] * g * w * w;
    }
    A = a2;
    B = b2;
  }
  const int m = 2 * n;
  Poly p{};
  for (int i = 0; i <= m; ++i) {
    p[i] += A[i];           // p * A(p)
    p[i + 1] += B[i] / h2;  // (1/h2) B(p)
  }
  SurfaceRoots r;
  solve(p, m + 1, r);
  r.worst = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < r.count; ++i) r.worst = std::max(r.worst, r.roots[i].real());
  r.stable = r.count == m + 1 && r.worst < 0.0;
  return r;
}

std::string describe_unstable_surface(const PeakFilter& f, double h2, const SurfaceRoots& r) {
  std::ostringstream o;
  o.precision(6);
  o << "unstable sliding surface (characteristic equation (32)): roots with |z| >= 1:";
  for (int i = 0; i < r.count; ++i) {
    if (std::abs(r.roots[i]) < 1.0) continue;
    o << " " << r.roots[i].real() << (r.roots[i].imag() < 0 ? "" : "+") << r.roots[i].imag()
      << "j (|z| = " << std::abs(r.roots[i]) << ")";
  }
  if (r.count != 2 * f.peaks() + 1) o << " (root finder failed)";
  o << "; parameters: h2 = " << h2 << " s, T = " << f.sample_time_s() << " s, peaks:";
  if (f.peaks() == 0) o << " none";
  for (int i = 0; i < f.peaks(); ++i) {
    const auto& p = f.peak(i);
    o << (i ? ", " : " ") << p.frequency_hz << " Hz (a = " << p.a << ", b = " << p.b;
    if (p.phase_deg != 0.0) o << ", phase = " << p.phase_deg << " deg";
    o << ")";
  }
  return o.str();
}

void require_stable_surface(const PeakFilter& f, double h2, const Config& where) {
  // Configure time: both root finders must agree that the surface is stable.
  const SurfaceRoots r = sliding_surface_roots_reference(f, h2);
  if (!r.stable) where.fail(describe_unstable_surface(f, h2, r));
  const SurfaceRoots q = sliding_surface_roots(f, h2);
  if (!q.stable) where.fail(describe_unstable_surface(f, h2, q));
}

}  // namespace hddservo::controller
