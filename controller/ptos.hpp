#pragma once
// Proximate time-optimal servomechanism (PTOS, Workman 1987), as the CNF paper states it, eqs.
// (45)-(46):
//
//   u = u_max sat( k2 [f(e) - v] / u_max ),   e = r - y,
//   f(e) = (k1 / k2) e                                       for |e| <= y_l,
//        = sgn(e) [ sqrt(2 u_max a alpha |e|) - u_max / k2 ]  for |e| >  y_l,
//
// with v the velocity (estimated by eq. (47)), a the acceleration constant, alpha the discount
// factor and y_l the linear region. The paper's values: a = 6.4013e7 um/(s^2 V), k1 = 0.0178 V/um,
// k2 = 2.997e-5 V s/um, alpha = 0.62, y_l = 168.32 um, u_max = 3 V.
//
// Design for another plant (design_ptos): in the linear region u = k1 e - k2 v closes the rigid
// body y'' = a u into s^2 + a k2 s + a k1, so a chosen linear-region bandwidth w gives k1 = w^2 /
// a. Requiring f and its slope to be continuous at y_l (Workman's conditions) gives
//   k2 = sqrt(2 k1 / (a alpha)),   y_l = u_max / k1,
// (the linear region's damping ratio is then 1 / sqrt(2 alpha)). Check on the paper's numbers: with
// w = sqrt(a k1) = 1067.4 rad/s (169.9 Hz) and alpha = 0.62 these give k2 = 2.9953e-5 and y_l =
// 168.54 um, the printed 2.997e-5 and 168.32 um within 0.06 % and 0.13 % (the paper rounds).
#include "controller/law.hpp"
#include "controller/velocity_estimator.hpp"

namespace hddservo::controller {

struct PtosParams {
  double acceleration_constant = 0.0;  // a [output unit / (s^2 input unit)]
  double k1 = 0.0;                     // [input unit / output unit]
  double k2 = 0.0;                     // [input unit s / output unit]
  double alpha = 0.0;                  // discount factor, (0, 1]
  double linear_region = 0.0;          // y_l [output unit]
  double u_max = 0.0;                  // [input unit]
};

// The paper's parameters (Sec. IV, after eq. (46)).
PtosParams paper_ptos_params();
// Workman's design from a, u_max, the linear-region bandwidth w [rad/s] and the discount factor
// alpha.
PtosParams design_ptos(double acceleration_constant, double u_max, double bandwidth_rad_s,
                       double alpha);

// f(e) of eq. (46) [output unit / s].
double ptos_f(const PtosParams& p, double e) noexcept;
// u of eq. (45) for error e and velocity v [input unit].
double ptos_u(const PtosParams& p, double e, double v) noexcept;

struct PtosLawConfig {
  PtosParams ptos;
  VelocityEstimatorParams estimator;
  double sample_time_s = 0.0;
  double input_limit =
      0.0;  // the plant amplifier's |u| limit, for the estimator's sat(u) [input unit]; 0: none
  int substeps = 1;
};

// Reads a controller YAML with law: ptos and either `gains: {k1, k2, alpha, linear_region}` or
// `design: {bandwidth_hz, discount_factor}`; acceleration_constant optional (measured on the plant
// otherwise), u_max optional (the plant's input_limit otherwise), `estimator:` (eq. (47)).
PtosLawConfig load_ptos(const Config& c, const LawContext& ctx);

class PtosLaw final : public ControlLaw {
 public:
  explicit PtosLaw(const PtosLawConfig& c);
  std::string name() const override { return "ptos"; }
  void reset(double position) override;
  UpdateStatus update(const ControlInput& in, ControlOutput& out) noexcept override;
  // Full-state feedback from ControlInput::state (simulation studies: the paper's true-velocity
  // runs).
  void use_full_state(bool on) { state_.use_full_state(on); }
  const PtosLawConfig& config() const { return c_; }

 private:
  PtosLawConfig c_;
  StateSource state_;
  double u_prev_sat_ = 0.0;
};

}  // namespace hddservo::controller
