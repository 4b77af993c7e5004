#pragma once
// Stability of the FSSMC sliding surface s(k) = 0 (Zheng, Chen & Tomizuka, sec. 3.2 and 4).
//
// On s = 0 the position error obeys e_1 = s / (Q_f + h2 (2/T)(z-1)/(z+1)), eq. (31), whose poles
// are the roots of the characteristic equation (32), 1 + (1/h2)(T/2)((z+1)/(z-1)) B_d(z)/A_d(z) =
// 0, i.e. of
//   P(z) = (z - 1) A_d(z) + (T / (2 h2)) (z + 1) B_d(z),   degree 2n + 1 (n peaks).
// For the ZOH double integrator of eq. (2), e_1 = (T/2)(z+1)/(z-1) e_2 exactly, so (16) is not an
// approximation and these are exactly the sliding-phase poles of the sampled loop.
// The continuous counterpart, eq. (29): p A(p) + (1/h2) B(p) = 0; Tustin maps its roots one to one.
//
// Roots are computed numerically twice: by Eigen's PolynomialSolver
// (<unsupported/Eigen/Polynomials>, companion matrix) at configure time, and by an allocation-free
// Aberth-Ehrlich iteration on fixed arrays that can run before a retune inside the real-time
// update. The tests check that they agree.
#include <array>
#include <complex>
#include <string>

#include "common/config.hpp"
#include "controller/peak_filter.hpp"

namespace hddservo::controller {

struct SurfaceRoots {
  int count = 0;  // 2n + 1
  std::array<std::complex<double>, 2 * kMaxPeaks + 1> roots{};
  double worst = 0.0;   // discrete: max |z|; continuous: max Re(p)
  bool stable = false;  // discrete: worst < 1; continuous: worst < 0
};

// Roots of eq. (32) for the filter as designed and surface gain h2 > 0 [s]. Allocation-free.
SurfaceRoots sliding_surface_roots(const PeakFilter& filter, double h2) noexcept;
// The same roots by Eigen's PolynomialSolver (companion-matrix eigenvalues; allocates): the
// configure-time check and the tests' cross-check of the allocation-free Aberth iteration above.
SurfaceRoots sliding_surface_roots_reference(const PeakFilter& filter, double h2);
// Roots of eq. (29) for continuous peaks (20)/(27), h2 > 0 [s].
SurfaceRoots sliding_surface_roots_continuous(const PeakSpec* peaks, int n, double h2) noexcept;

// "unstable sliding surface (eq. 32): roots with |z| >= 1: ...; h2 = ..., peaks: 900 Hz (a = 0.03,
// b = 3), ..."
std::string describe_unstable_surface(const PeakFilter& filter, double h2, const SurfaceRoots& r);
// Configure-time refusal: throws ConfigError at `where` (the controller YAML) listing the offending
// roots and the parameters when the surface is not stable.
void require_stable_surface(const PeakFilter& filter, double h2, const Config& where);

}  // namespace hddservo::controller
