#pragma once
// Peak filters that shape the FSSMC sliding surface (Zheng, Chen & Tomizuka, sec. 4).
//
// Single peak, continuous, eq. (20):
//   Q(p) = (p^2 + 2 b w_d p + w_d^2) / (p^2 + 2 a w_d p + w_d^2),   0 < a < b,
// unity at DC and at high frequency, gain b/a at w_d (|Q(j w_d)| = 2 b w_d^2 / (2 a w_d^2)).
// Multi peak, eq. (27): the product of n such sections.
//
// Phase-rotated peak (beyond the paper; phase_deg = 0 is exactly (20)). Eq. (20) is unity plus a
// resonant part, Q = 1 + 2 (b - a) w_d p / (p^2 + 2 a w_d p + w_d^2), which is real (b/a - 1) at
// w_d. Rotating the resonant part's numerator by psi = phase_deg,
//   Q(p) = 1 + 2 (b - a) w_d (p cos(psi) - w_d sin(psi)) / (p^2 + 2 a w_d p + w_d^2)
//        = (p^2 + 2 w_d (a + (b - a) cos(psi)) p + w_d^2 (1 - 2 (b - a) sin(psi))) / (p^2 + 2 a w_d
//        p + w_d^2),
// gives Q(j w_d) = 1 + (b/a - 1) e^{j psi}, and Q -> 1 far above w_d (Q(0) = 1 - 2 (b - a)
// sin(psi)). Why: a peak above the loop crossover, where the loop phase is past -180 deg, adds loop
// gain that points towards the critical point and raises the PES there; psi turns it away (see
// experiments/fssmc_experiment).
//
// Discrete by Tustin p = (2/T)(z - 1)/(z + 1), eq. (26) (psi = 0; otherwise b -> a + (b - a)
// cos(psi) and the last term of B_d is scaled by 1 - 2 (b - a) sin(psi)):
//   B_d(z) = 4 (z-1)^2 + 4 T b w_d (z-1)(z+1) + T^2 w_d^2 (z+1)^2
//   A_d(z) = 4 (z-1)^2 + 4 T a w_d (z-1)(z+1) + T^2 w_d^2 (z+1)^2
// (eq. (26) is B(p)/A(p) multiplied through by T^2 (z+1)^2). Eq. (30) of the extracted text is
// garbled (the A_di term repeats "2 T a w_di (z-1)(z+1)"); we read it as (26) applied to each
// section,
//   Q(z) = prod_i B_di(z)/A_di(z),  B_di, A_di as in (26) with w_d -> w_di,
// which is what Tustin of (27) gives since the bilinear map of a product is the product of the
// maps.
//
// Optional prewarping (not in the paper; default off): w_d in (26) is replaced by (2/T) tan(w_d
// T/2) so the discrete peak lands exactly on w_d instead of at (2/T) atan(w_d T/2).
//
// Everything here is allocation-free (fixed capacity kMaxPeaks), so a retune can run inside
// update().
#include <array>
#include <complex>

#include "common/linalg.hpp"

namespace hddservo::controller {

inline constexpr int kMaxPeaks = 6;

struct PeakSpec {
  double frequency_hz = 0.0;  // w_d / (2 pi) [Hz]
  double a = 0.03;            // pole damping, 0 < a
  double b = 3.0;             // zero damping, a < b
  double phase_deg = 0.0;     // phase of the resonant part at w_d [deg]; 0 is the paper's (20)
};

// One second-order section, normalised: H(z) = (b0 z^2 + b1 z + b2) / (z^2 + a1 z + a2).
struct Biquad {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0, a1 = 0.0, a2 = 0.0;
  std::complex<double> response(std::complex<double> z) const {
    return (b0 * z * z + b1 * z + b2) / (z * z + a1 * z + a2);
  }
};

// Eq. (20) at p = j w [rad/s].
std::complex<double> peak_response_continuous(const PeakSpec& peak, double w_rad_s);
// Eq. (26), normalised by the leading coefficient of A_d. `prewarp`: see above.
Biquad tustin_peak(const PeakSpec& peak, double T, bool prewarp) noexcept;

// The multi-peak filter (27)/(30) as a cascade of sections, with its state-space realization (4):
//   e_w(k+1) = A_w e_w(k) + B_w e_1(k),   Q_f{e_1}(k) = C_w e_w(k) + D_w e_1(k).
// With no peaks Q_f = 1 (D_w = 1, empty state): FSSMC reduces to SMC.
class PeakFilter {
 public:
  PeakFilter() { design(nullptr, 0, 1.0, false); }
  // Allocation-free; peaks beyond kMaxPeaks are ignored (the loaders refuse them first).
  void design(const PeakSpec* peaks, int n, double T, bool prewarp) noexcept;

  int peaks() const { return n_; }
  int order() const { return 2 * n_; }
  const PeakSpec& peak(int i) const { return peaks_[i]; }
  const Biquad& section(int i) const { return sections_[i]; }
  double sample_time_s() const { return T_; }
  bool prewarp() const { return prewarp_; }
  // (A_w, B_w, C_w, D_w) of eq. (4); each section in transposed direct form II, sections in series.
  const DiscreteStateSpace& realization() const { return ss_; }
  // Q_f(e^{j w T}) from the sections.
  std::complex<double> response(double w_rad_s) const;
  // B_d(z) and A_d(z) of eq. (30) (normalised so A_d is monic), descending powers, degree 2n.
  // Returned through fixed arrays: coefficient i multiplies z^(2n - i).
  const std::array<double, 2 * kMaxPeaks + 1>& numerator() const { return num_; }
  const std::array<double, 2 * kMaxPeaks + 1>& denominator() const { return den_; }

 private:
  int n_ = 0;
  double T_ = 1.0;
  bool prewarp_ = false;
  std::array<PeakSpec, kMaxPeaks> peaks_{};
  std::array<Biquad, kMaxPeaks> sections_{};
  std::array<double, 2 * kMaxPeaks + 1> num_{}, den_{};
  DiscreteStateSpace ss_;
};

}  // namespace hddservo::controller
