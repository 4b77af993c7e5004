#include "controller/peak_identifier.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace hddservo::controller {

PeakIdentifierParams load_peak_identifier(const Config& c, double T,
                                          const std::vector<std::string>& extra) {
  std::vector<std::string> known = {"peaks",        "initial_hz",     "min_hz",     "max_hz",
                                    "rho_start",    "rho_final",      "rho_time_s", "step",
                                    "power_time_s", "settle_hz_per_s"};
  known.insert(known.end(), extra.begin(), extra.end());
  c.expect_only(known);
  PeakIdentifierParams p;
  const double nyquist = 0.5 / T;
  p.peaks = static_cast<int>(c.integer("peaks", 3, 1, kMaxPeaks));
  p.min_hz = c.number("min_hz", 300.0, Range{0.0, nyquist, true});
  p.max_hz = c.number("max_hz", 4000.0, Range{0.0, nyquist, true});
  if (!(p.max_hz > p.min_hz)) c.fail("max_hz", "expected max_hz > min_hz");
  if (c.has("initial_hz")) {
    p.initial_hz = c.numbers("initial_hz", Range::closed(p.min_hz, p.max_hz));
    if (static_cast<int>(p.initial_hz.size()) != p.peaks)
      c.fail("initial_hz", "expected " + std::to_string(p.peaks) +
                               " frequencies (one per peak), got " +
                               std::to_string(p.initial_hz.size()));
  }
  p.rho_start = c.number("rho_start", 0.95, Range{0.0, 1.0, true});
  p.rho_final = c.number("rho_final", 0.995, Range{0.0, 1.0, true});
  if (p.rho_start >= 1.0 || p.rho_final >= 1.0) c.fail("rho_final", "expected pole radii below 1");
  p.rho_time_s = c.number("rho_time_s", 0.02, Range::positive());
  p.step = c.number("step", 2e-3, Range{0.0, 0.1, true});
  p.power_time_s = c.number("power_time_s", 0.005, Range::positive());
  p.settle_hz_per_s = c.number("settle_hz_per_s", 200.0, Range::positive());
  return p;
}

PeakIdentifier::PeakIdentifier(const PeakIdentifierParams& p, double T) : p_(p), T_(T) {
  n_ = std::clamp(p.peaks, 0, kMaxPeaks);
  theta_lo_ = -2.0 * std::cos(2.0 * std::numbers::pi * p.min_hz * T);
  theta_hi_ = -2.0 * std::cos(2.0 * std::numbers::pi * p.max_hz * T);
  rho_decay_ = std::exp(-T / p.rho_time_s);
  lambda_ = std::exp(-T / p.power_time_s);
  drift_lambda_ = std::exp(-T / 0.05);  // 50 ms smoothing of the estimate and its drift
  reset();
}

void PeakIdentifier::reset() {
  for (int j = 0; j < n_; ++j) {
    // Default start: spread over the band (geometric), so the stages begin in different places.
    const double f = !p_.initial_hz.empty()
                         ? p_.initial_hz[j]
                         : p_.min_hz * std::pow(p_.max_hz / p_.min_hz, (j + 0.5) / n_);
    st_[j] = Stage{};
    st_[j].theta = -2.0 * std::cos(2.0 * std::numbers::pi * f * T_);
    st_[j].smooth_hz = f;
    st_[j].raw_hz = f;
  }
  rho_ = p_.rho_start;
  k_ = 0;
}

void PeakIdentifier::update(double pes) noexcept {
  if (!std::isfinite(pes)) return;
  rho_ = p_.rho_final - (p_.rho_final - rho_) * rho_decay_;
  const double rho2 = rho_ * rho_;
  double x = pes;
  for (int j = 0; j < n_; ++j) {
    Stage& s = st_[j];
    const double s0 = x - rho_ * s.theta * s.s1 - rho2 * s.s2;
    const double eps = s0 + s.theta * s.s1 + s.s2;
    s.power = lambda_ * s.power + (1.0 - lambda_) * s.s1 * s.s1;
    const double grad = eps * s.s1 / (s.power + 1e-30);
    s.theta = std::clamp(s.theta - p_.step * grad, theta_lo_, theta_hi_);
    s.s2 = s.s1;
    s.s1 = s0;
    x = eps;
    // Smoothed estimate [Hz] and its drift [Hz/s] (signed, so jitter averages out).
    const double f =
        std::acos(std::clamp(-s.theta / 2.0, -1.0, 1.0)) / (2.0 * std::numbers::pi * T_);
    const double prev = s.smooth_hz;
    s.raw_hz = f;
    s.smooth_hz = drift_lambda_ * s.smooth_hz + (1.0 - drift_lambda_) * f;
    s.drift = drift_lambda_ * s.drift + (1.0 - drift_lambda_) * (s.smooth_hz - prev) / T_;
  }
  ++k_;
}

double PeakIdentifier::frequency_hz(int j) const { return st_[j].smooth_hz; }

bool PeakIdentifier::settled(int j) const {
  // Not before the notch has narrowed (three rho time constants) and the smoothing has caught up.
  return k_ * T_ > 3.0 * p_.rho_time_s + 0.1 && std::abs(st_[j].drift) < p_.settle_hz_per_s;
}

bool PeakIdentifier::all_settled() const {
  for (int j = 0; j < n_; ++j)
    if (!settled(j)) return false;
  return n_ > 0;
}

}  // namespace hddservo::controller
