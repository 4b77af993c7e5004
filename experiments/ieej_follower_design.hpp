#pragma once
// The IEEJ benchmark's track follower designed against the benchmark's own non-repeatable
// disturbances
// (`servo design-follower`, docs/follower_design.md).
//
// With r = 0 the PES is the measured position y_k + d_k + n_k (plant/emulator.cpp measure()), so
// every non-repeatable source reaches it through the sensitivity S = 1 / (1 + L) of the multirate
// loop (controller/loop_model.hpp, L = -sum_i P_i K_i at z = e^{jwT}):
//   PES(z) = S(z) (d(z) + n(z)) + S(z) sum_i P_i(z) w_i(z)
// d: the flutter modes (output), n: sensor noise (per sample T), w_i: force noise at sub-sample i
// (per Tu). The sources are independent and stationary, so
//   sigma^2 = 2 T int_0^{1/(2T)} |S(f)|^2 (Phi_d(f) + sigma_n^2 + sigma_w^2 sum_i |P_i(f)|^2) df
//   (V)
// with Phi_d the flutter's discrete spectrum (each mode sampled exactly as
// plant/disturbance_sources.hpp draws it: x_{k+1} = A_d x_k + e_k, cov e = sigma_m^2 (I - A_d
// A_d^T), Phi_m = |e_1^T (zI - A_d)^{-1} L_d|^2, L_d L_d^T = cov e) and sigma_w the force noise per
// sub-sample. NRPE 3 sigma is 3 sigma up to the 1/revs share the per-sector mean removes (the RRO
// is repeatable and not in (V)).
//
// The law is the example's form (controller/ieej_baseline.hpp): a compensator C(z) at T, then
// 2nd-order sections at Tu = T / n_u on the held c_k, so the fast batch
// (experiments/ieej_batch.hpp) and the nodes run it as they run the example. The design keeps the
// example's four notch sections as given and tunes
//   C(z) = g c0 (z^2 - 2 r cos(theta) z + r^2) / ((z - 1)(z - p)) (C)
// (the example: c0 = 72 / 1665, g = 1, r = 0.98600, theta = 2 pi 93.5 Hz T, p = 0) and biquad
// sections
//   B_j(s) = (s^2 + 2 zn_j wn_j s + wn_j^2) / (s^2 + 2 zd_j wd_j s + wd_j^2) (B)
// mapped by Tustin at Tu prewarped at wd_j (peak filters at the flutter modes, lag or lead), by
// minimising the worst plus the mean over the benchmark's variation cases of 3 sigma from (V),
// under per-case constraints: on every case the loop's first crossover, |phase margin| and gain
// margin are at least the example's on that case and its max |S| at most the example's. The phase
// margin is controller::analyze_loop's: arg(-L) at the gain crossover nearest -1, in (-180, 180];
// on the cases where a resonance crosses 0 dB it is negative (the crossing passes -1 on the far
// side), so "no worse" compares |PM|, the angle from -1.
//
// The lifted response of a chain H(z_u) at Tu driven by c_k held over the n_u = 2 sub-samples
// (input (1 + z_u^{-1}) c(z_u^2)) is its polyphase split, z_u = e^{jwT/2}, G(z_u) = H(z_u)(1 +
// z_u^{-1}):
//   N_0(z) = (G(z_u) + G(-z_u)) / 2,   N_1(z) = z_u (G(z_u) - G(-z_u)) / 2,   z = z_u^2 (P)
// and the law's responses are K_i = -C N_i (e = -y).
#include <complex>
#include <optional>
#include <string>
#include <vector>

#include "common/config.hpp"
#include "common/discretize.hpp"
#include "controller/loop_model.hpp"
#include "scenario/scenario.hpp"

