#include "controller/pd_lead.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace hddservo::controller {

PdLeadParams load_pd_lead(const Config& c, const LawContext& ctx) {
  const PlantInfo& plant = ctx.plant;
  c.expect_only(
      {"law", "kp", "kd", "ki", "derivative_filter_hz", "design", "observer_pole", "source"});
  PdLeadParams p;
  p.sample_time_s = plant.sample_time_s;
  p.substeps = plant.control_substeps;
  p.input_limit = plant.input_limit;
  const double nyquist = 0.5 / plant.sample_time_s;
  if (auto d = c.find("design")) {
    d->expect_only({"bandwidth_hz", "damping", "acceleration_constant"});
    const double wc =
        2.0 * std::numbers::pi * d->number("bandwidth_hz", Range{0.0, nyquist / 4.0, true});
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
  p.observer_pole = c.number("observer_pole", p.observer_pole, Range{0.0, 1.0, false});
  try {
    p.prediction_acceleration_constant = measured_acceleration_constant(ctx.model);
  } catch (const std::invalid_argument&) {
    p.prediction_acceleration_constant = 0.0;  // not a rigid body at low frequency: no predictions
  }
  return p;
}

PdLeadLaw::PdLeadLaw(const PdLeadParams& p) : p_(p) {
  alpha_ = p_.derivative_filter_hz > 0.0
               ? std::exp(-2.0 * std::numbers::pi * p_.derivative_filter_hz * p_.sample_time_s)
               : 0.0;
  if (p_.prediction_acceleration_constant > 0.0)
    predictor_.emplace(
        NominalErrorModel(p_.sample_time_s, p_.prediction_acceleration_constant, p_.observer_pole));
}

void PdLeadLaw::reset(double position) {
  filter_ = FilterState{};
  if (predictor_) predictor_->reset(position);
}

double PdLeadLaw::applied(double u) const noexcept {
  return p_.input_limit > 0.0 ? std::clamp(u, -p_.input_limit, p_.input_limit) : u;
}

double PdLeadLaw::step(FilterState& s, double e, int64_t periods) const noexcept {
  const double diff =
      s.first ? 0.0 : (e - s.prev_error) / (p_.sample_time_s * static_cast<double>(periods));
  s.first = false;
  s.derivative = alpha_ * s.derivative + (1.0 - alpha_) * diff;
  s.integral += p_.sample_time_s * e;
  s.prev_error = e;
  return p_.kp * e + p_.kd * s.derivative + p_.ki * s.integral;
}

UpdateStatus PdLeadLaw::update(const ControlInput& in, ControlOutput& out) noexcept {
  out.n_u = p_.substeps;
  if (!std::isfinite(in.measured) || !std::isfinite(in.reference.position)) {
    for (int i = 0; i < out.n_u; ++i) out.u[i] = 0.0;
    return UpdateStatus::bad_input;
  }
  // Over a gap the error changed across the periods the plant ran, every one of the gap and the one
  // after it (law.hpp, periods_the_plant_ran): the derivative is the mean change per period over
  // them, (e_k - e_{k-n-1}) / ((n + 1) T), as the velocity estimators of ptos and cnf spread it,
  // not an n + 1 times larger step.
  const int64_t gap_ran = in.skipped > 0 ? periods_the_plant_ran(in.skipped) : 0;
  const double u =
      in.reference.feedforward + step(filter_, in.reference.position - in.measured, gap_ran + 1);
  for (int i = 0; i < out.n_u; ++i) out.u[i] = u;
  out.mode = in.reference.seeking ? LawMode::seek : LawMode::follow;
  out.saturated = p_.input_limit > 0.0 && std::abs(u) > p_.input_limit;
  out.n_ahead = 0;
  if (!std::isfinite(u)) {
    // e.g. a reference and a measurement 1e308 apart: never hand the plant a non-finite input. The
    // filter starts again from this sample (its state holds the overflow), the predictor from this
    // measurement.
    for (int i = 0; i < out.n_u; ++i) out.u[i] = 0.0;
    out.saturated = false;
    filter_ = FilterState{};
    if (predictor_) predictor_->reset(in.measured);
    return UpdateStatus::diverged;
  }
  if (predictor_) {
    // The plant's inputs over the gap (plant_node.hpp): the predictions, then the last one held,
    // for every period of it (law.hpp, ControlInput::skipped). The estimator models the plant, so
    // it is driven with what the amplifier passes.
    predictor_->catch_up(in.skipped);
    predictor_->correct(in.measured);
    predictor_->predict(applied(u));
    if (in.predictions_wanted) predict_ahead(in, out);
    for (int h = 0; h < out.n_ahead; ++h) predictor_->plan(out.u_ahead[h][0]);
  }
  return UpdateStatus::ok;
}

void PdLeadLaw::predict_ahead(const ControlInput& in, ControlOutput& out) const noexcept {
  SmcVelocityEstimator est = *predictor_;  // at k+1 already
  FilterState s = filter_;
  const Reference* r = &in.reference;
  for (int h = 0; h < kMaxAhead; ++h) {
    if (h < in.ahead_count) r = &in.ahead[h];
    const double u = r->feedforward + step(s, r->position - est.position(), 1);
    if (!std::isfinite(u)) return;
    // What the plant would apply: the amplifier's limit bounds every prediction whatever the error.
    const double u_applied = applied(u);
    for (int i = 0; i < out.n_u; ++i) out.u_ahead[h][i] = u_applied;
    out.n_ahead = h + 1;
    est.predict(u_applied);
  }
}

}  // namespace hddservo::controller
