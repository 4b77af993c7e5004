#pragma once
// Online identification of the vibration peaks in the PES (beyond the paper: its sec. 4.2 and
// conclusion point to adaptive notch filters, Chen & Tomizuka 2010-2013, as the way to find the
// peaks in real time).
//
// A cascade of n constrained second-order adaptive notch filters (ANF, Nehorai 1985 form), one per
// peak. Stage j, parameter theta_j = -2 cos(w_j T), pole radius rho (0 < rho < 1):
//   s_j(k)   = x_j(k) - rho theta_j s_j(k-1) - rho^2 s_j(k-2)          (all-pole part)
//   eps_j(k) = s_j(k) + theta_j s_j(k-1) + s_j(k-2)                     (notch output, zeros on |z|
//   = 1) x_{j+1}(k) = eps_j(k),  x_1 = PES.
// Normalised simplified-gradient update (d eps_j / d theta_j ~ s_j(k-1)):
//   P_j(k) = lambda P_j(k-1) + (1 - lambda) s_j(k-1)^2,
//   theta_j(k+1) = clamp(theta_j(k) - mu eps_j(k) s_j(k-1) / (P_j(k) + delta)),
// i.e. gradient descent on eps_j^2: each stage locks onto the strongest narrow-band component left
// by the stages before it. The notch starts wide and narrows, rho(k) = rho_inf - (rho_inf - rho_0)
// lambda_rho^k, so a stage far from any peak still sees the gradient. Frequencies are clamped to
// [min_hz, max_hz]. A stage's estimate is "settled" when the running mean of |delta f| per sample
// is small.
//
// Everything is fixed-size; update() is real-time safe.
#include <array>
#include <cstdint>
#include <vector>

#include "common/config.hpp"
#include "controller/peak_filter.hpp"

namespace hddservo::controller {

struct PeakIdentifierParams {
  int peaks = 3;  // stages (<= kMaxPeaks)
  std::vector<double>
      initial_hz;  // starting frequencies [Hz]; default spread over [min_hz, max_hz]
  double min_hz = 300.0, max_hz = 4000.0;  // search band [Hz]
  double rho_start = 0.95;                 // initial pole radius (wide notch)
  double rho_final = 0.995;                // final pole radius (narrow notch)
  double rho_time_s = 0.02;                // time constant of the rho schedule [s]
  double step = 2e-3;                      // mu, normalised step [-]
  double power_time_s = 0.005;             // time constant of the power estimate P_j [s]
  double settle_hz_per_s = 200.0;  // "settled" when the smoothed |df/dt| is below this [Hz/s]
};

// Keys: peaks, initial_hz, min_hz, max_hz, rho_start, rho_final, rho_time_s, step, power_time_s,
// settle_hz_per_s (plus `known` extra keys the caller handles).
PeakIdentifierParams load_peak_identifier(const Config& c, double sample_time_s,
                                          const std::vector<std::string>& known_extra = {});

class PeakIdentifier {
 public:
  PeakIdentifier() = default;
  PeakIdentifier(const PeakIdentifierParams& p, double sample_time_s);
  void reset();
  // One PES sample [track]. Real-time safe.
  void update(double pes) noexcept;

  int count() const { return n_; }
  double frequency_hz(int j) const;  // smoothed estimate of stage j (50 ms) [Hz]
  double raw_frequency_hz(int j) const { return st_[j].raw_hz; }
  bool settled(int j) const;  // estimate has stopped moving
  bool all_settled() const;
  int64_t samples() const { return k_; }

 private:
  struct Stage {
    double theta = 0.0, s1 = 0.0, s2 = 0.0, power = 0.0, drift = 0.0, smooth_hz = 0.0, raw_hz = 0.0;
  };
  PeakIdentifierParams p_;
  double T_ = 1.0;
  int n_ = 0;
  std::array<Stage, kMaxPeaks> st_{};
  double theta_lo_ = 0.0, theta_hi_ = 0.0;  // clamp range of theta
  double rho_ = 0.0, rho_decay_ = 0.0, lambda_ = 0.0, drift_lambda_ = 0.0;
  int64_t k_ = 0;
};

}  // namespace hddservo::controller
