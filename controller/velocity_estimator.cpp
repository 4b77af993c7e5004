#include "controller/velocity_estimator.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "common/discretize.hpp"

namespace hddservo::controller {

namespace {
// b_f = a tau [(1 - phi) - L (T - tau (1 - phi))] (header), for the observer gain L [1/s].
double lag_gain(double a, double T, double tau, double phi, double L) {
  const double g = 1.0 - phi;
  return a * tau * (g - L * (T - tau * g));
}
}  // namespace

VelocityEstimatorParams design_velocity_estimator(double a, double T, double pole, double tau) {
  if (!(pole >= 0.0 && pole < 1.0)) throw std::invalid_argument("estimator pole must be in [0, 1)");
  if (!(tau >= 0.0)) throw std::invalid_argument("estimator input lag must be >= 0");
  VelocityEstimatorParams p;
  p.pole = pole;
  p.position_gain = (1.0 - pole) / T;         // L = (1 - p) / T
  p.input_gain = a * T * (1.0 + pole) / 2.0;  // b_u = a T (1 - L T / 2) = a T (1 + p) / 2
  if (tau > 0.0) {
    p.input_lag_s = tau;
    p.lag_pole = std::exp(-T / tau);  // phi
    p.lag_gain = lag_gain(a, T, tau, p.lag_pole, p.position_gain);
  }
  return p;
}

VelocityEstimatorParams load_velocity_estimator(const std::optional<Config>& c, double a,
                                                double T) {
  if (!c) return design_velocity_estimator(a, T, 0.6);
  c->expect_only({"pole", "position_gain", "input_gain", "input_lag_s"});
  const double pole = c->number("pole", 0.6, Range{0.0, 0.999});
  VelocityEstimatorParams p =
      design_velocity_estimator(a, T, pole, c->number("input_lag_s", 0.0, Range::non_negative()));
  // The paper prints rounded coefficients (4000, 5121); they may be given to use them exactly.
  p.position_gain = c->number("position_gain", p.position_gain, Range::positive());
  p.input_gain = c->number("input_gain", p.input_gain, Range::non_negative());
  if (p.input_lag_s > 0.0) p.lag_gain = lag_gain(a, T, p.input_lag_s, p.lag_pole, p.position_gain);
  return p;
}

double load_acceleration_constant(const Config& c, const PlantDesignModel& model) {
  if (c.has("acceleration_constant")) return c.number("acceleration_constant", Range::positive());
  try {
    return measured_acceleration_constant(model);
  } catch (const std::invalid_argument& e) {
    c.fail(e.what());
  }
}

SaturatedRigidBody load_saturated_rigid_body(const Config& c, const PlantDesignModel& model,
                                             const PlantInfo& plant) {
  SaturatedRigidBody r;
  r.acceleration_constant = load_acceleration_constant(c, model);
  r.u_max = c.has("u_max") || !(plant.input_limit > 0.0) ? c.number("u_max", Range::positive())
                                                         : plant.input_limit;
  return r;
}

}  // namespace hddservo::controller
