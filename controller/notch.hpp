#pragma once
// Second-order notch filters for resonance suppression, designed in continuous time and mapped by Tustin
// with prewarping at the notch frequency.
//
//   N(s) = (s^2 + 2 zeta_z w s + w^2) / (s^2 + 2 zeta_p w s + w^2),   w = 2 pi f
//
//   |N(jw)| = zeta_z / zeta_p              -> zeta_z = zeta_p * 10^(-depth_db / 20)   (depth_db > 0)
//   width: with zeta_z -> 0, |N| = 1/sqrt(2) where |w^2 - w'^2| = 2 zeta_p w w', i.e. at
//          w' = w (sqrt(1 + zeta_p^2) -/+ zeta_p): a -3 dB band exactly 2 zeta_p w wide
//                                          -> zeta_p = width_hz / (2 f)
//   N(0) = N(inf) = 1 (unity gain far from f).
//   Discrete: s = c (z - 1)/(z + 1), c = w / tan(w T / 2)  (prewarped), so N_d(e^{jwT}) = N(jw) exactly at
//   the notch frequency: the depth is exact; the width is slightly narrowed by the frequency warping.
#include <complex>
#include <vector>

#include "common/config.hpp"
#include "common/discretize.hpp"
#include "common/linalg.hpp"

namespace hddservo::controller {

struct NotchSpec {
  double frequency_hz = 0.0;  // f [Hz], 0 < f < Nyquist
  double depth_db = 0.0;      // attenuation at f [dB], > 0
  double width_hz = 0.0;      // -3 dB width of the notch, 2 zeta_p f [Hz], > 0
};

// Throws std::invalid_argument on f <= 0, f >= Nyquist, depth <= 0, width <= 0.
TransferFunction design_notch(const NotchSpec& spec, double sample_time_s);

// A cascade of notches run once per (sub-)sample. All sections are realised (controllable canonical form,
// `realize`) and stacked in series into one state-space model of order 2 N:
//   v_0 = u;  x_i' = A_i x_i + B_i v_{i-1};  v_i = C_i x_i + D_i v_{i-1};  y = v_N.
// step() runs that state-space model; state_space() returns the same matrices, so closed-loop analysis
// and the loop use identical numbers.
class NotchChain {
 public:
  NotchChain() = default;
  NotchChain(const std::vector<NotchSpec>& specs, double sample_time_s);

  double step(double u) noexcept;   // one sample: y_k = C x_k + D u_k, x_{k+1} = A x_k + B u_k
  // A look-ahead from the current state that leaves it untouched (a law's control-ahead prediction):
  // preview_begin() copies the state, preview_step(u) returns the output for u and advances the copy.
  // Allocation-free.
  void preview_begin() noexcept { preview_x_ = x_; }
  double preview_step(double u) noexcept;
  void reset();                      // x = 0
  void reset_to_constant(double u);  // the state a constant input u settles in (N(1) = 1: output u)
  std::complex<double> response(double w_rad_s) const;  // product of the sections' N_d(e^{jwT})

  const DiscreteStateSpace& state_space() const { return ss_; }
  const std::vector<NotchSpec>& specs() const { return specs_; }
  const std::vector<TransferFunction>& sections() const { return sections_; }
  const Vec& state() const { return x_; }

 private:
  std::vector<NotchSpec> specs_;
  std::vector<TransferFunction> sections_;
  DiscreteStateSpace ss_;
  Vec x_, scratch_, preview_x_, preview_next_;
  Vec rest_unit_;  // (I - A)^{-1} B
};

// Keys frequency_hz, depth_db, width_hz (each checked: positive; the Nyquist check is design_notch's).
NotchSpec load_notch(const Config& c);
// An optional `notches:` list of a law's YAML, each designed at Tu = T / n_u (so a notch at or beyond the
// Nyquist frequency of Tu is refused, naming the item and Tu). Empty if the key is absent.
std::vector<NotchSpec> load_notch_list(const Config& law, double sample_time_s, int substeps);

// Series connection of two discrete systems at the same sample time: first a, then b.
DiscreteStateSpace series(const DiscreteStateSpace& a, const DiscreteStateSpace& b);

}  // namespace hddservo::controller
