#pragma once
// The velocity estimator of the CNF paper, its eq. (47), used by both PTOS and CNF (only the
// position is measured):
//
//   v^(z) = 5121 / (z - 0.6) sat(u) + 4000 (z - 1) / (z - 0.6) y,
//   i.e.  v^_k = p v^_{k-1} + b_u sat(u_{k-1}) + L (y_k - y_{k-1}),   p = 0.6, b_u = 5121, L =
//   4000.
//
// How we read the printed numbers: (47) is the reduced-order (Luenberger) observer of the rigid
// body y_{k+1} = y_k + T v_k + a T^2/2 u_k, v_{k+1} = v_k + a T u_k with observer gain L:
//   v^_{k+1} = v^_k + a T u_k + L (y_{k+1} - y_k - T v^_k - a T^2/2 u_k)
//            = (1 - L T) v^_k + L (y_{k+1} - y_k) + a T (1 - L T / 2) u_k,
// so p = 1 - L T and b_u = a T (1 + p) / 2. With a = 6.4013e7 um/(s^2 V), T = 1e-4 s and p = 0.6
// this gives L = 4000 1/s and b_u = 5121.04 um/(s V): the paper's coefficients. For another plant
// we derive L and b_u from its acceleration constant and a chosen pole p (p = 0: dead-beat, exact
// on the rigid body in one step).
//
// Current lag (beyond the paper). On a voltage-driven VCM (vcm_emf) the acceleration follows the
// coil current, which lags the voltage: L di/dt + R i = u, tau = L / R. In voltage units the rigid
// body is driven by u_f = R i, tau u_f' = u - u_f. Under ZOH over [k, k+1] with u_f(k) known (the
// exact discretisation of the rigid body plus lag, phi = e^{-T / tau}):
//   u_f(k+1) = phi u_f(k) + (1 - phi) u_k
//   v(k+1)   = v_k + a [T u_k + tau (1 - phi) (u_f(k) - u_k)]
//   y(k+1)   = y_k + T v_k + a [T^2/2 u_k + tau (T - tau (1 - phi)) (u_f(k) - u_k)]
// The same observer as above on this model adds one term,
//   v^_{k+1} = p v^_k + b_u u_k + b_f (u_f(k) - u_k) + L (y_{k+1} - y_k),
//   b_f = a tau [(1 - phi) - L (T - tau (1 - phi))]   [output unit / (s input unit)],
// with u_f run open loop from the input (the estimator starts at rest, u_f = 0). tau = 0 gives b_f
// = 0: (47). With the pole 0 the estimate is exact on the rigid body with lag (a test checks it on
// vcm_emf without back-EMF). The estimator neglects the back-EMF (the current is (u - Ke w) /
// R): 1.4 V at 1.5 m/s on vcm_emf, a slowly varying input error that the observer's correction
// absorbs.
//
// StateSource wraps it: the laws see (y, v) either from the measurement and this estimator, or, in
// simulation only, from a full-state measurement the caller supplies in the law's input
// ("full-state feedback", the ideal the estimator approximates). The law never holds a handle on
// the plant.
#include "common/plant_design.hpp"
#include "controller/law.hpp"

