#include "controller/peak_filter.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace hddservo::controller {

std::complex<double> peak_response_continuous(const PeakSpec& pk, double w) {
  const double wd = 2.0 * std::numbers::pi * pk.frequency_hz;
  const std::complex<double> p(0.0, w);
  const double psi = pk.phase_deg * std::numbers::pi / 180.0;
  const double b1 = pk.a + (pk.b - pk.a) * std::cos(psi),
               b0 = 1.0 - 2.0 * (pk.b - pk.a) * std::sin(psi);
  return (p * p + 2.0 * b1 * wd * p + b0 * wd * wd) / (p * p + 2.0 * pk.a * wd * p + wd * wd);
}

Biquad tustin_peak(const PeakSpec& pk, double T, bool prewarp) noexcept {
  double wd = 2.0 * std::numbers::pi * pk.frequency_hz;
  if (prewarp) wd = 2.0 / T * std::tan(wd * T / 2.0);
  // Eq. (26) expanded in powers of z:
  //   4 (z-1)^2 = 4 z^2 - 8 z + 4;  4 T c w (z-1)(z+1) = 4 T c w (z^2 - 1);  T^2 w^2 (z+1)^2 = T^2
  //   w^2 (z^2 + 2 z + 1).
  // The phase-rotated numerator (see the header) has damping c = a + (b - a) cos(psi) and stiffness
  // scale g = 1 - 2 (b - a) sin(psi); psi = 0 gives c = b, g = 1.
  const double tw2 = T * T * wd * wd;
  auto poly = [&](double c, double g, double& p2, double& p1, double& p0) {
    const double m = 4.0 * T * c * wd;
    p2 = 4.0 + m + g * tw2;
    p1 = -8.0 + 2.0 * g * tw2;
    p0 = 4.0 - m + g * tw2;
  };
  const double psi = pk.phase_deg * std::numbers::pi / 180.0;
  double n2, n1, n0, d2, d1, d0;
  poly(pk.a + (pk.b - pk.a) * std::cos(psi), 1.0 - 2.0 * (pk.b - pk.a) * std::sin(psi), n2, n1, n0);
  poly(pk.a, 1.0, d2, d1, d0);
  return Biquad{n2 / d2, n1 / d2, n0 / d2, d1 / d2, d0 / d2};
}

void PeakFilter::design(const PeakSpec* peaks, int n, double T, bool prewarp) noexcept {
  n_ = std::clamp(n, 0, kMaxPeaks);
  T_ = T;
  prewarp_ = prewarp;
  for (int i = 0; i < n_; ++i) {
    peaks_[i] = peaks[i];
    sections_[i] = tustin_peak(peaks[i], T, prewarp);
  }
  // Polynomial products B_d = prod (b0 z^2 + b1 z + b2), A_d = prod (z^2 + a1 z + a2), descending
  // powers.
  num_.fill(0.0);
  den_.fill(0.0);
  num_[0] = den_[0] = 1.0;
  for (int i = 0; i < n_; ++i) {
    const Biquad& s = sections_[i];
    const int deg = 2 * i;  // current degree
    std::array<double, 2 * kMaxPeaks + 1> nn{}, dd{};
    for (int j = 0; j <= deg; ++j) {
      nn[j] += num_[j] * s.b0;
      nn[j + 1] += num_[j] * s.b1;
      nn[j + 2] += num_[j] * s.b2;
      dd[j] += den_[j];
      dd[j + 1] += den_[j] * s.a1;
      dd[j + 2] += den_[j] * s.a2;
    }
    num_ = nn;
    den_ = dd;
  }
  // Series realization: start from the identity (empty state, D = 1), append each section
  // (A_i, B_i, C_i, D_i) in transposed direct form II:
  //   y = b0 x + s1,  s1' = (b1 - a1 b0) x - a1 s1 + s2,  s2' = (b2 - a2 b0) x - a2 s1.
  //   [A, 0; B_i C, A_i],  [B; B_i D],  [D_i C, C_i],  D_i D.
  const int order = 2 * n_;
  ss_.sample_time_s = T;
  ss_.A.setZero(order, order);
  ss_.B.setZero(order);
  ss_.C.setZero(order);
  ss_.D = 1.0;
  for (int i = 0; i < n_; ++i) {
    const Biquad& s = sections_[i];
    const int o = 2 * i;  // states before this section
    const double bi0 = s.b1 - s.a1 * s.b0, bi1 = s.b2 - s.a2 * s.b0;
    // Rows of the new section: A_i block, and B_i C for the coupling to the previous states.
    for (int j = 0; j < o; ++j) {
      ss_.A(o, j) = bi0 * ss_.C(j);
      ss_.A(o + 1, j) = bi1 * ss_.C(j);
    }
    ss_.A(o, o) = -s.a1;
    ss_.A(o, o + 1) = 1.0;
    ss_.A(o + 1, o) = -s.a2;
    ss_.A(o + 1, o + 1) = 0.0;
    ss_.B(o) = bi0 * ss_.D;
    ss_.B(o + 1) = bi1 * ss_.D;
    for (int j = 0; j < o; ++j) ss_.C(j) *= s.b0;
    ss_.C(o) = 1.0;
    ss_.C(o + 1) = 0.0;
    ss_.D *= s.b0;
  }
}

std::complex<double> PeakFilter::response(double w) const {
  const std::complex<double> z = std::polar(1.0, w * T_);
  std::complex<double> h = 1.0;
  for (int i = 0; i < n_; ++i) h *= sections_[i].response(z);
  return h;
}

}  // namespace hddservo::controller
