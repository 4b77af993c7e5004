#pragma once
// Discrete-time composite nonlinear feedback (CNF), Venkataramanan, Peng, Chen & Lee, IEEE TCST
// 2003.
//
// Plant x(k+1) = A x(k) + B sat(u(k)), y = C2 x (5)-(6). The law (26) is u = u_L + u_N with
//   u_L(k) = F x(k) + G r                                   (7),  G = [C2 (I - A - BF)^{-1} B]^{-1}
//   (8) u_N(k) = rho(r, y) B'P(A + BF) [x(k) - x_e]             (25), P = (A + BF)'P(A + BF) + W
//   (9) x_e = G_e r = (I - A - BF)^{-1} B G r                   (13), H = [1 + F (I - A - BF)^{-1}
//   B] G  (12)
// so that u = F (x - x_e) + H r + rho N (x - x_e) with N := B'P(A + BF) (15), saturated at u_max.
// rho <= 0 and |rho| <= rho* = 2 / (B'PB) keep V = x~'P x~ decreasing (Theorem 1).
//
// rho of eq. (39): rho = -1.5820 beta (e^{-|1 - y/r|} - 0.3679). The constants are 1 / (1 - e^{-1})
// and e^{-1} to four digits, so rho runs from 0 at y = 0 to -beta at y = r. Our reading for seeks
// that start at y0 != 0: the paper's 1 - y/r is the normalised error eps = (r - y) / (r - y0); and
// since (39) turns positive for |eps| > 1 (overshoot past the start or beyond twice the target),
// where Theorem 1 needs rho <= 0, we clip it at 0:
//   rho = -beta max(0, (e^{-|eps|} - e^{-1}) / (1 - e^{-1})).
//
// The paper's HDD design (Sec. IV, eqs. (40)-(44)) is on the rigid body (40), x = [y, v]: G_r = H =
// 0 and x_e = [r, 0]', and its printed "H" in (41), (43), (44) is the nonlinear gain N = B'P(A +
// BF), not the H of (12) (that one is 0 for a double integrator). Checked in cnf_test: the printed
// H equals B'P(A + BF) exactly (to the printed digits) for a positive definite diagonal W, found by
// fit_diagonal_w:
//   r = 100 um: W = diag(3.950e-4, 9.13e-15),  r = 300 um: W = diag(2.010e-4, 5.31e-15)  (x in um,
//   um/s);
// the printed F are pole placements at damping 0.300 with wn = 942.5 rad/s (150.0 Hz) and 798.0
// rad/s (127.0 Hz).
#include <complex>
#include <vector>

#include "controller/law.hpp"
#include "controller/velocity_estimator.hpp"

