#pragma once
// 2-DOF tracking law for a seek reference generator that streams the whole reference state
// (Shim & Morris, Fig. 10: the profile's current is the feed-forward, position and velocity
// go to the feedback controller; the paper leaves the feedback design open).
//
// Estimator (current estimator, Franklin, Powell & Workman sec. 8.2), on the plant's own discrete
// model (A, B, C) at T / n_u:
//   xbar_k = A^{n_u} xhat_{k-1} + sum_i A^{n_u-1-i} B sat(u_{k-1,i})      (prediction, applied
//   inputs) xhat_k = xbar_k + L (y_k - C xbar_k)                                  (measurement
//   update)
// Reference state from the streamed reference r = [position, velocity, current]:
//   xref_k = M r_k,  M = S^+ with S = [C; velocity row; current row] (exact inverse for a 3-state
//   model)
// Control, feed-forward plus state feedback on the reference error:
//   u_k = u_ff,k + K (xref_k - xhat_k)
// K is the steady LQR gain for Q = q_p C^T C + q_v V^T V + q_i I^T I (the same rows), R = r_u;
// L is the steady Kalman gain with process noise q_w B B^T and measurement noise r_y. Both are
// designed on the lifted model of one sample with u held over its n_u sub-samples,
//   A_s = A^{n_u},  B_s = sum_{i<n_u} A^i B,
// which is how the law applies them (exact for every n_u).
//
// design_model (YAML key):
//  - plant (default): the plant's own full-order model (vcm_emf: position, velocity, current).
//  - rigid_body: y'' = a u with the plant's input delay folded into the state by ZOH (states
//  position,
//    velocity and the delayed input), the current row being the delayed input; the plant's
//    resonances are left to a notch chain N on the whole input, run at Tu = T / n_u, and the same
//    notches on the position and velocity references (at T), so that the references stay ones the
//    notched input can produce:
//      u_i = N{u_ff + K (M [N{r_pos}; N{r_vel}; r_cur] - xhat)}_i.
//    Why: on ieej_v1 the 4.1 kHz arm mode has the rigid body's residue and 2 % damping (a 1.9 ms
//    decay); a profile's current steps ring it by more than the settle band, and a feedback notched
//    there cannot damp it. Notching the feed-forward removes the excitation; notching the
//    references keeps them consistent (y = P N u_ff = N P u_ff = N r for the rigid body), so the
//    feedback does not fight it. A full-order reference map instead would ask the feedback to track
//    resonance states the profile never defined.
#include "controller/law.hpp"
#include "controller/notch.hpp"

namespace hddservo::controller {

// design_model (above): the plant's own model, or the rigid body with notches.
enum class TwoDofDesignModel { plant, rigid_body };
inline const EnumNames<TwoDofDesignModel>& two_dof_design_model_names() {
  static const EnumNames<TwoDofDesignModel> names{{TwoDofDesignModel::plant, "plant"},
                                                  {TwoDofDesignModel::rigid_body, "rigid_body"}};
  return names;
}

struct TwoDofParams {
  DiscreteStateSpace plant;  // one sub-sample
  RowVec K;                  // [input unit per state unit]
  Vec L;                     // current-estimator gain
  Mat M;                     // reference -> state (n x 3)
  double input_limit = 0.0;  // the amplifier saturation the estimator applies to its input copy
  int substeps = 1;
  std::vector<NotchSpec> notches;  // on the feedback term, at Tu (rigid_body design model)
};

TwoDofParams load_two_dof(const Config& c, const LawContext& ctx);

class TwoDofLaw final : public ControlLaw {
 public:
  explicit TwoDofLaw(const TwoDofParams& p);
  std::string name() const override { return "two_dof"; }
  void reset(double position) override;
  UpdateStatus update(const ControlInput& in, ControlOutput& out) noexcept override;
  // Fills out.u_ahead / n_ahead (see ControlOutput) after update() has computed u_k.
  void predict_ahead(const ControlInput& in, ControlOutput& out) noexcept;

  const TwoDofParams& params() const { return p_; }
  const Vec& estimate() const { return xhat_; }

 private:
  TwoDofParams p_;
  NotchChain notch_;                                    // on the input, at Tu
  NotchChain ref_position_notch_, ref_velocity_notch_;  // on the references, at T
  Vec xhat_, xref_, scratch_, r3_, xpred_;
  double last_u_[kMaxSubsteps] = {};
  bool first_ = true;
  // The plan sent with the last answer (predict_ahead), for a gap (update): per sample ahead, what
  // the plant applies and what the law would have fed its notches with zero innovation.
  struct PlannedSample {
    double applied[kMaxSubsteps] =
        {};                    // the plant's input per sub-sample, after the amplifier limit
    double notch_input = 0.0;  // u_ff + feedback, into the input notches (n_u steps)
    double ref_position = 0.0, ref_velocity = 0.0;  // into the reference notches (one step)
  };
  PlannedSample plan_[kMaxAhead] = {};
  int n_planned_ = 0;
};

}  // namespace hddservo::controller