namespace hddservo::controller {

struct VelocityEstimatorParams {
  double pole = 0.6;           // p, in [0, 1)
  double position_gain = 0.0;  // L [1/s]
  double input_gain = 0.0;     // b_u [output unit / (s input unit)]
  double input_lag_s = 0.0;  // tau of the input-to-acceleration lag [s]; 0: none (the paper's (47))
  double lag_pole = 0.0;     // phi = e^{-T / tau} (0 when tau = 0)
  double lag_gain = 0.0;     // b_f [output unit / (s input unit)]
};

// L = (1 - p) / T, b_u = a T (1 + p) / 2, for acceleration constant a [output unit / (s^2 input
// unit)]; with input_lag_s = tau > 0 also phi and b_f (above).
VelocityEstimatorParams design_velocity_estimator(double acceleration_constant,
                                                  double sample_time_s, double pole,
                                                  double input_lag_s = 0.0);

// Reads an `estimator:` mapping { pole, position_gain, input_gain, input_lag_s } (gains optional:
// derived from the pole; input_lag_s default 0).
VelocityEstimatorParams load_velocity_estimator(const std::optional<Config>& c,
                                                double acceleration_constant, double sample_time_s);

class VelocityEstimator {
 public:
  VelocityEstimator() = default;
  explicit VelocityEstimator(const VelocityEstimatorParams& p) : p_(p) {}
  // Head at rest at y.
  void reset(double y) noexcept {
    v_ = 0.0;
    u_lag_ = 0.0;
    y_prev_ = y;
  }
  // v^_k from y_k and the saturated input applied over [k-1, k]. Real-time safe. After `skipped`
  // samples without an update (law.hpp, ControlInput::skipped) the position change y_k - y_prev
  // spans skipped + 1 periods: its per-period mean enters the estimate.
  double update(double y, double u_prev_saturated, int64_t skipped = 0) noexcept {
    if (skipped > 0) y_prev_ = y - (y - y_prev_) / static_cast<double>(skipped + 1);
    v_ = p_.pole * v_ + p_.input_gain * u_prev_saturated + p_.position_gain * (y - y_prev_);
    if (p_.input_lag_s > 0.0) {
      v_ += p_.lag_gain * (u_lag_ - u_prev_saturated);
      u_lag_ = p_.lag_pole * u_lag_ + (1.0 - p_.lag_pole) * u_prev_saturated;
    }
    y_prev_ = y;
    return v_;
  }
  double velocity() const noexcept { return v_; }
  const VelocityEstimatorParams& params() const { return p_; }

 private:
  VelocityEstimatorParams p_;
  double v_ = 0.0;
  double u_lag_ = 0.0;  // u_f(k): the lagged input at the start of the interval [input unit]
  double y_prev_ = 0.0;
};

// Position and velocity for a state-feedback law: y_k and the estimator's v^_k, or, when configured
// for full-state feedback (simulation studies), the state measurement the caller puts in the law's
// input.
class StateSource {
 public:
  StateSource() = default;
  explicit StateSource(const VelocityEstimatorParams& p) : estimator_(p) {}
  // Full-state feedback: take y and v from ControlInput::state when one is given. The estimator
  // keeps running either way, so switching back finds it converged.
  void use_full_state(bool on) { full_state_ = on; }
  bool full_state() const { return full_state_; }
  void reset(double y) noexcept { estimator_.reset(y); }
  void update(double y_measured, double u_prev_saturated, const StateMeasurement* state,
              int64_t skipped, double& y, double& v) noexcept {
    const double v_est = estimator_.update(y_measured, u_prev_saturated, skipped);
    if (full_state_ && state != nullptr) {
      y = state->position;
      v = state->velocity;
    } else {
      y = y_measured;
      v = v_est;
    }
  }
  const VelocityEstimator& estimator() const { return estimator_; }

 private:
  VelocityEstimator estimator_;
  bool full_state_ = false;
};

// common/plant_design.hpp: the acceleration constant a of a plant's rigid-body low-frequency
// response.
using hddservo::measured_acceleration_constant;

// The saturated rigid body PTOS and CNF are designed on: y'' = a u, |u| <= u_max.
struct SaturatedRigidBody {
  double acceleration_constant = 0.0;  // a [output unit / s^2 per input unit]
  double u_max = 0.0;                  // [input unit]
};
// `acceleration_constant` from the law's YAML, else measured from the plant's linear model (throws
// ConfigError at `c` if the plant is not a rigid body at low frequency).
double load_acceleration_constant(const Config& c, const PlantDesignModel& model);
// The same acceleration constant; `u_max` from
// the YAML, else the plant's input_limit (required in the YAML when the plant has none).
SaturatedRigidBody load_saturated_rigid_body(const Config& c, const PlantDesignModel& model,
                                             const PlantInfo& plant);

}  // namespace hddservo::controller
