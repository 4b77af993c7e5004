#include "controller/smc.hpp"

#include <cmath>
#include <sstream>

namespace hddservo::controller {

SmcParams load_smc_params(const Config& c, const PlantInfo& plant,
                          const std::vector<std::string>& extra) {
  std::vector<std::string> known = {
      "law", "source",        "kv",     "ky", "h2", "qT", "epsilon", "phi", "D",
      "Va",  "observer_pole", "notches"};
  known.insert(known.end(), extra.begin(), extra.end());
  c.expect_only(known);
  SmcParams p;
  p.sample_time_s = plant.sample_time_s;
  p.substeps = plant.control_substeps;
  p.input_limit = plant.input_limit;
  p.kv = c.number("kv", 951.2, Range::positive());
  p.ky = c.number("ky", 3.937e6, Range::positive());
  p.h2 = c.number("h2", Range::positive());
  // Checked on qT as written: (1 / T) * T after the division can round below 1 and let qT = 1
  // through.
  const double qT = c.number("qT", 0.1, Range{0.0, 1.0, true});
  if (!(qT < 1.0)) c.fail("qT", "expected q T < 1 (eq. (8): 1 - qT > 0)");
  p.q = qT / p.sample_time_s;
  p.epsilon = c.number("epsilon", 1e-4, Range::closed(0.0, 1.0));
  if (p.epsilon >= 1.0) c.fail("epsilon", "expected 0 <= epsilon < 1 (eq. (8))");
  p.phi = c.number("phi", Range::positive());
  p.D = c.number("D", 0.0, Range::non_negative());
  p.Va = c.number("Va", 0.0, Range::non_negative());
  p.observer_pole = c.number("observer_pole", 0.3, Range::closed(0.0, 0.999));
  p.notches = load_notch_list(c, p.sample_time_s, p.substeps);
  return p;
}

NominalErrorModel::NominalErrorModel(const SmcParams& p)
    : NominalErrorModel(p.sample_time_s, p.ky * p.kv /* [track / (s^2 A)] */, p.observer_pole) {}

NominalErrorModel::NominalErrorModel(double sample_time_s, double accel, double observer_pole) {
  T = sample_time_s;
  B1 = T * T * accel / 2.0;
  B2 = T * accel;
  // Current estimator with a double pole at p: char. polynomial of A - L C A is z^2 - (2 - l1 - l2
  // T) z + (1 - l1).
  const double z = observer_pole;
  l1 = 1.0 - z * z;
  l2 = (1.0 - z) * (1.0 - z) / T;
}

void require_stable_boundary_layer(const SmcParams& p, double beta, const Config& where) {
  const double pole = 1.0 - p.q * p.sample_time_s - (p.epsilon * p.sample_time_s + beta) / p.phi;
  if (!(std::abs(pole) < 1.0)) {
    std::ostringstream o;
    o << "unstable boundary layer: inside |s| < phi the reaching law is s(k+1) = " << pole
      << " s(k) (1 - qT - (eps T + beta)/phi), |pole| >= 1; parameters: qT = "
      << p.q * p.sample_time_s << ", epsilon = " << p.epsilon << ", beta = " << beta
      << " track (D = " << p.D << " A, Va = " << p.Va << " track), phi = " << p.phi
      << " track: increase phi or lower D / Va";
    where.fail(o.str());
  }
}

SmcLaw::SmcLaw(const SmcParams& p)
    : p_(p), m_(p), est_(m_), notch_(p.notches, p.sample_time_s / p.substeps) {
  // H = [1, h2]: H B = B1 + h2 B2, H B_a = 1.
  hb_ = m_.B1 + p_.h2 * m_.B2;
  beta_ = hb_ * p_.D + 1.0 * p_.Va;
}

double SmcLaw::band() const {
  return (p_.epsilon * p_.sample_time_s + 2.0 * beta_) / (1.0 - p_.q * p_.sample_time_s);
}

double SmcLaw::control(double e1, double e2) const noexcept {
  const double T = p_.sample_time_s;
  const double s = e1 + p_.h2 * e2;
  const double HAe = e1 + (T + p_.h2) * e2;  // H A e = (e1 + T e2) + h2 e2
  return ((1.0 - p_.q * T) * s - HAe - (p_.epsilon * T + beta_) * sat(s / p_.phi)) / hb_;
}

void SmcLaw::reset(double position) {
  est_.reset(position);
  notch_.reset();
  last_s_ = 0.0;
}

UpdateStatus SmcLaw::update(const ControlInput& in, ControlOutput& out) noexcept {
  out.n_u = p_.substeps;
  if (!std::isfinite(in.measured) || !std::isfinite(in.reference.position)) {
    for (int i = 0; i < out.n_u; ++i) out.u[i] = 0.0;
    return UpdateStatus::bad_input;
  }
  // Through a gap the plant ran every period (law.hpp, ControlInput::skipped): the planned inputs
  // through the notches (their preview), then the last one held. The notches take the same steps
  // with the same inputs, n_u per sample, so that the next output continues the filtered input.
  est_.catch_up(in.skipped, [this](double u) {
    for (int i = 0; i < p_.substeps; ++i) (void)notch_.step(u);
  });
  est_.correct(in.measured);
  const double e1 = in.measured - in.reference.position;  // paper: e_1 = y - y_r
  const double e2 = est_.velocity() - in.reference.velocity;
  last_s_ = surface(e1, e2);
  const double u = in.reference.feedforward + control(e1, e2);
  if (!std::isfinite(u)) return restart(in, out);
  est_.predict(u);
  bool saturated = false;
  for (int i = 0; i < out.n_u; ++i) {
    out.u[i] = notch_.step(u);
    saturated = saturated || (p_.input_limit > 0.0 && std::abs(out.u[i]) > p_.input_limit);
  }
  out.saturated = saturated;
  out.mode = in.reference.seeking ? LawMode::seek : LawMode::follow;
  if (in.predictions_wanted) predict_ahead(in, out);
  return UpdateStatus::ok;
}

UpdateStatus SmcLaw::restart(const ControlInput& in, ControlOutput& out) noexcept {
  // A non-finite u_k (a reference velocity or feedforward that is not finite, an error that
  // overflows): the plant gets u = 0, never the non-finite value, and the estimator and the
  // notches, which would hold it and hand it on to every later sample, start again as reset()
  // leaves them, at this measurement.
  for (int i = 0; i < out.n_u; ++i) out.u[i] = 0.0;
  out.saturated = false;
  out.n_ahead = 0;
  out.mode = in.reference.seeking ? LawMode::seek : LawMode::follow;
  reset(in.measured);
  return UpdateStatus::diverged;
}

void SmcLaw::predict_ahead(const ControlInput& in, ControlOutput& out) noexcept {
  predict_ahead_smc(
      est_, notch_, in, out, p_.input_limit,
      [this](double e1, double e2) { return control(e1, e2); }, [](double) {});
}

std::unique_ptr<SmcLaw> make_smc(const Config& c, const LawContext& ctx) {
  auto law = std::make_unique<SmcLaw>(load_smc_params(c, ctx.plant));
  require_stable_boundary_layer(law->params(), law->beta(), c);
  return law;
}

}  // namespace hddservo::controller
