#pragma once
// Second-order notch filters for resonance suppression, designed in continuous time and mapped by
// Tustin with prewarping at the notch frequency.
//
//   N(s) = (s^2 + 2 zeta_z w s + w^2) / (s^2 + 2 zeta_p w s + w^2),   w = 2 pi f
//
//   |N(jw)| = zeta_z / zeta_p              -> zeta_z = zeta_p * 10^(-depth_db / 20)   (depth_db >
//   0) width: with zeta_z -> 0, |N| = 1/sqrt(2) where |w^2 - w'^2| = 2 zeta_p w w', i.e. at
//          w' = w (sqrt(1 + zeta_p^2) -/+ zeta_p): a -3 dB band exactly 2 zeta_p w wide
//                                          -> zeta_p = width_hz / (2 f)
//   N(0) = N(inf) = 1 (unity gain far from f).
//   Discrete: s = c (z - 1)/(z + 1), c = w / tan(w T / 2)  (prewarped), so N_d(e^{jwT}) = N(jw)
//   exactly at the notch frequency: the depth is exact; the width is slightly narrowed by the
//   frequency warping.
#include <complex>
#include <optional>
#include <string>
#include <vector>

#include "common/config.hpp"
#include "common/discretize.hpp"
#include "common/linalg.hpp"

namespace hddservo::controller {

struct NotchSpec {
  double frequency_hz = 0.0;  // f [Hz], 0 < f < Nyquist
  double depth_db = 0.0;      // attenuation at f [dB], > 0
  double width_hz = 0.0;      // -3 dB width of the notch, 2 zeta_p f [Hz], > 0
  // Or a section given as it is, discrete state-space matrices (a, b, c, d) at its sample time: the
  // IEEJ example's notches (followdemo.m) are specified this way, and a Tustin notch of the same
  // centre, depth and width is a different filter. When set, the three numbers above are unused and
  // the section runs exactly as given: x_{k+1} = a x_k + b u_k, y_k = c x_k + d u_k.
  std::optional<DiscreteStateSpace> given{};
  std::string name{};  // optional label of a given section (e.g. "NF_4100")
};

// Throws std::invalid_argument on f <= 0, f >= Nyquist, depth <= 0, width <= 0.
TransferFunction design_notch(const NotchSpec& spec, double sample_time_s);

// A cascade of notches run once per (sub-)sample, in list order. Designed sections are realised
// (controllable canonical form, `realize`); given sections are used as given. All are stacked in
// series into one state-space model:
//   v_0 = u;  x_i' = A_i x_i + B_i v_{i-1};  v_i = C_i x_i + D_i v_{i-1};  y = v_N.
// step() runs that state-space model; state_space() returns the same matrices, so closed-loop
// analysis and the loop use identical numbers.
class NotchChain {
 public:
  NotchChain() = default;
  NotchChain(const std::vector<NotchSpec>& specs, double sample_time_s);

  double step(double u) noexcept;  // one sample: y_k = C x_k + D u_k, x_{k+1} = A x_k + B u_k
  // A look-ahead from the current state that leaves it untouched (a law's control-ahead
  // prediction): preview_begin() copies the state, preview_step(u) returns the output for u and
  // advances the copy. Allocation-free.
  void preview_begin() noexcept { preview_x_ = x_; }
  double preview_step(double u) noexcept;
  void reset();                      // x = 0
  void reset_to_constant(double u);  // the state a constant input u settles in (N(1) = 1: output u)
  // Product of the sections' responses N_d(e^{jwT}): a designed section's transfer function, a
  // given section's C (e^{jwT} I - A)^{-1} B + D.
  std::complex<double> response(double w_rad_s) const;

  const DiscreteStateSpace& state_space() const { return ss_; }
  const std::vector<NotchSpec>& specs() const { return specs_; }
  const std::vector<TransferFunction>& sections() const {
    return sections_;
  }  // designed sections only
  const std::vector<DiscreteStateSpace>& section_models() const {
    return section_models_;
  }  // every section
  const Vec& state() const { return x_; }

 private:
  std::vector<NotchSpec> specs_;
  std::vector<TransferFunction> sections_;
  std::vector<DiscreteStateSpace> section_models_;
  std::vector<bool> designed_;  // per section: designed (evaluate its transfer function) or given
  DiscreteStateSpace ss_;
  Vec x_, scratch_, preview_x_, preview_next_;
  Vec rest_unit_;  // (I - A)^{-1} B
};

// One item of a `notches:` list, either designed or given:
//   { frequency_hz: 4100, depth_db: 18, width_hz: 6000 }          # designed (checked: positive)
//   { name: NF_4100, sample_time_s: 1.893939393939394e-05,        # given: discrete state space at
//   the
//     a: [[1.606, -0.8177], [1, 0]], b: [0.935, 0],                #   stated sample time [s],
//     which must c: [-0.1059, 0.1206], d: 0.935 }                             #   be the rate it
//     runs at (`run_at_s`)
// A given section must be square and stable (every eigenvalue of a inside the unit circle); its
// order at most 8. Errors name the file, the line and the key.
NotchSpec load_notch(const Config& c, double run_at_s);
// An optional `notches:` list of a law's YAML, run at Tu = T / n_u (so a designed notch at or
// beyond the Nyquist frequency of Tu is refused, naming the item and Tu; a given one must state
// Tu). Empty if absent.
std::vector<NotchSpec> load_notch_list(const Config& law, double sample_time_s, int substeps);

// Series connection of two discrete systems at the same sample time: first a, then b.
DiscreteStateSpace series(const DiscreteStateSpace& a, const DiscreteStateSpace& b);

}  // namespace hddservo::controller
