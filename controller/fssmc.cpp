#include "controller/fssmc.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace hddservo::controller {

FssmcParams load_fssmc_params(const Config& c, const PlantInfo& plant) {
  FssmcParams p;
  p.smc = load_smc_params(c, plant, {"peak_filter", "adaptive"});
  const Config pf = c.at("peak_filter");
  pf.expect_only({"a", "b", "phase_deg", "peaks_hz", "prewarp"});
  const double a = pf.number("a", Range{0.0, 1.0, true});
  const double b = pf.number("b", Range::positive());
  if (!(b > a))
    pf.fail("b", "expected b > a (a peak, not a notch: gain b/a > 1 at the peak, eq. (20))");
  p.prewarp = pf.boolean("prewarp", false);
  p.phase_deg = pf.number("phase_deg", 0.0, Range{-180.0, 180.0});
  p.a = a;
  p.b = b;
  const double nyquist = 0.5 / p.smc.sample_time_s;
  std::vector<double> hz = pf.has("peaks_hz") ? pf.numbers("peaks_hz", Range{0.0, nyquist, true})
                                              : std::vector<double>{};
  if (static_cast<int>(hz.size()) > kMaxPeaks)
    pf.fail("peaks_hz", "expected at most " + std::to_string(kMaxPeaks) + " peaks, got " +
                            std::to_string(hz.size()));
  for (double f : hz) p.peaks.push_back(PeakSpec{f, a, b, p.phase_deg});
  if (auto ad = c.find("adaptive")) {
    FssmcAdaptiveParams A;
    A.identifier = load_peak_identifier(*ad, p.smc.sample_time_s,
                                        {"retune_interval_s", "retune_threshold_hz"});
    A.retune_interval_s = ad->number("retune_interval_s", 0.02, Range{0.0, 10.0, true});
    A.retune_threshold_hz = ad->number("retune_threshold_hz", 5.0, Range::non_negative());
    p.adaptive = A;
  } else if (hz.empty()) {
    pf.fail("peaks_hz", "expected at least one peak (or an `adaptive:` section that finds them)");
  }
  return p;
}

FssmcLaw::FssmcLaw(const FssmcParams& p)
    : p_(p), m_(p.smc), est_(m_), notch_(p.smc.notches, p.smc.sample_time_s / p.smc.substeps) {
  if (static_cast<int>(p_.peaks.size()) > kMaxPeaks)
    throw std::invalid_argument("fssmc: too many peaks");
  PeakFilter f;
  f.design(p_.peaks.data(), static_cast<int>(p_.peaks.size()), p_.smc.sample_time_s, p_.prewarp);
  ew_ = Vec::Zero(2 * kMaxPeaks);
  ew_ahead_ = Vec::Zero(2 * kMaxPeaks);
  set_filter(f);
  if (p_.adaptive) {
    ident_ = PeakIdentifier(p_.adaptive->identifier, p_.smc.sample_time_s);
    retune_every_ =
        std::max<int64_t>(1, std::llround(p_.adaptive->retune_interval_s / p_.smc.sample_time_s));
  }
}

void FssmcLaw::set_filter(const PeakFilter& f) noexcept {
  filter_ = f;
  const double dw = filter_.realization().D;
  hb_ = dw * m_.B1 + p_.smc.h2 * m_.B2;               // Ht Bt
  beta_ = hb_ * p_.smc.D + std::abs(dw) * p_.smc.Va;  // Ht Bt D + Ht Bta V_a
}

double FssmcLaw::band() const {
  const double T = p_.smc.sample_time_s;
  return (p_.smc.epsilon * T + 2.0 * beta_) / (1.0 - p_.smc.q * T);
}

double FssmcLaw::surface(const Vec& ew, double e1, double e2) const noexcept {
  const auto& w = filter_.realization();
  const int o = filter_.order();
  return w.C.head(o).dot(ew.head(o)) + w.D * e1 + p_.smc.h2 * e2;
}

double FssmcLaw::control(const Vec& ew, double e1, double e2) const noexcept {
  const auto& w = filter_.realization();
  const int o = filter_.order();
  const double T = p_.smc.sample_time_s;
  // Ht At E = C_w (A_w e_w + B_w e_1) + D_w (e_1 + T e_2) + h2 e_2.
  double cw_next = 0.0;
  for (int i = 0; i < o; ++i) {
    double row = w.B(i) * e1;
    for (int j = 0; j < o; ++j) row += w.A(i, j) * ew(j);
    cw_next += w.C(i) * row;
  }
  const double HAE = cw_next + w.D * (e1 + T * e2) + p_.smc.h2 * e2;
  const double s = surface(ew, e1, e2);
  return ((1.0 - p_.smc.q * T) * s - HAE - (p_.smc.epsilon * T + beta_) * sat(s / p_.smc.phi)) /
         hb_;
}

