#pragma once
// Discrete-time sliding mode control for track following (Zheng, Chen & Tomizuka, sec. 2-3, with
// Q_f = 1).
//
// Error dynamics, eq. (2), from the double integrator (1) sampled with ZOH at T:
//   e(k+1) = A e(k) + B (u(k) + d(k)) + B_a v_a(k),  e = [e_1, e_2] = [y - y_r, y' - y_r'] [track,
//   track/s], A = [[1, T], [0, 1]],  B = [T^2 ky kv / 2, T ky kv],  B_a = [1, 0],  |d| <= D [A],
//   |v_a| <= V_a [track].
// Surface s = H e = e_1 + h2 e_2 (h2 > 0 [s]); control law (8) with reaching law (9):
//   u(k) = (H B)^{-1} [ (1 - qT) s(k) - H A e(k) - (eps T + beta) sat(s(k) / phi) ],
//   beta = H B D + H B_a V_a,
// so that s(k+1) = (1 - qT) s(k) - (eps T + gamma(k)) sgn(s(k)) while |s| > phi, and s enters the
// band |s| <= Delta = (eps T + 2 beta) / (1 - qT) of eq. (11) (with sgn; with sat, see
// smc_test.cpp). sgn is replaced by sat(s/phi) (sec. 3.1) against chatter. Inside the boundary
// layer the reaching law is linear, s(k+1) = (1 - qT - (eps T + beta)/phi) s(k) + ...; that pole
// must lie inside the unit circle, which the loader checks.
//
// The paper assumes e_2 is available; the drive measures only y. We estimate e_2 with a current
// estimator on the same nominal model (2) (predict with the applied law output, correct with y_k):
//   xbar(k) = A xhat(k-1) + B u(k-1),   xhat(k) = xbar(k) + L (y(k) - xbar_1(k)),
// estimation error dynamics (A - L C A), C = [1, 0]; for a double pole at z = p (observer_pole):
//   l1 = 1 - p^2,  l2 = (1 - p)^2 / T.
// e_1 is the measured PES y - r; e_2 = xhat_2 - r'.
//
// The law's output u (plus the reference feed-forward) goes through the notch chain (resonance
// suppression, sec. 2.1 "high frequency resonances are usually attenuated by notch filters") once
// per sub-sample Tu = T / n_u, so out.u[i] = N(u) for i = 0..n_u-1.
#include <algorithm>
#include <cmath>
#include <vector>

#include "controller/law.hpp"
#include "controller/notch.hpp"

namespace hddservo::controller {

struct SmcParams {
  double sample_time_s = 3.7879e-5;  // T [s]
  double kv = 951.2;                 // acceleration constant [m/(s^2 A)]
  double ky = 3.937e6;               // position measurement gain [track/m]
  double h2 = 2e-4;                  // surface gain [s]
  double q = 0.1 / 3.7879e-5;        // reaching rate [1/s], 0 < qT < 1
  double epsilon = 1e-4;             // [track/s]: eps T is in track
  double phi = 1.0;                  // boundary layer of sat(s/phi) [track]
  double D = 0.0;                    // bound on the input disturbance |d| [A]
  double Va = 0.0;                   // bound on the audio vibration |v_a| [track]
  double observer_pole = 0.3;        // double pole of the velocity estimator, z in [0, 1)
  std::vector<NotchSpec> notches;    // in front of the plant input, run at Tu
  int substeps = 1;                  // n_u
  double input_limit = 0.0;          // for the saturated flag [A]; 0: none
};

// Keys (all optional except h2): kv, ky, h2, qT (q T, default 0.1), epsilon, phi, D, Va,
// observer_pole, notches: [{frequency_hz, depth_db, width_hz}], plus `law` and `source`.
// `extra_keys` lets FSSMC add its own.
SmcParams load_smc_params(const Config& c, const PlantInfo& plant,
                          const std::vector<std::string>& extra_keys = {});

// The nominal model (2) and the estimator shared by SMC and FSSMC.
struct NominalErrorModel {
  double T = 0.0, B1 = 0.0, B2 = 0.0;  // A = [[1, T], [0, 1]], B = [B1, B2]
  double l1 = 0.0, l2 = 0.0;           // estimator gain
  explicit NominalErrorModel(const SmcParams& p = {});
  // The same model for a rigid body of acceleration constant `accel` [output unit / (s^2 input
  // unit)] at sample time T [s], estimator double pole at z = observer_pole.
  NominalErrorModel(double T, double accel, double observer_pole);
};

class SmcVelocityEstimator {
 public:
  explicit SmcVelocityEstimator(const NominalErrorModel& m) : m_(m) {}
  void reset(double position) {
    pos_ = position;
    vel_ = last_u_ = 0.0;
    n_planned_ = 0;  // a plan made before the reset is no one's input
  }
  // Correct with y(k); afterwards velocity() is xhat_2(k) [track/s].
  void correct(double measured) noexcept {
    const double r = measured - pos_;
    pos_ += m_.l1 * r;
    vel_ += m_.l2 * r;
  }
  // Predict to k+1 with the law output u(k) [A].
  void predict(double u) noexcept {
    pos_ += m_.T * vel_ + m_.B1 * u;
    vel_ += m_.B2 * u;
    last_u_ = u;
  }
  // `samples` were skipped since the last correction: predict through them with the inputs the
  // plant applied (law.hpp, ControlInput::skipped): it ran every period of the gap, with the
  // control-ahead predictions sent with the last answer, in order, then the last of them held (the
  // plant holds its last input once they run out); with none sent, the last output held. So for
  // j = 0 .. n - 1, n = min(samples, kMaxCatchUp) (periods_the_plant_ran),
  //   u_j = planned_j for j < n_planned, else the last input (planned_{n_planned - 1} or u_k),
  //   xbar <- A xbar + B u_j.
  // The plan is used once. Returns n; `each_input(u)` is told every input used, in order, so that
  // the law's other state (its notches) goes through the gap with the same inputs.
  template <class EachInput>
  int64_t catch_up(int64_t samples, EachInput&& each_input) noexcept {
    const int64_t n = periods_the_plant_ran(samples);
    for (int64_t i = 0; i < n; ++i) {
      // Past the plan, last_u_ is its last entry (predict() keeps the input it was given), or with
      // no plan the last output.
      const double u = i < n_planned_ ? planned_[i] : last_u_;
      predict(u);
      each_input(u);
    }
    n_planned_ = 0;
    return n;
  }
  int64_t catch_up(int64_t samples) noexcept {
    return catch_up(samples, [](double) {});
  }
  // The predictions sent with this answer, before the notches (the input of model (2)), in order.
  void plan(double u) noexcept {
    if (n_planned_ < kMaxAhead) planned_[n_planned_++] = u;
  }
  double position() const { return pos_; }
  double velocity() const { return vel_; }