namespace hddservo::controller {

// --- design (configure time; Eigen dynamic types allowed) ---

struct CnfDesignModel {
  Eigen::MatrixXd A;
  Eigen::VectorXd B;
  Eigen::RowVectorXd C;
  double sample_time_s = 0.0;  // T [s]
  double u_max = 0.0;          // [input unit]
};

// Eq. (40): the rigid body y'' = a u under ZOH at T: A = [1 T; 0 1], B = [a T^2 / 2; a T], C = [1
// 0].
CnfDesignModel rigid_body_design_model(double acceleration_constant, double sample_time_s,
                                       double u_max);

// P = Acl' P Acl + W (9), by the vectorised form (I - Acl' (x) Acl') vec(P) = vec(W); n <= 6.
// Throws std::invalid_argument when Acl is not Schur stable (no positive definite solution).
Eigen::MatrixXd solve_discrete_lyapunov(const Eigen::MatrixXd& Acl, const Eigen::MatrixXd& W);

// Ackermann's formula for u = F x: F = -[0 ... 0 1] [B AB ... A^{n-1}B]^{-1} phi(A), phi the
// polynomial with the given roots (complex ones in conjugate pairs).
Eigen::RowVectorXd place_poles(const Eigen::MatrixXd& A, const Eigen::VectorXd& B,
                               const std::vector<std::complex<double>>& poles);

// The discrete pair z = exp(T s), s = -zeta wn +- j wn sqrt(1 - zeta^2) (0 < zeta < 1).
std::vector<std::complex<double>> damped_pair(double zeta, double wn_rad_s, double sample_time_s);

// Continuous equivalent of a discrete pole, s = ln(z) / T: damping ratio and natural frequency.
double pole_damping(std::complex<double> z, double sample_time_s);
double pole_natural_freq(std::complex<double> z, double sample_time_s);

struct CnfGains {
  double design_seek = 0.0;  // |r| the gains were designed for [output unit]
  Eigen::RowVectorXd F;      // (7)
  double G = 0.0;            // (8)
  Eigen::MatrixXd W;         // (9)
  Eigen::MatrixXd P;         // (9)
  double H = 0.0;            // (12), G_r of (41)
  Eigen::VectorXd Ge;        // (13): x_e = Ge r
  Eigen::RowVectorXd N;   // B'P(A + BF), the nonlinear gain of (25) (the printed "H" of (43)-(44))
  double beta = 0.0;      // (39): rho runs from 0 to -beta
  double rho_star = 0.0;  // 2 / (B'PB), Theorem 1
  double damping = 0.0;   // of A + BF (dominant pair)
  double natural_freq_rad_s = 0.0;
};

// Steps 2-3 of Sec. IV for a given F, W and beta: G, Ge, H, P, N, rho*.
CnfGains cnf_gains(const CnfDesignModel& m, const Eigen::RowVectorXd& F, const Eigen::MatrixXd& W,
                   double beta);

// The diagonal W (n = 2) for which B'P(A + BF) equals a given N; throws if none is positive
// definite.
Eigen::MatrixXd fit_diagonal_w(const CnfDesignModel& m, const Eigen::RowVectorXd& F,
                               const Eigen::RowVectorXd& N);

// Eigenvalues of A + B[F + rho N], eq. (38).
std::vector<std::complex<double>> cnf_poles(const CnfDesignModel& m, const CnfGains& g, double rho);

// The automated design procedure of Sec. IV, for the design model of order 2 and one seek length.
// Defaults reproduce the paper's two printed designs (see cnf_test):
//  1) F: pole placement at `damping` (the paper's 0.3) and the largest wn <= max_natural_freq_hz
//  (the paper's
//     150 Hz for 100 um) for which the linear part at the seek start, |F (x0 - x_e)|, stays within
//     input_fraction * u_max (Lemma 1's no-saturation condition; 0.97 gives the paper's 127 Hz at
//     300 um).
//  2) W = diag(1, q / wn^2) (position weight 1, velocity weight q in wn-normalised units; q = 2e-5
//  fits the
//     paper's W of 2.05e-5 (100 um) and 1.68e-5 (300 um)); P from (9).
//  3) beta by the root locus of A + B[F - beta N]: past the break-in point (both poles real), the
//  slower pole
//     moves back toward z = 1; beta is where it reaches s = -slow_pole_ratio * wn (the paper's
//     designs: 1.249 wn at 100 um, 1.268 wn at 300 um), at most rho*.
struct CnfDesignSpec {
  double damping = 0.3;
  double max_natural_freq_hz = 150.0;
  double input_fraction = 0.97;
  double velocity_weight = 2e-5;
  double slow_pole_ratio = 1.25;
};
CnfGains design_cnf(const CnfDesignModel& m, double seek_length, const CnfDesignSpec& spec);

// The root-locus step (3) alone, for gains F, N already designed.
double root_locus_beta(const CnfDesignModel& m, const CnfGains& g, double slow_pole_ratio);

// The paper's printed gains (43) (seek 100) and (44) (seek 300) on the model (40); W fitted, P from
// (9).
CnfGains paper_cnf_gains(const CnfDesignModel& m, int seek_um);

// rho of eq. (39) in our reading above; eps = (r - y) / (r - y0).
double cnf_rho(double beta, double normalized_error) noexcept;

// --- the law (real time) ---

struct CnfLawConfig {
  std::vector<CnfGains>
      schedule;  // sorted by design_seek; a seek uses the first entry with design_seek >= |r - y0|
  VelocityEstimatorParams estimator;
  double u_max = 0.0;        // [input unit]
  double input_limit = 0.0;  // the plant amplifier's limit, for sat(u) in the estimator; 0: none
  double sample_time_s = 0.0;
  int substeps = 1;
};

// Reads a controller YAML: law: cnf; exactly one of
//   gains:  [ { seek_length, F: [f1, f2], H: [n1, n2], beta }, ... ]   (printed gains; H is B'P(A +
//   BF)) design: { damping, max_natural_freq_hz, input_fraction, velocity_weight, slow_pole_ratio,
//             seek_lengths: [ ... ] | { from, to, count } }              (the Sec. IV procedure,
//             log-spaced)
// plus acceleration_constant (else measured on the plant), u_max (else the plant's input_limit),
// estimator.
CnfLawConfig load_cnf(const Config& c, const LawContext& ctx);

class CnfLaw final : public ControlLaw {
 public:
  explicit CnfLaw(const CnfLawConfig& c);
  std::string name() const override { return "cnf"; }
  void reset(double position) override;
  UpdateStatus update(const ControlInput& in, ControlOutput& out) noexcept override;
  // Full-state feedback from ControlInput::state (simulation studies: the paper's true-velocity
  // runs).
  void use_full_state(bool on) { state_.use_full_state(on); }
  // Test hook: rho forced to 0 (the linear law (7) alone).
  void disable_nonlinear_part(bool off) { linear_only_ = off; }
  const CnfLawConfig& config() const { return c_; }
  // The gains the current seek uses, the seek's start and rho at the last update.
  const CnfGains& active_gains() const { return c_.schedule[active_]; }
  double seek_start() const { return start_; }
  double last_rho() const { return rho_; }

 private:
  struct RtGains {  // the active entry in fixed-size form, order 2: x = [y, v]
    double F[2], N[2], Ge[2], H, beta;
  };
  void select(double target) noexcept;
  CnfLawConfig c_;
  std::vector<RtGains> rt_;
  StateSource state_;
  size_t active_ = 0;
  int64_t seek_id_ = -1;
  double start_ = 0.0, target_ = 0.0, rho_ = 0.0;
  double u_prev_sat_ = 0.0;
  bool linear_only_ = false;
};

}  // namespace hddservo::controller
