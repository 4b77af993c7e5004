#pragma once
// A discrete state-space controller given as matrices (`law: state_space`): the form a design in
// MATLAB/Octave/Python ends in (ss(A, B, C, D, Ts), scipy.signal.cont2discrete).
//
//   w_k = [s_1; ..; s_m],  s_j one of  error = r_k - y_k,  reference = r_k,  measurement = y_k,
//                                      feedforward = the reference's feed-forward current
//                                      (`inputs`, in order)
//   x_{k+1} = A x_k + B w_k,   v_k = C x_k + D w_k                                  at Ts = the
//   plant's T u_{k,i} = N(v_{k,0}) for i < n_u        (p = 1 output: held over the n_u
//   sub-samples), or u_{k,i} = N(v_{k,i})                    (p = n_u outputs: one per sub-sample,
//   a lifted design)
// in the plant's input unit [A]. N is the optional notch chain every law can take
// (controller/notch.hpp), run once per sub-sample at Tu = T / n_u; without notches u = v. n <=
// kMaxOrder states, m <= 4 inputs.
//
// Control-ahead (law.hpp), as pd_lead makes it: a current estimator on the plant's rigid body
// (smc.hpp's NominalErrorModel, acceleration constant measured on the plant's design model, double
// pole at `observer_pole`) follows the loop, corrected with y_k and predicted with the mean of the
// sample's applied sub-sample inputs. The predictions run the recursion above on copies of x and of
// the notch state, with y_{k+h} = the estimator's position and the references streamed ahead (the
// last held). Over a gap the matrices' state continues from the last answered sample (a drive's
// compensator over a missed servo sector, as ieej_baseline); the estimator is run on with what the
// plant applied (the plan sent, then its last input held). A plant that is not a rigid body at low
// frequency (ieej_v1's track-following model: a 90 Hz spring) is predicted on its own design model
// instead (PlantDesignModel::discrete: one sub-sample Tu, input delay in the state): a current
// estimator (Franklin, Powell & Workman sec. 8.2) on the lifted sample,
//   xbar_{k+1} = A_p^{n_u} xhat_k + sum_i A_p^{n_u-1-i} B_p sat(u_{k,i})    (the applied sub-sample
//   inputs) xhat_k     = xbar_k + L (y_k - C_p xbar_k),
// L the steady Kalman gain of the lifted model with input noise q_w B_s B_s' and measurement noise
// r_y (kPredictorProcessNoise, kPredictorMeasurementNoise; B_s = sum_i A_p^i B_p). The predictions
// run the matrices on with y_{k+h} = C_p xbar_{k+h}, the model stepped with the predicted inputs
// (zero innovation), as above; over a gap the model is run with the plan sent, then its last input
// held, for the periods the plant ran (law.hpp, periods_the_plant_ran).
//
// Configure-time checks (errors name the file, the line and the key): A square, n x n, 1 <= n <=
// kMaxOrder; B n x m; C p x n with p = 1 or n_u; D p x m; every entry finite; `Ts_s` the plant's
// sample time (to 1e-9 relative); spectral radius of A < 1 unless `allow_unstable: true` (a design
// with an integrator, z = 1, needs it); `output_unit`, if given, the plant's input unit.
#include <optional>
#include <string>
#include <vector>

#include "common/linalg.hpp"
#include "controller/law.hpp"
#include "controller/notch.hpp"
#include "controller/smc.hpp"

