#include "controller/two_dof.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "common/discretize.hpp"
#include "controller/riccati.hpp"
#include "controller/velocity_estimator.hpp"

namespace hddservo::controller {
namespace {

// The rigid-body design model y'' = a u of one sub-sample Tu with the input delay tau folded in,
// and its position, velocity and "current" (delayed input, if any) rows.
DiscreteStateSpace rigid_body_design_model(double a, double Tu, double tau, Eigen::MatrixXd& S) {
  ContinuousStateSpace cs;
  cs.A = Eigen::MatrixXd{{0.0, 1.0}, {0.0, 0.0}};
  cs.B = Eigen::VectorXd{{0.0, a}};
  cs.C = Eigen::RowVectorXd{{1.0, 0.0}};
  const DiscreteStateSpace d = tau > 0.0 ? zoh_with_input_delay(cs, Tu, tau) : zoh(cs, Tu);
  const int n = d.order();
  S = Eigen::MatrixXd::Zero(3, n);
  S(0, 0) = 1.0;
  S(1, 1) = 1.0;
  if (n == 3) S(2, 2) = 1.0;
  return d;
}

}  // namespace

TwoDofParams load_two_dof(const Config& c, const LawContext& ctx) {
  c.expect_only(
      {"law", "lqr", "observer", "source", "design_model", "acceleration_constant", "notches"});
  if (!ctx.model.linear) c.fail("law", "two_dof needs a linear plant model");
  const ContinuousPlantDesign& spec = *ctx.model.linear;
  TwoDofParams p;
  p.substeps = ctx.plant.control_substeps;
  p.input_limit = ctx.plant.input_limit;
  const TwoDofDesignModel design =
      c.enumerated("design_model", TwoDofDesignModel::plant, two_dof_design_model_names());
  Eigen::MatrixXd S;
  if (design == TwoDofDesignModel::rigid_body) {
    const double a = load_acceleration_constant(c, ctx.model);
    const double Tu = ctx.plant.sample_time_s / p.substeps;
    if (!(spec.input_delay_s < Tu))
      c.fail("design_model", "the plant's input delay must be shorter than Tu = T / n_u");
    p.plant = rigid_body_design_model(a, Tu, spec.input_delay_s, S);
    p.notches = load_notch_list(c, ctx.plant.sample_time_s, p.substeps);
  } else {
    if (c.has("acceleration_constant") || c.has("notches"))
      c.fail(c.has("notches") ? "notches" : "acceleration_constant",
             "applies to design_model: rigid_body only");
    p.plant = ctx.model.discrete;
    const int n = p.plant.order();
    const int nc = static_cast<int>(spec.continuous.A.rows());
    // Rows of position [output unit], velocity [output unit / s] and current [A] on the discrete
    // state.
    S = Eigen::MatrixXd::Zero(3, n);
    S.row(0) = Eigen::RowVectorXd(p.plant.C);
    if (spec.velocity_row.size() == nc) S.block(1, 0, 1, nc) = spec.velocity_row;
    if (spec.current_row.size() == nc) S.block(2, 0, 1, nc) = spec.current_row;
  }
  const int n = p.plant.order();
  if (S.row(1).norm() == 0.0) c.fail("law", "two_dof needs a plant with a velocity state");
  const bool has_current = S.row(2).norm() > 0.0;

  const Config lqr = c.at("lqr");
  lqr.expect_only({"q_position", "q_velocity", "q_current", "r_input"});
  const double qp = lqr.number("q_position", Range::positive());
  const double qv = lqr.number("q_velocity", 0.0, Range::non_negative());
  const double qi = lqr.number("q_current", 0.0, Range::non_negative());
  const double ru = lqr.number("r_input", Range::positive());
  const Config obs = c.at("observer");
  obs.expect_only({"process_noise", "measurement_noise"});
  const double qw = obs.number("process_noise", Range::positive());
  const double ry = obs.number("measurement_noise", Range::positive());

  // The lifted one-sample model (u held over the n_u sub-samples), the one K and L act on.
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(n, n);
  Eigen::VectorXd B = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < p.substeps; ++i) {
    B = Eigen::MatrixXd(p.plant.A) * B + Eigen::VectorXd(p.plant.B);
    A = Eigen::MatrixXd(p.plant.A) * A;
  }
  const Eigen::RowVectorXd C = Eigen::RowVectorXd(p.plant.C);
  Eigen::MatrixXd Q = qp * S.row(0).transpose() * S.row(0) + qv * S.row(1).transpose() * S.row(1) +
                      qi * S.row(2).transpose() * S.row(2) +
                      1e-12 * Eigen::MatrixXd::Identity(n, n);
  Eigen::MatrixXd P = dare(A, B, Q, ru);
  const Eigen::RowVectorXd K = (B.transpose() * P * A) / (ru + (B.transpose() * P * B)(0, 0));
  // Kalman (dual): a-priori covariance Z from the dual Riccati equation, then L = Z C' (C Z C' +
  // ry)^-1.
  const Eigen::MatrixXd Qn = qw * B * B.transpose() + 1e-12 * Eigen::MatrixXd::Identity(n, n);
  const Eigen::MatrixXd Z = dare(A.transpose(), C.transpose(), Qn, ry);
  const Eigen::VectorXd L = Z * C.transpose() / ((C * Z * C.transpose())(0, 0) + ry);
  p.K = K;
  p.L = L;
  // Reference map: with a current state, S is square for a 3-state model and M = S^{-1}; otherwise
  // the minimum-norm right inverse (current ignored when the model has no current state).
  Eigen::MatrixXd Su = has_current ? S : Eigen::MatrixXd(S.topRows(2));
  Eigen::MatrixXd Mi = Su.completeOrthogonalDecomposition().pseudoInverse();
  p.M = Mat::Zero(n, 3);
  p.M.leftCols(Su.rows()) = Mi;
  return p;
}