namespace hddservo::experiments {

using Response = std::vector<std::complex<double>>;

// The grid and the spectra of (V).
struct NrroSpectra {
  double sample_time_s = 0.0;        // T [s]
  int substeps = 1;                  // n_u
  std::vector<double> frequency_hz;  // ascending, 0 < f < 1/(2T)
  std::vector<double>
      weight;  // 2 T times the trapezoid weights [s / s]: sigma^2 = sum_k weight_k ...
  std::vector<double> output_psd;        // Phi_d + sigma_n^2 [track^2 s]
  double force_sigma_per_substep = 0.0;  // sigma_w [A]
};

// From a scenario's `disturbances:` (sensor_noise_sigma, force_noise_sigma[_at], flutter; the rro
// is repeatable and left out). Throws std::invalid_argument naming the scenario and key for any
// other source.
NrroSpectra nrro_spectra(const scenario::ScenarioSpec& spec);

// One variation case's lifted plant responses P_i(e^{j 2 pi f T}) on the grid.
struct CaseResponse {
  int variation_case = 0;
  std::vector<Response> p;  // [i][k]
};
CaseResponse case_response(const Config& plant_config, int variation_case, const NrroSpectra& s);

// Loop numbers on the grid (crossings interpolated linearly between grid points).
struct GridLoop {
  double sigma = 0.0;         // sqrt of (V) [track]
  double crossover_hz = 0.0;  // the first |L| falling through 1 (0 if none)
  double phase_margin_deg =
      0.0;  // arg(-L) at the gain crossover where |arg(-L)| is least (analyze_loop's)
  double gain_margin_db =
      0.0;  // min over the phase crossovers with |L| < 1 of -20 log10 |L| (1e9 if none)
  double peak_sensitivity_db = 0.0;
};
// `k[i]` the law's responses K_i on the grid.
GridLoop grid_loop(const CaseResponse& c, const std::vector<Response>& k, const NrroSpectra& s);

// The design's free numbers, (C) and (B).
struct Biquad {
  double wn_hz = 0.0, zn = 0.0, wd_hz = 0.0, zd = 0.0;
};
struct FollowerParams {
  double gain = 1.0;         // g
  double zero_radius = 0.0;  // r
  double zero_hz = 0.0;      // theta / (2 pi T) [Hz]
  double pole = 0.0;         // p
  std::vector<Biquad> biquads;
};

// The law file's node (law: ieej_baseline): numerator / denominator of (C), then the biquads as
// given sections at Tu, then the example's notch sections as given.
YAML::Node follower_law_node(const FollowerParams& p, const Config& example_law,
                             double sample_time_s, int substeps);
// The same as YAML text, every number to 17 significant digits, with a header naming the command.
std::string follower_law_yaml(const FollowerParams& p, const Config& example_law,
                              double sample_time_s, int substeps, const std::string& header);

struct FollowerCaseResult {
  int variation_case = 0;
  GridLoop example, designed;
};
struct FollowerDesign {
  FollowerParams params;
  std::vector<FollowerCaseResult> cases;  // the Ver.1 cases, grid numbers
  int evaluations = 0;
  double objective = 0.0;
};

struct FollowerDesignOptions {
  int evaluations = 4000;  // Nelder-Mead objective evaluations (over all restarts)
  // A further plant (its `model:` ieej_v1 or ieej_v2, all its variation cases) on which every
  // accepted candidate must hold a stable loop: `servo design-follower` gives Ver.2's.
  std::optional<Config> also_stable_on{};
  int biquads = 4;  // at most 4: the batch runs 8 sections, the example's notches are 4
};

// Designs the follower for the scenario (its plant's variation cases 1..30, its disturbances, its
// controller as the example whose notches are kept and whose margins bound the design).
// Deterministic.
FollowerDesign design_ieej_follower(const scenario::ScenarioSpec& spec,
                                    const FollowerDesignOptions& o = {});

// The law's K_i on the grid computed by (P) from its numbers (used by the design and its tests).
std::vector<Response> follower_law_response(const FollowerParams& p, const Config& example_law,
                                            const NrroSpectra& s);

}  // namespace hddservo::experiments
