// PD/lead (controller/pd_lead.hpp) as a law plugin (controller/law_plugin_api.hpp): the same
// recursion and the same control-ahead predictions, written with the same operations in the same
// order, so that `law: plugin` with this library equals `law: pd_lead` bit for bit
// (tests/scenario/law_plugin_test.cpp).
//
//   e_k = r_k - y_k,  d_k = a d_{k-1} + (1 - a)(e_k - e_{k-1}) / T,  a = exp(-2 pi f_d T),  i_k =
//   i_{k-1} + T e_k u_k = u_ff,k + kp e_k + kd d_k + ki i_k [input unit]
// Gains: params kp, kd, or bandwidth_hz, damping, acceleration_constant (kp = w_c^2 / K, kd = 2
// zeta w_c / K). Predictions: a current estimator on the plant's rigid body
// (Context::acceleration_constant a), double pole at observer_pole p: l1 = 1 - p^2, l2 = (1 - p)^2
// / T; predict pos += T vel + (T^2 a / 2) u, vel += T a u.
#include <cmath>
#include <numbers>

#include "controller/law_plugin_api.hpp"

namespace {

using namespace hddservo::law_plugin;

class PdLeadPlugin final : public LawPlugin {
 public:
  std::string configure(const Params& p, const Context& ctx) override {
    for (int i = 0; i < p.count; ++i) {
      const std::string n = p.names[i];
      if (n != "kp" && n != "kd" && n != "ki" && n != "derivative_filter_hz" &&
          n != "observer_pole" && n != "bandwidth_hz" && n != "damping" &&
          n != "acceleration_constant")
        return "unknown parameter \"" + n +
               "\" (expected kp, kd or bandwidth_hz, damping, acceleration_constant; ki, "
               "derivative_filter_hz, observer_pole)";
    }
    T_ = ctx.sample_time_s;
    n_u_ = ctx.substeps;
    limit_ = ctx.input_limit;
    const double nyquist = 0.5 / T_;
    if (p.has("bandwidth_hz")) {
      const double f = p.get("bandwidth_hz", 0.0), zeta = p.get("damping", -1.0),
                   K = p.get("acceleration_constant", 0.0);
      if (!(f > 0.0 && f <= nyquist / 4.0)) return "bandwidth_hz: expected (0, Nyquist / 4]";
      if (!(zeta >= 0.1 && zeta <= 2.0))
        return "damping: expected [0.1, 2] (needed with bandwidth_hz)";
      if (!(K > 0.0)) return "acceleration_constant: expected > 0 (needed with bandwidth_hz)";
      const double wc = 2.0 * std::numbers::pi * f;
      kp_ = wc * wc / K;
      kd_ = 2.0 * zeta * wc / K;
    } else {
      if (!p.has("kp") || !p.has("kd"))
        return "expected kp and kd, or bandwidth_hz, damping and acceleration_constant";
      kp_ = p.get("kp", 0.0);
      kd_ = p.get("kd", 0.0);
      if (!(kp_ >= 0.0)) return "kp: expected >= 0";
      if (!(kd_ >= 0.0)) return "kd: expected >= 0";
    }
    ki_ = p.get("ki", 0.0);
    if (!(ki_ >= 0.0)) return "ki: expected >= 0";
    const double fd = p.get("derivative_filter_hz", 0.0);
    if (!(fd >= 0.0 && fd <= nyquist)) return "derivative_filter_hz: expected [0, Nyquist]";
    alpha_ = fd > 0.0 ? std::exp(-2.0 * std::numbers::pi * fd * T_) : 0.0;
    const double z = p.get("observer_pole", 0.5);
    if (!(z >= 0.0 && z <= 1.0)) return "observer_pole: expected [0, 1]";
    predict_ = ctx.acceleration_constant > 0.0;
    B1_ = T_ * T_ * ctx.acceleration_constant / 2.0;
    B2_ = T_ * ctx.acceleration_constant;
    l1_ = 1.0 - z * z;
    l2_ = (1.0 - z) * (1.0 - z) / T_;
    return "";
  }

  void reset(double position) override {
    filter_ = Filter{};
    est_ = Estimator{position, 0.0, 0.0};
    n_planned_ = 0;
  }

