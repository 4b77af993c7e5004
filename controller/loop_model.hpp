#pragma once
// Linear models of the laws for loop analysis: frequency responses, margins, closed-loop
// eigenvalues.
//
// Every linear law (pd_lead, ieej_baseline = PID-like C(z) + notches, smc and fssmc inside the
// boundary layer |s| <= phi where sat(s/phi) = s/phi, two_dof's feedback part) is, with the
// reference at 0, the feed-forward at 0 and no saturation, a linear system from the measurement y_k
// [output unit] to the n_u sub-sample inputs u_{k,0..n_u-1} [input unit] it applies over [kT,
// (k+1)T). Lifted to the sample time T (the notch chains at Tu = T / n_u run n_u steps per sample
// on the held law output):
//   x_{k+1} = A x_k + B y_k,   u_{k,i} = C_i x_k + D_i y_k,   i = 0 .. n_u - 1.              (L1)
// The plant's sub-sample model (x' = A_p x + B_p u at Tu, y = C_p x, input delay folded into the
// state, plant/model.hpp: linear_model()) lifts the same way:
//   x_{k+1} = A_p^{n_u} x_k + sum_i A_p^{n_u-1-i} B_p u_{k,i},   y_k = C_p x_k.                (L2)
// With the loop broken at the measurement, the open loop at z = e^{jwT} is
//   L(z) = - sum_i P_i(z) K_i(z),  P_i = C_p (zI - A_p^{n_u})^{-1} A_p^{n_u-1-i} B_p,  K_i = C_i
//   (zI - A)^{-1} B + D_i,
// the sensitivity S = 1 / (1 + L) (output disturbance -> measured position) and T = L / (1 + L)
// (sensor noise -> position, with the sign flipped). Configure-time analysis code: allocates.
#include <complex>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "common/linalg.hpp"
#include "controller/law.hpp"

namespace hddservo::controller {

// (L1): the law lifted to the sample time T, input y [output unit], outputs u_{k,i} [input unit].
struct LinearLawModel {
  Eigen::MatrixXd A;           // n x n
  Eigen::VectorXd B;           // n
  Eigen::MatrixXd C;           // n_u x n
  Eigen::VectorXd D;           // n_u
  double sample_time_s = 0.0;  // T [s]
  std::string law;             // ControlLaw::name()
  std::string validity;  // where the model holds, e.g. "inside the boundary layer |s| <= 0.5 track"
  int substeps() const { return static_cast<int>(D.size()); }
};

// The linear model of `law` as configured (its current filters and gains), or nullopt with the
// reason in `why_not` for laws that are not linear in track following (ptos, cnf: nonlinear by
// design).
std::optional<LinearLawModel> linear_law_model(const ControlLaw& law,
                                               std::string* why_not = nullptr);

// Lifts a law part that runs at T (x' = A x + B y, c = C x + D y) followed by a chain running n_u
// steps per sample at T / n_u on the held c (x_n' = A_n x_n + B_n c, u = C_n x_n + D_n c) into
// (L1), state [x; x_n].
LinearLawModel lift_with_chain(const Eigen::MatrixXd& A, const Eigen::VectorXd& B,
                               const Eigen::RowVectorXd& C, double D,
                               const DiscreteStateSpace& chain, int substeps, double sample_time_s);

// (L2): the plant's sub-sample model lifted to T = n_u Tu. Throws std::invalid_argument if D != 0.
struct LiftedPlant {
  Eigen::MatrixXd A;  // A_p^{n_u}
  Eigen::MatrixXd B;  // columns A_p^{n_u-1-i} B_p, i = 0 .. n_u - 1
  Eigen::RowVectorXd C;
  double sample_time_s = 0.0;  // T [s]
};
LiftedPlant lift_plant(const DiscreteStateSpace& plant_tu, int substeps);

// L(e^{jwT}) at f [Hz] for the loop broken at the measurement (header), with the law's input scaled
// by `gain` (1 for the loop as built).
std::complex<double> open_loop(const LiftedPlant& plant, const LinearLawModel& law,
                               double frequency_hz);

// The process sensitivity PS(e^{jwT}) at f [Hz]: from a feed-forward added to every sub-sample
// input of sample k (u_{k,i} += u_ff,k [input unit]) to the measured position y [output unit] with
// the loop closed,
//   PS = P_ff / (1 + L),   P_ff = sum_i P_i = C_p (zI - A_p^{n_u})^{-1} sum_i A_p^{n_u-1-i} B_p.
// (controller/runout_compensator.hpp learns through it.)
std::complex<double> process_sensitivity(const LiftedPlant& plant, const LinearLawModel& law,
                                         double frequency_hz);

// The closed loop on z = [x_p; x_law] at the sample instants, the law's input scaled by `gain`:
//   z_{k+1} = [[A_p^n + B_l g D C_p, B_l C], [g B C_p, A]] z_k   (B_l: the lifted plant's input
//   columns).
Eigen::MatrixXcd closed_loop_matrix(const LiftedPlant& plant, const LinearLawModel& law,
                                    std::complex<double> gain = 1.0);

// Crossovers, margins and peaks of a loop, computed on its frequency response (refined by bisection
// and golden-section search on L itself). Frequencies [Hz], margins [dB] / [deg]; NaN where none.
struct LoopMargins {
  bool stable = false;            // closed-loop spectral radius < 1
  double spectral_radius = 0.0;   // max |eig| of closed_loop_matrix(gain 1)
  double crossover_hz = NAN;      // the first gain crossover, |L| falling through 1
  int gain_crossovers = 0;        // how many frequencies with |L| = 1
  double phase_margin_deg = NAN;  // min over the gain crossovers of arg(-L) in (-180, 180]
  double phase_margin_hz = NAN;   // where that minimum is
  double gain_margin_db = NAN;    // min over the phase crossovers with |L| < 1 of -20 log10 |L|
  double gain_margin_hz = NAN;
  double lower_gain_margin_db = NAN;  // max over the phase crossovers with |L| > 1 (< 0 dB)
  double lower_gain_margin_hz = NAN;
  double peak_sensitivity_db = NAN;  // max |S| [dB]
  double peak_sensitivity_hz = NAN;
  double peak_complementary_db = NAN;  // max |T| [dB]
  double peak_complementary_hz = NAN;
};

struct LoopAnalysis {
  LoopMargins margins;
  // The curves on a log grid f_lo .. Nyquist of T (for plots and the report).
  std::vector<double> frequency_hz;
  std::vector<std::complex<double>> open_loop;  // L
  double sample_time_s = 0.0;
  int substeps = 1;
  int plant_order = 0, law_order = 0;
};

// `points` log-spaced frequencies for the curves; the margins are searched on a grid
// `search_points` long and refined. 0 < f_lo_hz < 0.5 / T.
LoopAnalysis analyze_loop(const LiftedPlant& plant, const LinearLawModel& law, int points = 400,
                          double f_lo_hz = 10.0, int search_points = 6000);

}  // namespace hddservo::controller