TwoDofLaw::TwoDofLaw(const TwoDofParams& p)
    : p_(p),
      notch_(p.notches, p.plant.sample_time_s),
      ref_position_notch_(p.notches, p.plant.sample_time_s * p.substeps),
      ref_velocity_notch_(p.notches, p.plant.sample_time_s * p.substeps) {
  const int n = p_.plant.order();
  xhat_ = Vec::Zero(n);
  xref_ = Vec::Zero(n);
  scratch_ = Vec::Zero(n);
  r3_ = Vec::Zero(3);
  xpred_ = Vec::Zero(n);
}

void TwoDofLaw::reset(double position) {
  r3_ << position, 0.0, 0.0;
  xhat_.noalias() = p_.M * r3_;
  for (double& u : last_u_) u = 0.0;
  notch_.reset();
  ref_position_notch_.reset_to_constant(position);
  ref_velocity_notch_.reset();
  first_ = true;
  n_planned_ = 0;  // a plan made before the reset is no one's input
}

UpdateStatus TwoDofLaw::update(const ControlInput& in, ControlOutput& out) noexcept {
  out.n_u = p_.substeps;
  if (!std::isfinite(in.measured) || !std::isfinite(in.reference.position) ||
      !std::isfinite(in.reference.feedforward)) {
    for (int i = 0; i < out.n_u; ++i) out.u[i] = 0.0;
    return UpdateStatus::bad_input;
  }
  if (!first_) {
    // Prediction over the period after the last answer, with the input it applied.
    for (int i = 0; i < p_.substeps; ++i) p_.plant.step(xhat_, last_u_[i], scratch_);
    // Through a gap (law.hpp, ControlInput::skipped) the plant ran every period: the plan sent
    // with the last answer, sample by sample, then its last input held. The estimate is predicted
    // with those inputs, xhat <- A xhat + B u_j for each of the n = periods_the_plant_ran periods,
    // and through the plan the notches (input and references) take the steps they would have
    // taken had the law been asked at each of those samples and measured what it predicted. So
    // the answer after the gap continues the filtered signals the plant had. Beyond the plan the
    // plant holds its last input, and so does the estimate (last_u_ keeps the plan's last entry).
    const int64_t ran = periods_the_plant_ran(in.skipped);
    for (int64_t j = 0; j < ran; ++j) {
      if (j < n_planned_) {
        const PlannedSample& s = plan_[j];
        (void)ref_position_notch_.step(s.ref_position);
        (void)ref_velocity_notch_.step(s.ref_velocity);
        for (int i = 0; i < p_.substeps; ++i) {
          (void)notch_.step(s.notch_input);
          last_u_[i] = s.applied[i];
        }
      }
      for (int i = 0; i < p_.substeps; ++i) p_.plant.step(xhat_, last_u_[i], scratch_);
    }
  }
  n_planned_ = 0;  // used once
  first_ = false;
  const double innovation = in.measured - p_.plant.C.dot(xhat_);
  xhat_ += p_.L * innovation;  // measurement update
  // The plant is fed N{u_ff + ...}, so for the rigid body (LTI, N and P commute) the position and
  // velocity it can follow are N{r_position} and N{r_velocity}: the references pass through the
  // same notches.
  r3_ << ref_position_notch_.step(in.reference.position),
      ref_velocity_notch_.step(in.reference.velocity), in.reference.current;
  xref_.noalias() = p_.M * r3_;
  scratch_ = xref_ - xhat_;
  const double feedback = p_.K.dot(scratch_);
  if (!std::isfinite(feedback)) return UpdateStatus::diverged;
  out.saturated = false;
  for (int i = 0; i < out.n_u; ++i) {
    // The notch chain (empty for design_model: plant) runs once per sub-sample on the held input.
    const double u = notch_.step(in.reference.feedforward + feedback);
    const double applied =
        p_.input_limit > 0.0 ? std::clamp(u, -p_.input_limit, p_.input_limit) : u;
    out.u[i] = u;
    last_u_[i] = applied;
    out.saturated = out.saturated || applied != u;
  }
  out.mode = in.reference.seeking ? LawMode::seek : LawMode::follow;
  if (in.predictions_wanted) predict_ahead(in, out);
  return UpdateStatus::ok;
}