void FssmcLaw::advance_filter(Vec& ew, double e1) const noexcept {
  const auto& w = filter_.realization();
  const int o = filter_.order();
  std::array<double, 2 * kMaxPeaks> next{};
  for (int i = 0; i < o; ++i) {
    double v = w.B(i) * e1;
    for (int j = 0; j < o; ++j) v += w.A(i, j) * ew(j);
    next[i] = v;
  }
  for (int i = 0; i < o; ++i) ew(i) = next[i];
}

void FssmcLaw::reset(double position) {
  est_.reset(position);
  notch_.reset();
  ew_.setZero();
  n_planned_e1_ = 0;
  if (p_.adaptive) {
    ident_.reset();
    PeakFilter f;
    f.design(p_.peaks.data(), static_cast<int>(p_.peaks.size()), p_.smc.sample_time_s, p_.prewarp);
    set_filter(f);
    since_retune_ = 0;
    retunes_ = refused_ = log_n_ = 0;
  }
}

void FssmcLaw::try_retune(int64_t seq) noexcept {
  if (!ident_.all_settled()) return;
  const int n = std::clamp(ident_.count(), 0, kMaxPeaks);
  // The whole fixed-size array is sorted, the unused entries at +inf so that they come last: the
  // first n are the identified peaks by ascending frequency. (A sort of a run-time length n <=
  // kMaxPeaks makes g++ 12 warn, -Warray-bounds, in std::sort's heap-sort fallback, which no length
  // below 16 reaches.)
  std::array<PeakSpec, kMaxPeaks> pk;
  pk.fill(PeakSpec{std::numeric_limits<double>::infinity(), p_.a, p_.b, p_.phase_deg});
  for (int j = 0; j < n; ++j) pk[j] = PeakSpec{ident_.frequency_hz(j), p_.a, p_.b, p_.phase_deg};
  std::sort(pk.begin(), pk.end(),
            [](const PeakSpec& x, const PeakSpec& y) { return x.frequency_hz < y.frequency_hz; });
  // Retune only when the peaks changed: different count, or some peak moved by more than the
  // threshold.
  bool changed = n != filter_.peaks();
  for (int j = 0; !changed && j < n; ++j)
    changed = std::abs(pk[j].frequency_hz - filter_.peak(j).frequency_hz) >
              p_.adaptive->retune_threshold_hz;
  if (!changed) return;
  candidate_.design(pk.data(), n, p_.smc.sample_time_s, p_.prewarp);
  const SurfaceRoots r = sliding_surface_roots(candidate_, p_.smc.h2);
  const double T = p_.smc.sample_time_s;
  const double dw = candidate_.realization().D;
  const double hb = dw * m_.B1 + p_.smc.h2 * m_.B2;
  const double beta = hb * p_.smc.D + std::abs(dw) * p_.smc.Va;
  const double bl_pole = 1.0 - p_.smc.q * T - (p_.smc.epsilon * T + beta) / p_.smc.phi;
  const bool ok = r.stable && std::abs(bl_pole) < 1.0 && hb > 0.0;
  if (log_n_ < kMaxRetuneLog) {
    RetuneEvent& ev = log_[log_n_];
    ev.seq = seq;
    ev.accepted = ok;
    ev.peaks = n;
    for (int j = 0; j < n; ++j) ev.frequency_hz[j] = pk[j].frequency_hz;
    ev.worst_root = r.worst;
  }
  ++log_n_;
  if (ok) {
    set_filter(candidate_);
    ++retunes_;
  } else {
    ++refused_;
  }
}

