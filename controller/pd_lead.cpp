#include "controller/pd_lead.hpp"

#include <cmath>
#include <numbers>

namespace hddservo::controller {

PdLeadParams load_pd_lead(const Config& c, const PlantInfo& plant) {
  c.expect_only({"law", "kp", "kd", "ki", "derivative_filter_hz", "design", "source"});
  PdLeadParams p;
  p.sample_time_s = plant.sample_time_s;
  p.substeps = plant.control_substeps;
  p.input_limit = plant.input_limit;
  const double nyquist = 0.5 / plant.sample_time_s;
  if (auto d = c.find("design")) {
    d->expect_only({"bandwidth_hz", "damping", "acceleration_constant"});
    const double wc = 2.0 * std::numbers::pi * d->number("bandwidth_hz", Range{0.0, nyquist / 4.0, true});
    const double zeta = d->number("damping", Range::closed(0.1, 2.0));
    const double K = d->number("acceleration_constant", Range::positive());
    p.kp = wc * wc / K;
    p.kd = 2.0 * zeta * wc / K;
  } else {
    p.kp = c.number("kp", Range::non_negative());
    p.kd = c.number("kd", Range::non_negative());
  }
  p.ki = c.number("ki", 0.0, Range::non_negative());
  p.derivative_filter_hz = c.number("derivative_filter_hz", 0.0, Range::closed(0.0, nyquist));
  return p;
}

PdLeadLaw::PdLeadLaw(const PdLeadParams& p) : p_(p) {
  alpha_ = p_.derivative_filter_hz > 0.0 ? std::exp(-2.0 * std::numbers::pi * p_.derivative_filter_hz * p_.sample_time_s)
                                         : 0.0;
}

void PdLeadLaw::reset(double) {
  prev_error_ = derivative_ = integral_ = 0.0;
  first_ = true;
}

UpdateStatus PdLeadLaw::update(const ControlInput& in, ControlOutput& out) noexcept {
  out.n_u = p_.substeps;
  if (!std::isfinite(in.measured) || !std::isfinite(in.reference.position)) {
    for (int i = 0; i < out.n_u; ++i) out.u[i] = 0.0;
    return UpdateStatus::bad_input;
  }
  const double e = in.reference.position - in.measured;
  const double diff = first_ ? 0.0 : (e - prev_error_) / p_.sample_time_s;
  first_ = false;
  derivative_ = alpha_ * derivative_ + (1.0 - alpha_) * diff;
  integral_ += p_.sample_time_s * e;
  prev_error_ = e;
  const double u = in.reference.feedforward + p_.kp * e + p_.kd * derivative_ + p_.ki * integral_;
  for (int i = 0; i < out.n_u; ++i) out.u[i] = u;
  out.mode = in.reference.seeking ? LawMode::seek : LawMode::follow;
  out.saturated = p_.input_limit > 0.0 && std::abs(u) > p_.input_limit;
  return UpdateStatus::ok;
}

}  // namespace hddservo::controller