 private:
  NominalErrorModel m_;
  double pos_ = 0.0, vel_ = 0.0, last_u_ = 0.0;
  double planned_[kMaxAhead] = {};
  int n_planned_ = 0;
};

// Control-ahead for the SMC family (law.hpp): u_{k+h}, h = 1..kMaxAhead, as update() would compute
// them if every measurement from y_{k+1} on equalled the estimator's prediction (zero innovation).
// A copy of the law's estimator is run on with its own predicted position; the law's own records
// each u (before the notches) as its plan for a gap (catch_up), since that is what the plant
// applies if the next answers are late. `control(e1, e2)` is the law's output without the
// feed-forward, and `advance(e1)` moves any further state of the law's copy on (FSSMC's peak
// filter); r_{k+h} from the stream, the last one streamed held beyond it; `notch` is previewed, not
// stepped. The predictions sent are clamped to
// +-input_limit (0: no limit), what the amplifier passes: none exceeds what the actuator can do.
template <class Control, class Advance>
void predict_ahead_smc(SmcVelocityEstimator& law_estimator, NotchChain& notch,
                       const ControlInput& in, ControlOutput& out, double input_limit,
                       Control&& control, Advance&& advance) noexcept {
  SmcVelocityEstimator est =
      law_estimator;  // run on with its own prediction; the law's keeps the plan
  notch.preview_begin();
  const Reference* r = &in.reference;
  out.n_ahead = 0;
  for (int h = 0; h < kMaxAhead; ++h) {
    if (h < in.ahead_count) r = &in.ahead[h];
    const double e1 = est.position() - r->position, e2 = est.velocity() - r->velocity;
    const double u = r->feedforward + control(e1, e2);
    if (!std::isfinite(u)) return;
    advance(e1);
    est.predict(u);
    law_estimator.plan(u);
    for (int i = 0; i < out.n_u; ++i) {
      const double v = notch.preview_step(u);
      out.u_ahead[h][i] = input_limit > 0.0 ? std::clamp(v, -input_limit, input_limit) : v;
    }
    out.n_ahead = h + 1;
  }
}

// sat(x) = x for |x| <= 1, sgn(x) otherwise.
inline double sat(double x) { return x > 1.0 ? 1.0 : (x < -1.0 ? -1.0 : x); }

// Throws ConfigError at `where` if the boundary-layer pole 1 - qT - (eps T + beta)/phi is not
// inside the unit circle.
void require_stable_boundary_layer(const SmcParams& p, double beta, const Config& where);

class SmcLaw final : public ControlLaw {
 public:
  explicit SmcLaw(const SmcParams& p);
  std::string name() const override { return "smc"; }
  void reset(double position) override;
  UpdateStatus update(const ControlInput& in, ControlOutput& out) noexcept override;
  // Control-ahead (law.hpp): fills out.u_ahead / n_ahead after update() has computed u_k.
  void predict_ahead(const ControlInput& in, ControlOutput& out) noexcept;

  // Eq. (8) for a known error state [track, track/s]; returns u [A] (before the notches).
  double control(double e1, double e2) const noexcept;
  double surface(double e1, double e2) const noexcept { return e1 + p_.h2 * e2; }
  double beta() const { return beta_; }
  double HB() const { return hb_; }
  // Band of eq. (11): Delta = (eps T + 2 beta) / (1 - qT) [track].
  double band() const;
  const SmcParams& params() const { return p_; }
  double last_surface() const { return last_s_; }
  // The estimator: after update(), position() is x̂_1(k+1), the position it expects next [track].
  const SmcVelocityEstimator& estimator() const { return est_; }

 private:
  SmcParams p_;
  NominalErrorModel m_;
  SmcVelocityEstimator est_;
  NotchChain notch_;
  double hb_ = 0.0, beta_ = 0.0;
  double last_s_ = 0.0;
  // A non-finite u_k: u = 0 out, the state reset at the measurement, `diverged` (the node counts
  // it).
  UpdateStatus restart(const ControlInput& in, ControlOutput& out) noexcept;
};

// Loads, checks (boundary layer) and builds the `law: smc` of a controller YAML.
std::unique_ptr<SmcLaw> make_smc(const Config& c, const LawContext& ctx);

}  // namespace hddservo::controller
