#pragma once
// Continuous-to-discrete conversions used by every plant, filter and law design.
#include <complex>
#include <vector>

#include "common/linalg.hpp"

namespace hddservo {

// Zero-order hold, exact: exp([[A, B], [0, 0]] T) = [[Ad, Bd], [0, I]]  (Franklin & Powell, ch. 4).
// Returns Ad = e^{AT}, Bd = int_0^T e^{As} ds B; C and D are carried over unchanged.
DiscreteStateSpace zoh(const ContinuousStateSpace& sys, double T);

// Zero-order hold with a pure input delay tau (0 <= tau), folded into the state.
// With tau = l T + tau', 0 <= tau' < T (l whole samples plus a fraction), the input reaching the
// plant during [kT, (k+1)T) is u_{k-l-1} until kT + tau' and u_{k-l} after it, so
//   x_{k+1} = Ad x_k + B1 u_{k-l-1} + B0 u_{k-l},
//   B0 = int_0^{T-tau'} e^{As} ds B,  B1 = e^{A(T-tau')} int_0^{tau'} e^{As} ds B.
// The past inputs u_{k-1} .. u_{k-m} become extra states (a shift register), m = l + 1 when tau' >
// 0 and m = l when tau' = 0. Franklin, Powell & Workman, "Digital Control of Dynamic Systems",
// sec. 4.3.4.
DiscreteStateSpace zoh_with_input_delay(const ContinuousStateSpace& sys, double T, double tau);

// Frequency response of a continuous system at w [rad/s]: C (jwI - A)^{-1} B + D.
std::complex<double> freqresp(const ContinuousStateSpace& sys, double w);
// Frequency response of a discrete system at w [rad/s]: C (e^{jwT} I - A)^{-1} B + D.
std::complex<double> freqresp(const DiscreteStateSpace& sys, double w);

// Transfer function b(s)/a(s) or b(z)/a(z); coefficients in descending powers.
struct TransferFunction {
  std::vector<double> num;
  std::vector<double> den;
};

// Tustin (bilinear) transform s = (2/T) (z - 1)/(z + 1) of b(s)/a(s); result normalised so den[0]
// = 1. Optional prewarping at wp [rad/s] (0: none) replaces 2/T by wp / tan(wp T / 2), so that the
// discrete response equals the continuous one exactly at wp.
TransferFunction tustin(const TransferFunction& continuous, double T, double prewarp_rad_s = 0.0);

// Evaluate b(x)/a(x) at a complex point.
std::complex<double> evaluate(const TransferFunction& tf, std::complex<double> x);

// Controllable-canonical realisation of a proper discrete transfer function b(z)/a(z).
DiscreteStateSpace realize(const TransferFunction& discrete, double T);

}  // namespace hddservo