UpdateStatus FssmcLaw::update(const ControlInput& in, ControlOutput& out) noexcept {
  out.n_u = p_.smc.substeps;
  if (!std::isfinite(in.measured) || !std::isfinite(in.reference.position)) {
    for (int i = 0; i < out.n_u; ++i) out.u[i] = 0.0;
    return UpdateStatus::bad_input;
  }
  // Through a gap (law.hpp, ControlInput::skipped) the plant ran every period, with the planned
  // inputs, then the last one held. The peak filter is a resonator that must not lose a step per
  // period the plant ran (at 1.2 kHz and T = 37.9 us, 16 deg of phase each): it is stepped with the
  // e_1 predicted for each, as the predictions the plant applied meanwhile assumed, and with 0
  // beyond them (a resonator stepped with no input keeps its phase). The output notches take the
  // same inputs as the estimator, n_u steps per sample, as SmcLaw::update's.
  const int64_t ran = est_.catch_up(in.skipped, [this](double u) {  // every period of the gap
    for (int i = 0; i < p_.smc.substeps; ++i) (void)notch_.step(u);
  });
  for (int64_t j = 0; j < ran; ++j) advance_filter(ew_, j < n_planned_e1_ ? planned_e1_[j] : 0.0);
  n_planned_e1_ = 0;
  est_.correct(in.measured);
  const double e1 = in.measured - in.reference.position;
  const double e2 = est_.velocity() - in.reference.velocity;
  const double u = in.reference.feedforward + control(ew_, e1, e2);
  if (!std::isfinite(u)) return restart(in, out);
  advance_filter(ew_, e1);
  est_.predict(u);
  bool saturated = false;
  for (int i = 0; i < out.n_u; ++i) {
    out.u[i] = notch_.step(u);
    saturated = saturated || (p_.smc.input_limit > 0.0 && std::abs(out.u[i]) > p_.smc.input_limit);
  }
  out.saturated = saturated;
  out.mode = in.reference.seeking ? LawMode::seek : LawMode::follow;
  if (in.predictions_wanted) predict_ahead(in, out);
  if (p_.adaptive) {
    ident_.update(e1);
    if (++since_retune_ >= retune_every_) {
      since_retune_ = 0;
      try_retune(in.seq);
    }
  }
  return UpdateStatus::ok;
}

UpdateStatus FssmcLaw::restart(const ControlInput& in, ControlOutput& out) noexcept {
  // A non-finite u_k (a reference velocity or feedforward that is not finite, an error that
  // overflows): the plant gets u = 0, never the non-finite value, and the estimator, the notches
  // and the peak filter's state e_w, which would hold it and hand it on to every later sample,
  // start again as reset() leaves them, at this measurement. The adaptive variant keeps its
  // identifier (not yet fed this sample's e_1) and the filter it tuned: neither holds the
  // non-finite value, and a redesign would allocate.
  for (int i = 0; i < out.n_u; ++i) out.u[i] = 0.0;
  out.saturated = false;
  out.n_ahead = 0;
  out.mode = in.reference.seeking ? LawMode::seek : LawMode::follow;
  est_.reset(in.measured);
  notch_.reset();
  ew_.setZero();
  n_planned_e1_ = 0;
  return UpdateStatus::diverged;
}

void FssmcLaw::predict_ahead(const ControlInput& in, ControlOutput& out) noexcept {
  // As SmcLaw's, with a copy of the peak-filter state e_w advanced by the predicted e_1.
  ew_ahead_ = ew_;
  predict_ahead_smc(
      est_, notch_, in, out, p_.smc.input_limit,
      [this](double e1, double e2) { return control(ew_ahead_, e1, e2); },
      [this](double e1) {
        if (n_planned_e1_ < kMaxAhead) planned_e1_[n_planned_e1_++] = e1;
        advance_filter(ew_ahead_, e1);
      });
}

Eigen::VectorXcd FssmcLaw::nominal_closed_loop_poles() const {
  const auto& w = filter_.realization();
  const int o = filter_.order();
  const int n = o + 2;
  const double T = p_.smc.sample_time_s;
  Eigen::MatrixXd At = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd Bt = Eigen::VectorXd::Zero(n);
  Eigen::RowVectorXd Ht = Eigen::RowVectorXd::Zero(n);
  if (o > 0) {
    At.topLeftCorner(o, o) = Eigen::MatrixXd(w.A);
    At.block(0, o, o, 1) = Eigen::VectorXd(w.B);
    Ht.head(o) = Eigen::RowVectorXd(w.C);
  }
  At(o, o) = 1.0;
  At(o, o + 1) = T;
  At(o + 1, o + 1) = 1.0;
  Bt(o) = m_.B1;
  Bt(o + 1) = m_.B2;
  Ht(o) = w.D;
  Ht(o + 1) = p_.smc.h2;
  const double rho = 1.0 - p_.smc.q * T - (p_.smc.epsilon * T + beta_) / p_.smc.phi;
  const Eigen::MatrixXd Acl = At - Bt * ((Ht * At - rho * Ht) / hb_);
  return Eigen::EigenSolver<Eigen::MatrixXd>(Acl).eigenvalues();
}

void require_stable_fssmc(const FssmcLaw& law, const Config& where) {
  require_stable_boundary_layer(law.params().smc, law.beta(), where);
  require_stable_surface(law.filter(), law.params().smc.h2, where);
}

std::unique_ptr<FssmcLaw> make_fssmc(const Config& c, const LawContext& ctx) {
  auto law = std::make_unique<FssmcLaw>(load_fssmc_params(c, ctx.plant));
  require_stable_fssmc(*law, c);
  return law;
}

}  // namespace hddservo::controller