  Status update(const Input& in, ControlOutput& out) noexcept override {
    out.n_u = n_u_;
    if (!std::isfinite(in.measured) || !std::isfinite(in.reference.position)) {
      for (int i = 0; i < out.n_u; ++i) out.u[i] = 0.0;
      return Status::bad_input;
    }
    // Over a gap the error changed across the periods the plant ran, one more than it ran through
    // the gap: the derivative is the mean change per period over them (as controller/law.hpp's
    // periods_the_plant_ran counts them).
    const int64_t gap_ran = in.skipped > 0 ? periods_ran(in.skipped) : 0;
    const double u =
        in.reference.feedforward + step(filter_, in.reference.position - in.measured, gap_ran + 1);
    for (int i = 0; i < out.n_u; ++i) out.u[i] = u;
    out.mode = in.reference.seeking ? LawMode::seek : LawMode::follow;
    out.saturated = limit_ > 0.0 && std::abs(u) > limit_;
    out.n_ahead = 0;
    if (!std::isfinite(u)) {
      for (int i = 0; i < out.n_u; ++i) out.u[i] = 0.0;
      out.saturated = false;
      filter_ = Filter{};
      reset_estimator(in.measured);
      return Status::diverged;
    }
    if (predict_) {
      catch_up(in.skipped);
      correct(est_, in.measured);
      predict(est_, applied(u));
      if (in.predictions_wanted) predict_ahead(in, out);
      for (int h = 0; h < out.n_ahead; ++h)
        if (n_planned_ < kMaxAhead) planned_[n_planned_++] = out.u_ahead[h][0];
    }
    return Status::ok;
  }

 private:
  struct Filter {
    double prev_error = 0.0, derivative = 0.0, integral = 0.0;
    bool first = true;
  };
  struct Estimator {
    double pos = 0.0, vel = 0.0, last_u = 0.0;
  };

  // e_k `periods` sample periods after e_{k-1} (1 but across a gap).
  double step(Filter& s, double e, int64_t periods) const noexcept {
    const double diff = s.first ? 0.0 : (e - s.prev_error) / (T_ * static_cast<double>(periods));
    s.first = false;
    s.derivative = alpha_ * s.derivative + (1.0 - alpha_) * diff;
    s.integral += T_ * e;
    s.prev_error = e;
    return kp_ * e + kd_ * s.derivative + ki_ * s.integral;
  }
  void correct(Estimator& e, double measured) const noexcept {
    const double r = measured - e.pos;
    e.pos += l1_ * r;
    e.vel += l2_ * r;
  }
  void predict(Estimator& e, double u) const noexcept {
    e.pos += T_ * e.vel + B1_ * u;
    e.vel += B2_ * u;
    e.last_u = u;
  }
  void reset_estimator(double position) noexcept {
    est_ = Estimator{position, 0.0, 0.0};
    n_planned_ = 0;
  }
  // u as the plant applies it: clamped to the amplifier's limit (none when 0) [input unit].
  double applied(double u) const noexcept {
    return limit_ > 0.0 ? (u < -limit_ ? -limit_ : u > limit_ ? limit_ : u) : u;
  }
  // The periods the plant ran through a gap of `skipped` samples: every one (the predictions, then
  // the last input held), at most 256 (controller/law.hpp, periods_the_plant_ran).
  static int64_t periods_ran(int64_t skipped) noexcept { return skipped < 256 ? skipped : 256; }
  // Through a gap: the predictions sent, then the last of them held (u_k held if none), for the
  // periods the plant ran.
  void catch_up(int64_t skipped) noexcept {
    const int64_t n = periods_ran(skipped);
    for (int64_t i = 0; i < n; ++i) {
      const double u =
          n_planned_ == 0 ? est_.last_u : planned_[i < n_planned_ ? i : n_planned_ - 1];
      predict(est_, u);
    }
    n_planned_ = 0;
  }
  void predict_ahead(const Input& in, ControlOutput& out) const noexcept {
    Estimator est = est_;
    Filter s = filter_;
    const hddservo::Reference* r = &in.reference;
    for (int h = 0; h < kMaxAhead; ++h) {
      if (h < in.ahead_count) r = &in.ahead[h];
      const double u = r->feedforward + step(s, r->position - est.pos, 1);
      if (!std::isfinite(u)) return;
      // What the plant would apply: the amplifier's limit bounds every prediction.
      const double u_applied = applied(u);
      for (int i = 0; i < out.n_u; ++i) out.u_ahead[h][i] = u_applied;
      out.n_ahead = h + 1;
      predict(est, u_applied);
    }
  }

  double T_ = 0.0, kp_ = 0.0, kd_ = 0.0, ki_ = 0.0, alpha_ = 0.0, limit_ = 0.0;
  int n_u_ = 1;
  bool predict_ = false;
  double B1_ = 0.0, B2_ = 0.0, l1_ = 0.0, l2_ = 0.0;
  Filter filter_;
  Estimator est_;
  double planned_[kMaxAhead] = {};
  int n_planned_ = 0;
};

}  // namespace

HDDSERVO_LAW_PLUGIN(PdLeadPlugin, "pd_lead_plugin")
