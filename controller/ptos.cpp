#include "controller/ptos.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace hddservo::controller {

PtosParams paper_ptos_params() {
  PtosParams p;
  p.acceleration_constant = 6.4013e7;
  p.k1 = 0.0178;
  p.k2 = 2.997e-5;
  p.alpha = 0.62;
  p.linear_region = 168.32;
  p.u_max = 3.0;
  return p;
}

PtosParams design_ptos(double a, double u_max, double w, double alpha) {
  if (!(a > 0.0 && u_max > 0.0 && w > 0.0 && alpha > 0.0 && alpha <= 1.0))
    throw std::invalid_argument(
        "design_ptos: need a > 0, u_max > 0, bandwidth > 0, alpha in (0, 1]");
  PtosParams p;
  p.acceleration_constant = a;
  p.u_max = u_max;
  p.alpha = alpha;
  p.k1 = w * w / a;                            // s^2 + a k2 s + a k1 with a k1 = w^2
  p.k2 = std::sqrt(2.0 * p.k1 / (a * alpha));  // slope of f continuous at y_l
  p.linear_region = u_max / p.k1;              // value of f continuous at y_l
  return p;
}

double ptos_f(const PtosParams& p, double e) noexcept {
  if (std::abs(e) <= p.linear_region) return p.k1 / p.k2 * e;
  const double s = e > 0.0 ? 1.0 : -1.0;
  return s * (std::sqrt(2.0 * p.u_max * p.acceleration_constant * p.alpha * std::abs(e)) -
              p.u_max / p.k2);
}

double ptos_u(const PtosParams& p, double e, double v) noexcept {
  // u = u_max sat(k2 (f(e) - v) / u_max), eq. (45).
  return p.u_max * std::clamp(p.k2 * (ptos_f(p, e) - v) / p.u_max, -1.0, 1.0);
}

PtosLawConfig load_ptos(const Config& c, const LawContext& ctx) {
  c.expect_only(
      {"law", "acceleration_constant", "u_max", "gains", "design", "estimator", "source"});
  PtosLawConfig out;
  out.sample_time_s = ctx.plant.sample_time_s;
  out.substeps = ctx.plant.control_substeps;
  out.input_limit = ctx.plant.input_limit;
  const SaturatedRigidBody body = load_saturated_rigid_body(c, ctx.model, ctx.plant);
  const double a = body.acceleration_constant;
  const double u_max = body.u_max;
  const bool has_gains = c.has("gains"), has_design = c.has("design");
  if (has_gains == has_design) c.fail("expected exactly one of 'gains' and 'design'");
  if (has_gains) {
    const Config g = c.at("gains");
    g.expect_only({"k1", "k2", "alpha", "linear_region"});
    out.ptos.acceleration_constant = a;
    out.ptos.u_max = u_max;
    out.ptos.k1 = g.number("k1", Range::positive());
    out.ptos.k2 = g.number("k2", Range::positive());
    out.ptos.alpha = g.number("alpha", Range{0.0, 1.0, true});
    out.ptos.linear_region = g.number("linear_region", Range::positive());
  } else {
    const Config d = c.at("design");
    d.expect_only({"bandwidth_hz", "discount_factor"});
    const double nyquist = 0.5 / ctx.plant.sample_time_s;
    const double w =
        2.0 * std::numbers::pi * d.number("bandwidth_hz", Range{0.0, nyquist / 4.0, true});
    out.ptos = design_ptos(a, u_max, w, d.number("discount_factor", Range{0.0, 1.0, true}));
  }
  out.estimator = load_velocity_estimator(c.find("estimator"), a, ctx.plant.sample_time_s);
  return out;
}

PtosLaw::PtosLaw(const PtosLawConfig& c) : c_(c), state_(c.estimator) {}

void PtosLaw::reset(double position) {
  state_.reset(position);
  u_prev_sat_ = 0.0;
}

UpdateStatus PtosLaw::update(const ControlInput& in, ControlOutput& out) noexcept {
  out.n_u = c_.substeps;
  if (!std::isfinite(in.measured) || !std::isfinite(in.reference.target)) {
    for (int i = 0; i < out.n_u; ++i) out.u[i] = 0.0;
    return UpdateStatus::bad_input;
  }
  double y = 0.0, v = 0.0;
  state_.update(in.measured, u_prev_sat_, in.state, in.skipped, y, v);
  // The law plans the motion itself: the error is to the seek's final target (a step reference).
  const double e = in.reference.target - y;
  const double u = ptos_u(c_.ptos, e, v);  // already within +-u_max
  // The estimator needs sat(u) as the amplifier applies it, eq. (47).
  u_prev_sat_ = c_.input_limit > 0.0 ? std::clamp(u, -c_.input_limit, c_.input_limit) : u;
  for (int i = 0; i < out.n_u; ++i) out.u[i] = u;
  out.mode = std::abs(e) > c_.ptos.linear_region ? LawMode::seek : LawMode::follow;
  out.saturated = std::abs(c_.ptos.k2 * (ptos_f(c_.ptos, e) - v)) >= c_.ptos.u_max;
  return UpdateStatus::ok;
}

}  // namespace hddservo::controller
