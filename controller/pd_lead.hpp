#pragma once
// The skeleton's tracking law: PD with a first-order filtered derivative, plus the reference
// feed-forward (a 2-DOF structure with a unity prefilter).
//
//   e_k   = r_k - y_k                                   [output unit]
//   d_k   = a d_{k-1} + (1 - a) (e_k - e_{k-1}) / T,    a = exp(-2 pi f_d T)   (derivative, filtered)
//   i_k   = i_{k-1} + T e_k                              (optional integral)
//   u_k   = u_ff,k + kp e_k + kd d_k + ki i_k            [input unit]
//
// Gains come from YAML directly or from a bandwidth design on the plant's acceleration constant
// K [output unit / s^2 per input unit]: kp = w_c^2 / K, kd = 2 zeta w_c / K (a double integrator
// closed with these has the characteristic polynomial s^2 + 2 zeta w_c s + w_c^2).
#include "controller/law.hpp"

namespace hddservo::controller {

struct PdLeadParams {
  double kp = 0.0;                     // [input unit / output unit]
  double kd = 0.0;                     // [input unit s / output unit]
  double ki = 0.0;                     // [input unit / (output unit s)]
  double derivative_filter_hz = 0.0;   // 0: unfiltered difference
  double input_limit = 0.0;            // for the `saturated` flag only [input unit]
  double sample_time_s = 0.0;
  int substeps = 1;
};

PdLeadParams load_pd_lead(const Config& c, const PlantInfo& plant);

class PdLeadLaw final : public ControlLaw {
 public:
  explicit PdLeadLaw(const PdLeadParams& p);
  std::string name() const override { return "pd_lead"; }
  void reset(double position) override;
  UpdateStatus update(const ControlInput& in, ControlOutput& out) noexcept override;
  const PdLeadParams& params() const { return p_; }

 private:
  PdLeadParams p_;
  double alpha_ = 0.0;
  double prev_error_ = 0.0, derivative_ = 0.0, integral_ = 0.0;
  bool first_ = true;
};

}  // namespace hddservo::controller
