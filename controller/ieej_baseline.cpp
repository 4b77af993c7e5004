#include "controller/ieej_baseline.hpp"

#include <cmath>
#include <stdexcept>

namespace hddservo::controller {

IeejBaselineParams load_ieej_baseline(const Config& c, const PlantInfo& plant) {
  c.expect_only({"law", "source", "numerator", "denominator", "notches", "use_feedforward"});
  IeejBaselineParams p;
  p.sample_time_s = plant.sample_time_s;
  p.substeps = plant.control_substeps;
  p.input_limit = plant.input_limit;
  p.compensator.num = c.numbers("numerator");
  p.compensator.den = c.numbers("denominator");
  if (p.compensator.den.empty() || p.compensator.den.front() == 0.0)
    c.fail("denominator", "expected a non-empty list with a non-zero leading coefficient");
  if (p.compensator.num.empty() || p.compensator.num.size() > p.compensator.den.size())
    c.fail("numerator",
           "expected a proper compensator (no more coefficients than the denominator)");
  p.use_feedforward = c.boolean("use_feedforward", true);
  p.notches = load_notch_list(c, p.sample_time_s, p.substeps);
  return p;
}

IeejBaselineLaw::IeejBaselineLaw(const IeejBaselineParams& p,
                                 const DiscreteStateSpace* sub_sample_plant)
    : p_(p),
      compensator_(realize(p.compensator, p.sample_time_s)),
      notches_(p.notches, p.sample_time_s / p.substeps) {
  const int nc = compensator_.order();
  xc_ = Vec::Zero(nc);
  scratch_ = Vec::Zero(nc);
  compensator_rest_unit_ = Vec::Zero(nc);
  // A state the compensator keeps with e = 0 and that outputs 1 A: (I - A_c) x = 0, C_c x = 1.
  // Exists only when C(z) has a pole at z = 1 (the benchmark's does).
  if (nc > 0) {
    Eigen::MatrixXd M(nc + 1, nc);
    M.topRows(nc) = Eigen::MatrixXd::Identity(nc, nc) - Eigen::MatrixXd(compensator_.A);
    M.bottomRows(1) = Eigen::RowVectorXd(compensator_.C);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(nc + 1);
    rhs(nc) = 1.0;
    const Eigen::VectorXd x = M.colPivHouseholderQr().solve(rhs);
    if ((M * x - rhs).norm() < 1e-9) compensator_rest_unit_ = x;
  }
  // Holding current per track, 1 / P(0), from the sub-sample model (ZOH keeps the DC gain).
  if (sub_sample_plant != nullptr) {
    const DiscreteStateSpace& plant = *sub_sample_plant;
    const int n = plant.order();
    const Eigen::MatrixXd I_A = Eigen::MatrixXd::Identity(n, n) - Eigen::MatrixXd(plant.A);
    Eigen::FullPivLU<Eigen::MatrixXd> lu(I_A);
    lu.setThreshold(1e-10);
    if (lu.isInvertible()) {
      const double dc =
          Eigen::RowVectorXd(plant.C).dot(lu.solve(Eigen::VectorXd(plant.B))) + plant.D;
      if (std::isfinite(dc) && dc != 0.0) holding_per_track_ = 1.0 / dc;
    }
  }
  notch_dc_gain_ = notches_.response(0.0).real();
  reset(0.0);
}

void IeejBaselineLaw::reset(double position) {
  // The plant at rest at `position` needs the holding current u_h = p / P(0) at the notches'
  // output. With e = 0 held the compensator outputs its integrator's c0 and the notches, at rest,
  // N(1) c0: so c0 = u_h / N(1) (the benchmark's given notches have N(1) = 0.99994, not 1; a notch
  // at DC, N(1) = 0, cannot pass a holding current and is left at u_h).
  const double u_hold = holding_per_track_ * position;
  const double c0 = std::abs(notch_dc_gain_) > 1e-12 ? u_hold / notch_dc_gain_ : u_hold;
  xc_ = compensator_rest_unit_ * c0;
  notches_.reset_to_constant(c0);
}

UpdateStatus IeejBaselineLaw::update(const ControlInput& in, ControlOutput& out) noexcept {
  out.n_u = p_.substeps;
  if (!std::isfinite(in.measured) || !std::isfinite(in.reference.position)) {
    for (int i = 0; i < out.n_u; ++i) out.u[i] = 0.0;
    return UpdateStatus::bad_input;
  }
  const double e = in.reference.position - in.measured;
  double c = compensator_.output(xc_, e);
  compensator_.step(xc_, e, scratch_);
  if (p_.use_feedforward) c += in.reference.feedforward;
  bool saturated = false;
  for (int i = 0; i < out.n_u; ++i) {
    out.u[i] = notches_.step(c);  // c_k held over the n_u sub-samples, the notch runs at Tu
    saturated = saturated || (p_.input_limit > 0.0 && std::abs(out.u[i]) > p_.input_limit);
  }
  out.mode = in.reference.seeking ? LawMode::seek : LawMode::follow;
  out.saturated = saturated;
  return UpdateStatus::ok;
}

Eigen::MatrixXd multirate_closed_loop(const DiscreteStateSpace& K, const DiscreteStateSpace& N,
                                      const DiscreteStateSpace& P, int n_u) {
  if (P.D != 0.0)
    throw std::invalid_argument("multirate_closed_loop: the sampled plant must have D = 0");
  if (n_u < 1) throw std::invalid_argument("multirate_closed_loop: substeps must be >= 1");
  const int np = P.order(), nc = K.order(), nn = N.order();
  const int nw = np + nn, nz = np + nc + nn;
  const Eigen::MatrixXd Ap = P.A, An = N.A, Ac = K.A;
  const Eigen::VectorXd Bp = P.B, Bn = N.B, Bc = K.B;
  const Eigen::RowVectorXd Cp = P.C, Cn = N.C, Cc = K.C;

  // Sub-sample map on w = [x_p; x_n] with c held: w^+ = M w + G c.
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(nw, nw);
  M.topLeftCorner(np, np) = Ap;
  M.topRightCorner(np, nn) = Bp * Cn;
  M.bottomRightCorner(nn, nn) = An;
  Eigen::VectorXd G(nw);
  G.head(np) = Bp * N.D;
  G.tail(nn) = Bn;
  Eigen::MatrixXd Mn = Eigen::MatrixXd::Identity(nw, nw), S = Eigen::MatrixXd::Zero(nw, nw);
  for (int j = 0; j < n_u; ++j) {
    S += Mn;  // sum_{j < n_u} M^j
    Mn = M * Mn;
  }
  const Eigen::VectorXd H = S * G;

  // c_k = Kz z with z = [x_p; x_c; x_n] (r = 0, e = -y = -C_p x_p).
  Eigen::RowVectorXd Kz = Eigen::RowVectorXd::Zero(nz);
  Kz.head(np) = -K.D * Cp;
  Kz.segment(np, nc) = Cc;

  Eigen::MatrixXd Phi = Eigen::MatrixXd::Zero(nz, nz);
  // w rows: Mn acting on the w part of z, plus H c.
  Eigen::MatrixXd Mz = Eigen::MatrixXd::Zero(nw, nz);
  Mz.leftCols(np) = Mn.leftCols(np);
  Mz.rightCols(nn) = Mn.rightCols(nn);
  Mz += H * Kz;
  Phi.topRows(np) = Mz.topRows(np);
  Phi.bottomRows(nn) = Mz.bottomRows(nn);
  // Compensator rows.
  Phi.block(np, 0, nc, np) = -Bc * Cp;
  Phi.block(np, np, nc, nc) = Ac;
  return Phi;
}

double spectral_radius(const Eigen::MatrixXd& phi) {
  if (phi.size() == 0) return 0.0;
  return phi.eigenvalues().cwiseAbs().maxCoeff();
}

}  // namespace hddservo::controller