void TwoDofLaw::predict_ahead(const ControlInput& in, ControlOutput& out) noexcept {
  // Control-ahead: u_{k+h}, h = 1..kMaxAhead, as the law would compute them if every measurement
  // from y_{k+1} on equalled its prediction, i.e. with the innovations zero: xhat_{k+h} = the model
  // stepped from xhat_k with the inputs applied (then predicted) sample by sample; r_{k+h} from the
  // stream, the last one streamed held beyond it.
  xpred_ = xhat_;
  const double* applied = last_u_;
  double predicted_applied[kMaxSubsteps];
  ref_position_notch_.preview_begin();
  ref_velocity_notch_.preview_begin();
  notch_.preview_begin();
  const Reference* r = &in.reference;
  out.n_ahead = 0;
  for (int h = 0; h < kMaxAhead; ++h) {
    for (int i = 0; i < p_.substeps; ++i) p_.plant.step(xpred_, applied[i], scratch_);
    if (h < in.ahead_count) r = &in.ahead[h];
    r3_ << ref_position_notch_.preview_step(r->position),
        ref_velocity_notch_.preview_step(r->velocity), r->current;
    scratch_.noalias() = p_.M * r3_;
    scratch_ -= xpred_;
    const double feedback = p_.K.dot(scratch_);
    PlannedSample& planned = plan_[h];
    planned.notch_input = r->feedforward + feedback;
    planned.ref_position = r->position;
    planned.ref_velocity = r->velocity;
    bool finite = true;
    for (int i = 0; i < out.n_u; ++i) {
      const double u = notch_.preview_step(planned.notch_input);
      finite = finite && std::isfinite(u);
      predicted_applied[i] =
          p_.input_limit > 0.0 ? std::clamp(u, -p_.input_limit, p_.input_limit) : u;
      // What the plant would apply: the amplifier's limit bounds every prediction whatever the
      // state.
      out.u_ahead[h][i] = predicted_applied[i];
      planned.applied[i] = predicted_applied[i];
    }
    if (!finite) return;  // keep the finite ones
    applied = predicted_applied;
    out.n_ahead = h + 1;
    n_planned_ = h + 1;
  }
}

}  // namespace hddservo::controller