namespace hddservo::controller {

enum class StateSpaceSignal : int8_t { error, reference, measurement, feedforward };
inline constexpr int kMaxStateSpaceInputs = 4;
// The design-model predictor's Kalman weights: input noise [A^2] against measurement noise
// [track^2]. Their ratio sets how fast the estimate follows the measurement. On ieej_v1 the error
// dynamics (I - L C_p) A_s put 8 of the 15 poles at |z| <= 0.51 (the 90 Hz spring's among them,
// from 0.989), one at 0.82, the aliased 16.4 kHz pair at 0.974, and leave the weak 3 and 5 kHz
// modes (residues 0.01 and 0.03, which the measurement hardly sees) near their own 0.996 and
// 0.9996.
inline constexpr double kPredictorProcessNoise = 1.0;
inline constexpr double kPredictorMeasurementNoise = 1e-4;

// Fixed-capacity storage (linalg.hpp): update() never touches the heap, whatever n, m and p.
using StateSpaceB = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor,
                                  kMaxOrder, kMaxStateSpaceInputs>;
using StateSpaceC =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxSubsteps, kMaxOrder>;
using StateSpaceD = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor,
                                  kMaxSubsteps, kMaxStateSpaceInputs>;
using StateSpaceW =
    Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxStateSpaceInputs, 1>;
using StateSpaceV = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxSubsteps, 1>;

struct StateSpaceParams {
  Mat A;                                 // n x n
  StateSpaceB B;                         // n x m
  StateSpaceC C;                         // p x n
  StateSpaceD D;                         // p x m
  std::vector<StateSpaceSignal> inputs;  // m signals, in the order of B's and D's columns
  double sample_time_s = 0.0;            // Ts = the plant's T [s]
  int substeps = 1;                      // n_u
  double input_limit = 0.0;              // for the `saturated` flag only [input unit]
  std::vector<NotchSpec> notches;        // at Tu = T / n_u
  bool allow_unstable = false;
  // The predictor's rigid body [output unit / (s^2 input unit)]; 0: no control-ahead predictions.
  double prediction_acceleration_constant = 0.0;
  double observer_pole = 0.5;  // the predictor's estimator double pole, z in [0, 1)
  // The design-model predictor (no rigid body): the plant's sub-sample model (order 0: none) and
  // its current-estimator gain L on the lifted sample.
  DiscreteStateSpace prediction_model;
  Vec prediction_gain;
  // 1 / P(1) of the plant's design model when finite (a plant with a spring), else 0: reset(p)
  // holds p.
  double holding_current_per_unit = 0.0;  // [input unit / output unit]
  int order() const { return static_cast<int>(A.rows()); }
  int outputs() const { return static_cast<int>(C.rows()); }
};

// Keys: law, source, Ts_s, inputs, A, B, C, D, notches, allow_unstable, observer_pole, output_unit.
StateSpaceParams load_state_space(const Config& c, const LawContext& ctx);

const char* signal_name(StateSpaceSignal s) noexcept;

class StateSpaceLaw final : public ControlLaw {
 public:
  explicit StateSpaceLaw(const StateSpaceParams& p);
  std::string name() const override { return "state_space"; }
  // Starts in the equilibrium of a head at rest at `position` (error 0, reference = measurement =
  // position, no feed-forward): x = A x + B w with the output at the plant's holding current when A
  // has a pole at 1 (an integrator), the notches at that output.
  void reset(double position) override;
  UpdateStatus update(const ControlInput& in, ControlOutput& out) noexcept override;

  const StateSpaceParams& params() const { return p_; }
  const NotchChain& notches() const { return notches_; }
  const Vec& state() const { return x_; }
  // The design-model predictor's xbar_{k+1} after update() of sample k (empty without that
  // predictor).
  const Vec& predicted_plant_state() const { return xp_; }

 private:
  // w for measurement y and reference r.
  void signals(double y, const Reference& r, StateSpaceW& w) const noexcept;
  // One step of the recursion on state x (advanced), the sub-sample outputs into u[0..n_u);
  // `preview`: the notches' look-ahead copy instead of their state.
  void step(Vec& x, const StateSpaceW& w, double* u, bool preview) noexcept;
  void predict_ahead(const ControlInput& in, ControlOutput& out) noexcept;
  // The design-model predictor: u as the amplifier passes it; the model one sample on with the
  // sub-sample inputs u[0..n_u) (applied); the gap rule.
  double applied(double u) const noexcept;
  void model_predict(Vec& x, const double* u) noexcept;
  void model_catch_up(int64_t skipped) noexcept;

  StateSpaceParams p_;
  NotchChain notches_;
  Vec x_, x_next_, x_preview_;
  StateSpaceW w_;
  StateSpaceV v_;
  std::optional<SmcVelocityEstimator> predictor_;
  // The design-model predictor's state: xbar of the next sample after update(), its preview copy,
  // scratch; the inputs the plant applied last and the plan sent with the last answer.
  bool model_predictor_ = false;
  Vec xp_, xp_preview_, xp_scratch_;
  double last_applied_[kMaxSubsteps] = {};
  double planned_[kMaxAhead][kMaxSubsteps] = {};
  int n_planned_ = 0;
};

}  // namespace hddservo::controller
