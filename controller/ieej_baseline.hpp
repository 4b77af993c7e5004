#pragma once
// The IEEJ NSS benchmark's example track-following controller:
//
//   e_k = r_k - y_k                                           [track], at Ts
//   c(z) = C(z) e(z) + u_ff,   C(z) = (72 z^2 - 141.95 z + 70) / ((z^2 - z) * 1665)    [A / track]
//   u_{k,j} = N(z_u) c_k,  j = 0 .. n_u - 1                    [A], at Tu = Ts / n_u, c_k held
//
// C(z) is a PID-like compensator with an integrator (pole at z = 1) and a one-sample delay pole (z
// = 0); N is a cascade of second-order notches (controller/notch.hpp) run at the control rate Tu
// against the arm resonances near 4.1, 5.0, 8.2 and 12.3 kHz. The reference feed-forward current
// u_ff (0 in track following) enters before the notches, so it is filtered like the feedback.
//
// Multirate closure (for closed-loop eigenvalues): with the plant's sub-sample model P at Tu
// (x_p' = A_p x_p + B_p u, y = C_p x_p, delay folded in), the controller K at Ts and the notch
// chain N at Tu, on z_k = [x_p; x_c; x_n] at the sample instants:
//   c_k     = C_c x_c - D_c C_p x_p                       (r = 0)
//   x_c,k+1 = A_c x_c - B_c C_p x_p
//   w = [x_p; x_n]:  w^+ = M w + G c_k per sub-sample,  M = [[A_p, B_p C_n], [0, A_n]],  G = [B_p
//   D_n; B_n] w_{k+1} = M^{n_u} w_k + (sum_{j < n_u} M^j) G c_k
// which is z_{k+1} = Phi z_k; the loop is stable iff every eigenvalue of Phi lies inside the unit
// circle.
#include <vector>

#include "common/discretize.hpp"
#include "controller/law.hpp"
#include "controller/notch.hpp"

namespace hddservo::controller {

struct IeejBaselineParams {
  TransferFunction compensator;    // C(z) at Ts, descending powers of z [A / track]
  std::vector<NotchSpec> notches;  // designed at Tu = Ts / substeps
  bool use_feedforward = true;     // add the reference's feed-forward current before the notches
  double sample_time_s = 0.0;      // Ts [s]
  int substeps = 1;                // n_u
  double input_limit = 0.0;        // for the `saturated` flag only [A]
};

IeejBaselineParams load_ieej_baseline(const Config& c, const PlantInfo& plant);

class IeejBaselineLaw final : public ControlLaw {
 public:
  // `model` (may be null) supplies the holding current p / P(0) used by reset(p) when the plant has
  // a finite DC gain (ieej_v1 track-following model: mode 1 is a 90 Hz spring, see
  // plant/ieej_model.hpp).
  IeejBaselineLaw(const IeejBaselineParams& p, const DiscreteStateSpace* sub_sample_plant);
  std::string name() const override { return "ieej_baseline"; }
  // Starts in the equilibrium that holds the head at `position`: e = 0, integrator and notches at
  // the holding current (0 when the plant has a rigid body or no model was given).
  void reset(double position) override;
  UpdateStatus update(const ControlInput& in, ControlOutput& out) noexcept override;

  const DiscreteStateSpace& compensator() const { return compensator_; }   // at Ts
  const NotchChain& notches() const { return notches_; }                   // at Tu
  double holding_current_per_track() const { return holding_per_track_; }  // [A / track]

 private:
  IeejBaselineParams p_;
  DiscreteStateSpace compensator_;
  NotchChain notches_;
  Vec xc_, scratch_;
  Vec compensator_rest_unit_;  // x_c with x_c = A_c x_c, C_c x_c = 1 (integrator holding 1 A)
  double holding_per_track_ = 0.0;
  double notch_dc_gain_ = 1.0;  // N(1), the notch chain's gain at DC
};

// Phi of the header's multirate closure. `plant_tu` must have D = 0 (strictly proper sampled
// plant).
Eigen::MatrixXd multirate_closed_loop(const DiscreteStateSpace& compensator_ts,
                                      const DiscreteStateSpace& notch_tu,
                                      const DiscreteStateSpace& plant_tu, int substeps);
// max |eig(Phi)|.
double spectral_radius(const Eigen::MatrixXd& phi);

}  // namespace hddservo::controller
