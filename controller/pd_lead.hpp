#pragma once
// The skeleton's tracking law: PD with a first-order filtered derivative, plus the reference
// feed-forward (a 2-DOF structure with a unity prefilter).
//
//   e_k   = r_k - y_k                                   [output unit]
//   d_k   = a d_{k-1} + (1 - a) (e_k - e_{k-1}) / T,    a = exp(-2 pi f_d T)   (derivative,
//   filtered) i_k   = i_{k-1} + T e_k                              (optional integral) u_k   =
//   u_ff,k + kp e_k + kd d_k + ki i_k            [input unit]
//
// Gains come from YAML directly or from a bandwidth design on the plant's acceleration constant
// K [output unit / s^2 per input unit]: kp = w_c^2 / K, kd = 2 zeta w_c / K (a double integrator
// closed with these has the characteristic polynomial s^2 + 2 zeta w_c s + w_c^2).
//
// Control-ahead (law.hpp): the law itself needs no state estimate, but its predictions u_{k+1..k+H}
// need the measurements y_{k+1..k+H} it would see. A current estimator on the plant's rigid body
// (smc.hpp's NominalErrorModel, acceleration constant measured on the plant's design model, double
// pole at `observer_pole`) follows the loop: corrected with y_k, predicted with u_k. The
// predictions run the PD recursion above on copies of its state with y_{k+h} = the estimator's
// position, open loop, and the references streamed ahead (the last held). A drive's compensator
// bridges a missed servo sector the same way; the plant applies them when a control is late
// (plant_node.hpp), instead of holding u_k. The predictions and the estimator's inputs are clamped
// to the amplifier's limit (+-input_limit): what the plant applies, so a prediction never exceeds
// what the actuator can do. Over a gap of s skipped samples the estimator is run on with what the
// plant applied, for every period it ran (law.hpp, periods_the_plant_ran: all s, at most
// kMaxCatchUp): the predictions sent with the last answer, the last of them held past their horizon
// (u_k held if none were sent). The derivative over the gap is the error's mean change per period
// the plant ran.
#include <optional>

#include "controller/law.hpp"
#include "controller/smc.hpp"

namespace hddservo::controller {

struct PdLeadParams {
  double kp = 0.0;                    // [input unit / output unit]
  double kd = 0.0;                    // [input unit s / output unit]
  double ki = 0.0;                    // [input unit / (output unit s)]
  double derivative_filter_hz = 0.0;  // 0: unfiltered difference
  double input_limit = 0.0;           // for the `saturated` flag only [input unit]
  double sample_time_s = 0.0;
  int substeps = 1;
  // The predictor's rigid body [output unit / (s^2 input unit)]; 0: no control-ahead predictions
  // (the plant is not a double integrator at low frequency).
  double prediction_acceleration_constant = 0.0;
  double observer_pole = 0.5;  // the predictor's estimator double pole, z in [0, 1)
};

// Keys: law, kp, kd (or design: {bandwidth_hz, damping, acceleration_constant}), ki,
// derivative_filter_hz, observer_pole, source.
PdLeadParams load_pd_lead(const Config& c, const LawContext& ctx);

class PdLeadLaw final : public ControlLaw {
 public:
  explicit PdLeadLaw(const PdLeadParams& p);
  std::string name() const override { return "pd_lead"; }
  void reset(double position) override;
  UpdateStatus update(const ControlInput& in, ControlOutput& out) noexcept override;
  const PdLeadParams& params() const { return p_; }

 private:
  // The PD recursion's state: e_{k-1}, d_k, i_k.
  struct FilterState {
    double prev_error = 0.0, derivative = 0.0, integral = 0.0;
    bool first = true;
  };
  // One step of the recursion for error e_k = r_k - y_k, `periods` sample periods after e_{k-1} (1
  // but across a gap); returns u_k without the feed-forward.
  double step(FilterState& s, double error, int64_t periods) const noexcept;
  // u as the plant applies it: clamped to +-input_limit (the amplifier; no limit when 0) [input
  // unit].
  double applied(double u) const noexcept;
  // Fills out.u_ahead / n_ahead after update() has computed u_k (and predicted the estimator to
  // k+1).
  void predict_ahead(const ControlInput& in, ControlOutput& out) const noexcept;

  PdLeadParams p_;
  double alpha_ = 0.0;
  FilterState filter_;
  // Present when predictions are made; it keeps u_k and the predictions sent with it as its plan
  // for a gap.
  std::optional<SmcVelocityEstimator> predictor_;
};

}  // namespace hddservo::controller
