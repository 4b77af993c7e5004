#include "common/plant_design.hpp"

#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

#include "common/discretize.hpp"

namespace hddservo {
namespace {

// |G(e^{jwT})| |e^{jwT} - 1|^2 / T^2: the acceleration constant a of G = a T^2 / (z - 1)^2 (ZOH
// double integrator, up to its numerator's (z + 1) / 2, which is 1 at low frequency).
double acceleration_at(const DiscreteStateSpace& d, double w) {
  const double T = d.sample_time_s;
  const std::complex<double> z = std::exp(std::complex<double>(0.0, w * T));
  return std::abs(freqresp(d, w)) * std::norm(z - 1.0) / (T * T);
}

}  // namespace

double measured_acceleration_constant(const DiscreteStateSpace& d) {
  const double w = 2.0 * std::numbers::pi / d.sample_time_s * 1e-4;
  const double a1 = acceleration_at(d, w), a2 = acceleration_at(d, 2.0 * w);
  if (!std::isfinite(a1) || !(a1 > 0.0) || std::abs(a2 / a1 - 1.0) > 0.01)
    throw std::invalid_argument(
        "the plant's low-frequency response is not a rigid body a/s^2 (give "
        "acceleration_constant)");
  return a1;
}

}  // namespace hddservo
