#include "controller/state_space.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "controller/riccati.hpp"

namespace hddservo::controller {
namespace {

std::string dims(long rows, long cols) {
  return std::to_string(rows) + " x " + std::to_string(cols);
}

// A matrix key of a law YAML, rows x cols: a list of rows, each a list of cols numbers. Also taken:
// a single number for 1 x 1, and a flat list of numbers for a row (rows = 1) or a column (cols =
// 1). Every entry must be a finite number (Config::as_number refuses .nan and .inf at its line).
template <class Matrix>
Matrix read_matrix(const Config& law, const std::string& key, long rows, long cols,
                   const std::string& why) {
  const Config m = law.at(key);
  Matrix out = Matrix::Zero(rows, cols);
  const std::string expected = "expected " + dims(rows, cols) + " (" + why + ")";
  if (!m.is_sequence()) {
    if (rows == 1 && cols == 1 && m.node().IsScalar()) {
      out(0, 0) = m.as_number();
      return out;
    }
    m.fail(expected + ", as a list of rows");
  }
  const bool flat = m.size() > 0 && !m.at(size_t{0}).is_sequence();
  if (flat) {
    if (rows != 1 && cols != 1)
      m.fail(expected + ", as a list of " + std::to_string(rows) + " rows, got a flat list");
    const long len = rows * cols;
    if (static_cast<long>(m.size()) != len)
      m.fail(expected + ", got a list of " + std::to_string(m.size()) + " numbers");
    for (long i = 0; i < len; ++i)
      out(rows == 1 ? 0 : i, rows == 1 ? i : 0) = m.at(static_cast<size_t>(i)).as_number();
    return out;
  }
  if (static_cast<long>(m.size()) != rows)
    m.fail(expected + ", got " + std::to_string(m.size()) + " rows");
  for (long i = 0; i < rows; ++i) {
    const Config row = m.at(static_cast<size_t>(i));
    if (!row.is_sequence() || static_cast<long>(row.size()) != cols)
      row.fail(expected + ": row " + std::to_string(i) + " must hold " + std::to_string(cols) +
               " numbers");
    for (long j = 0; j < cols; ++j) out(i, j) = row.at(static_cast<size_t>(j)).as_number();
  }
  return out;
}

StateSpaceSignal parse_signal(const Config& item) {
  const std::string s = item.node().IsScalar() ? item.node().as<std::string>() : "";
  if (s == "error") return StateSpaceSignal::error;
  if (s == "reference") return StateSpaceSignal::reference;
  if (s == "measurement") return StateSpaceSignal::measurement;
  if (s == "feedforward") return StateSpaceSignal::feedforward;
  item.fail("expected one of error, reference, measurement, feedforward, got \"" + s + "\"");
}

// 1 / P(1) of the sub-sample design model (ZOH keeps the DC gain), 0 when P has a pole at 1 or no
// gain.
double holding_current_per_unit(const DiscreteStateSpace& plant) {
  const int n = plant.order();
  if (n == 0) return 0.0;
  Eigen::FullPivLU<Eigen::MatrixXd> lu(Eigen::MatrixXd::Identity(n, n) - Eigen::MatrixXd(plant.A));
  lu.setThreshold(1e-10);
  if (!lu.isInvertible()) return 0.0;
  const double dc = Eigen::RowVectorXd(plant.C).dot(lu.solve(Eigen::VectorXd(plant.B))) + plant.D;
  return std::isfinite(dc) && dc != 0.0 ? 1.0 / dc : 0.0;
}

}  // namespace

const char* signal_name(StateSpaceSignal s) noexcept {
  switch (s) {
    case StateSpaceSignal::error:
      return "error";
    case StateSpaceSignal::reference:
      return "reference";
    case StateSpaceSignal::measurement:
      return "measurement";
    case StateSpaceSignal::feedforward:
      return "feedforward";
  }
  return "?";
}

StateSpaceParams load_state_space(const Config& c, const LawContext& ctx) {
  const PlantInfo& plant = ctx.plant;
  c.expect_only({"law", "source", "Ts_s", "inputs", "A", "B", "C", "D", "notches", "allow_unstable",
                 "observer_pole", "output_unit"});
  StateSpaceParams p;
  p.sample_time_s = plant.sample_time_s;
  p.substeps = plant.control_substeps;
  p.input_limit = plant.input_limit;
  const double ts = c.number("Ts_s", Range::positive());
  if (std::abs(ts / plant.sample_time_s - 1.0) > 1e-9)
    c.fail("Ts_s", "expected the rate the law runs at, the plant's sample time T = " +
                       std::to_string(plant.sample_time_s) + " s, got " + std::to_string(ts) +
                       " s (a design at another rate must be resampled)");
  if (c.has("output_unit") && c.string("output_unit") != plant.input_unit)
    c.fail("output_unit", "expected the plant's input unit \"" + plant.input_unit + "\", got \"" +
                              c.string("output_unit") + "\"");

  const Config inputs = c.at("inputs");
  if (!inputs.is_sequence() || inputs.size() == 0 || inputs.size() > kMaxStateSpaceInputs)
    inputs.fail("expected a list of 1 to " + std::to_string(kMaxStateSpaceInputs) +
                " signals among error, reference, measurement, feedforward");
  for (size_t i = 0; i < inputs.size(); ++i) p.inputs.push_back(parse_signal(inputs.at(i)));
  const long m = static_cast<long>(p.inputs.size());

  const Config a = c.at("A");
  const long n = a.is_sequence() ? static_cast<long>(a.size()) : 0;
  if (n < 1 || n > kMaxOrder)
    a.fail("expected a square matrix as a list of 1 to " + std::to_string(kMaxOrder) + " rows");
  p.A = read_matrix<Mat>(c, "A", n, n, "A is square, n x n with n its number of rows");
  p.B = read_matrix<StateSpaceB>(c, "B", n, m,
                                 "n x m: one row per state, one column per input in `inputs`");
  const Config cm = c.at("C");
  const long rows =
      !cm.is_sequence()
          ? 1
          : (cm.size() > 0 && cm.at(size_t{0}).is_sequence() ? static_cast<long>(cm.size()) : 1);
  if (rows != 1 && rows != p.substeps)
    cm.fail("expected 1 output (held over the plant's " + std::to_string(p.substeps) +
            " sub-samples) or " + std::to_string(p.substeps) + " (one per sub-sample), got " +
            std::to_string(rows) + " rows");
  p.C =
      read_matrix<StateSpaceC>(c, "C", rows, n, "p x n: one row per output, one column per state");
  p.D = read_matrix<StateSpaceD>(c, "D", rows, m,
                                 "p x m: one row per output of C, one column per input");

  p.allow_unstable = c.boolean("allow_unstable", false);
  const double radius = Eigen::MatrixXd(p.A).eigenvalues().cwiseAbs().maxCoeff();
  if (!(radius < 1.0) && !p.allow_unstable)
    c.fail("A",
           "expected a stable controller (spectral radius < 1), got a largest pole with |z| = " +
               std::to_string(radius) +
               "; a design with an integrator (z = 1) or an unstable controller needs "
               "`allow_unstable: true`");
  p.notches = load_notch_list(c, p.sample_time_s, p.substeps);
  p.observer_pole = c.number("observer_pole", p.observer_pole, Range{0.0, 1.0, false});
  try {
    p.prediction_acceleration_constant = measured_acceleration_constant(ctx.model);
  } catch (const std::invalid_argument&) {
    p.prediction_acceleration_constant = 0.0;  // not a rigid body at low frequency: no predictions
  }
  p.holding_current_per_unit = holding_current_per_unit(ctx.model.discrete);
  const DiscreteStateSpace& model = ctx.model.discrete;
  if (p.prediction_acceleration_constant == 0.0 && model.order() > 0 && model.D == 0.0) {
    // The lifted sample A_s = A_p^{n_u}, B_s = sum_i A_p^i B_p (an input noise held over the
    // sample) and its steady Kalman gain L = Z C' / (C Z C' + r_y), Z the a-priori covariance of
    // the dual Riccati equation.
    const int n = model.order();
    Eigen::MatrixXd A = Eigen::MatrixXd::Identity(n, n);
    Eigen::VectorXd B = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < p.substeps; ++i) {
      B = Eigen::MatrixXd(model.A) * B + Eigen::VectorXd(model.B);
      A = Eigen::MatrixXd(model.A) * A;
    }
    const Eigen::RowVectorXd C = Eigen::RowVectorXd(model.C);
    const Eigen::MatrixXd Q =
        kPredictorProcessNoise * B * B.transpose() + 1e-12 * Eigen::MatrixXd::Identity(n, n);
    try {
      const Eigen::MatrixXd Z = dare(A.transpose(), C.transpose(), Q, kPredictorMeasurementNoise);
      const Eigen::VectorXd L =
          Z * C.transpose() / ((C * Z * C.transpose())(0, 0) + kPredictorMeasurementNoise);
      if (L.allFinite()) {
        p.prediction_model = model;
        p.prediction_gain = L;
      }
    } catch (const std::invalid_argument&) {
      // no steady predictor for this model: no predictions (the plant holds)
    }
  }
  return p;
}

StateSpaceLaw::StateSpaceLaw(const StateSpaceParams& p)
    : p_(p), notches_(p.notches, p.sample_time_s / p.substeps) {
  if (p_.order() < 1 || p_.order() > kMaxOrder || p_.B.rows() != p_.order() ||
      p_.C.cols() != p_.order() || p_.B.cols() != static_cast<long>(p_.inputs.size()) ||
      p_.D.cols() != p_.B.cols() || p_.D.rows() != p_.C.rows() ||
      (p_.outputs() != 1 && p_.outputs() != p_.substeps) || p_.substeps < 1 ||
      p_.substeps > kMaxSubsteps)
    throw std::invalid_argument(
        "StateSpaceLaw: inconsistent dimensions (load_state_space checks them)");
  x_ = Vec::Zero(p_.order());
  x_next_ = x_preview_ = x_;
  w_ = StateSpaceW::Zero(static_cast<long>(p_.inputs.size()));
  v_ = StateSpaceV::Zero(p_.outputs());
  if (p_.prediction_acceleration_constant > 0.0)
    predictor_.emplace(
        NominalErrorModel(p_.sample_time_s, p_.prediction_acceleration_constant, p_.observer_pole));
  else if (p_.prediction_model.order() > 0) {
    if (p_.prediction_gain.size() != p_.prediction_model.order() || p_.prediction_model.D != 0.0)
      throw std::invalid_argument(
          "StateSpaceLaw: the prediction gain must match the prediction model's order (D = 0)");
    model_predictor_ = true;
    xp_ = xp_preview_ = xp_scratch_ = Vec::Zero(p_.prediction_model.order());
  }
  reset(0.0);
}

void StateSpaceLaw::signals(double y, const Reference& r, StateSpaceW& w) const noexcept {
  for (size_t j = 0; j < p_.inputs.size(); ++j) {
    double s = 0.0;
    switch (p_.inputs[j]) {
      case StateSpaceSignal::error:
        s = r.position - y;
        break;
      case StateSpaceSignal::reference:
        s = r.position;
        break;
      case StateSpaceSignal::measurement:
        s = y;
        break;
      case StateSpaceSignal::feedforward:
        s = r.feedforward;
        break;
    }
    w(static_cast<long>(j)) = s;
  }
}

void StateSpaceLaw::reset(double position) {
  Reference rest;
  rest.position = position;
  StateSpaceW w(static_cast<long>(p_.inputs.size()));
  signals(position, rest, w);
  const int n = p_.order(), q = p_.outputs();
  const double u0 = p_.holding_current_per_unit * position;
  // x = A x + B w and C x + D w = u0 on every output: least squares on the stacked system, kept if
  // exact (an integrator's rest state); else the plain rest state (I - A) x = B w when I - A is
  // invertible.
  Eigen::MatrixXd M(n + q, n);
  M.topRows(n) = Eigen::MatrixXd::Identity(n, n) - Eigen::MatrixXd(p_.A);
  M.bottomRows(q) = Eigen::MatrixXd(p_.C);
  Eigen::VectorXd rhs(n + q);
  rhs.head(n) = Eigen::MatrixXd(p_.B) * Eigen::VectorXd(w);
  rhs.tail(q) = Eigen::VectorXd::Constant(q, u0) - Eigen::MatrixXd(p_.D) * Eigen::VectorXd(w);
  Eigen::VectorXd x = M.colPivHouseholderQr().solve(rhs);
  if (!((M * x - rhs).norm() <= 1e-9 * std::max(1.0, rhs.norm()))) {
    Eigen::FullPivLU<Eigen::MatrixXd> lu(M.topRows(n));
    x = lu.isInvertible() ? Eigen::VectorXd(lu.solve(rhs.head(n))) : Eigen::VectorXd::Zero(n);
  }
  if (position == 0.0 && u0 == 0.0 && w.isZero())
    x.setZero();  // exactly at rest: no rounding in the state
  x_ = x;
  const Eigen::VectorXd v = Eigen::MatrixXd(p_.C) * x + Eigen::MatrixXd(p_.D) * Eigen::VectorXd(w);
  notches_.reset_to_constant(v(0));
  if (predictor_) predictor_->reset(position);
  if (model_predictor_) {
    // The plant at rest at `position` under the holding current u0: x = A_p x + B_p u0, C_p x =
    // position (least squares on the stacked system: exact for a plant with a spring, and for a
    // rigid body's pole at 1).
    const DiscreteStateSpace& m = p_.prediction_model;
    const int np = m.order();
    Eigen::MatrixXd S(np + 1, np);
    S.topRows(np) = Eigen::MatrixXd::Identity(np, np) - Eigen::MatrixXd(m.A);
    S.bottomRows(1) = Eigen::RowVectorXd(m.C);
    Eigen::VectorXd b(np + 1);
    b.head(np) = Eigen::VectorXd(m.B) * u0;
    b(np) = position;
    xp_ = position == 0.0 && u0 == 0.0 ? Eigen::VectorXd::Zero(np)
                                       : Eigen::VectorXd(S.colPivHouseholderQr().solve(b));
    for (double& u : last_applied_) u = applied(u0);
    n_planned_ = 0;
  }
}

double StateSpaceLaw::applied(double u) const noexcept {
  return p_.input_limit > 0.0 ? std::clamp(u, -p_.input_limit, p_.input_limit) : u;
}

void StateSpaceLaw::model_predict(Vec& x, const double* u) noexcept {
  for (int i = 0; i < p_.substeps; ++i) p_.prediction_model.step(x, applied(u[i]), xp_scratch_);
}

void StateSpaceLaw::model_catch_up(int64_t skipped) noexcept {
  // The plant ran every period of the gap (law.hpp, ControlInput::skipped): the plan sent with the
  // last answer, then its last input held (plant_node.hpp); the model runs the same inputs,
  // xbar <- A_p^{n_u} xbar + sum_i A_p^{n_u-1-i} B_p sat(u_{j,i}), for each period it ran.
  const int64_t ran = periods_the_plant_ran(skipped);
  for (int64_t j = 0; j < ran; ++j) {
    if (j < n_planned_)
      for (int i = 0; i < p_.substeps; ++i) last_applied_[i] = applied(planned_[j][i]);
    model_predict(xp_, last_applied_);
  }
  n_planned_ = 0;
}

void StateSpaceLaw::step(Vec& x, const StateSpaceW& w, double* u, bool preview) noexcept {
  v_.noalias() = p_.C * x;
  v_.noalias() += p_.D * w;
  x_next_.noalias() = p_.A * x;
  x_next_.noalias() += p_.B * w;
  x.swap(x_next_);
  const bool chain = !p_.notches.empty();
  for (int i = 0; i < p_.substeps; ++i) {
    const double v = v_(p_.outputs() == 1 ? 0 : i);
    u[i] = !chain ? v : preview ? notches_.preview_step(v) : notches_.step(v);
  }
}

UpdateStatus StateSpaceLaw::update(const ControlInput& in, ControlOutput& out) noexcept {
  out.n_u = p_.substeps;
  out.n_ahead = 0;
  if (!std::isfinite(in.measured) || !std::isfinite(in.reference.position) ||
      !std::isfinite(in.reference.feedforward)) {
    for (int i = 0; i < out.n_u; ++i) out.u[i] = 0.0;
    return UpdateStatus::bad_input;
  }
  signals(in.measured, in.reference, w_);
  step(x_, w_, out.u, false);
  bool finite = true, saturated = false;
  double mean = 0.0;
  for (int i = 0; i < out.n_u; ++i) {
    finite = finite && std::isfinite(out.u[i]);
    saturated = saturated || (p_.input_limit > 0.0 && std::abs(out.u[i]) > p_.input_limit);
    mean += out.u[i] / out.n_u;
  }
  out.mode = in.reference.seeking ? LawMode::seek : LawMode::follow;
  out.saturated = saturated;
  if (!finite || !x_.allFinite()) {
    // Never hand the plant a non-finite input: start again from this measurement at rest.
    for (int i = 0; i < out.n_u; ++i) out.u[i] = 0.0;
    out.saturated = false;
    x_.setZero();
    notches_.reset();
    if (predictor_) predictor_->reset(in.measured);
    if (model_predictor_) n_planned_ = 0;
    return UpdateStatus::diverged;
  }
  if (predictor_) {
    // The plant's inputs over the gap (plant_node.hpp): the predictions, then the last one held,
    // for every period of it.
    predictor_->catch_up(in.skipped);
    predictor_->correct(in.measured);
    predictor_->predict(mean);
    if (in.predictions_wanted) predict_ahead(in, out);
    for (int h = 0; h < out.n_ahead; ++h) {
      double planned = 0.0;
      for (int i = 0; i < out.n_u; ++i) planned += out.u_ahead[h][i] / out.n_u;
      predictor_->plan(planned);
    }
  } else if (model_predictor_) {
    model_catch_up(in.skipped);
    xp_ += p_.prediction_gain * (in.measured - p_.prediction_model.C.dot(xp_));  // xhat_k
    for (int i = 0; i < out.n_u; ++i) last_applied_[i] = applied(out.u[i]);
    model_predict(xp_, last_applied_);  // xbar_{k+1}
    if (in.predictions_wanted) predict_ahead(in, out);
    for (int h = 0; h < out.n_ahead; ++h)
      for (int i = 0; i < out.n_u; ++i) planned_[h][i] = out.u_ahead[h][i];
    n_planned_ = out.n_ahead;
  }
  return UpdateStatus::ok;
}

void StateSpaceLaw::predict_ahead(const ControlInput& in, ControlOutput& out) noexcept {
  // The rigid-body estimator, or the design model's xbar: at k+1 already. y_{k+1+h} is their
  // position.
  std::optional<SmcVelocityEstimator> est = predictor_;
  if (model_predictor_) xp_preview_ = xp_;
  x_preview_ = x_;
  notches_.preview_begin();
  StateSpaceW w(static_cast<long>(p_.inputs.size()));
  const Reference* r = &in.reference;
  for (int h = 0; h < kMaxAhead; ++h) {
    if (h < in.ahead_count) r = &in.ahead[h];
    signals(est ? est->position() : p_.prediction_model.C.dot(xp_preview_), *r, w);
    double u[kMaxSubsteps];
    step(x_preview_, w, u, true);
    double mean = 0.0;
    for (int i = 0; i < out.n_u; ++i) {
      if (!std::isfinite(u[i])) return;
      mean += u[i] / out.n_u;
    }
    for (int i = 0; i < out.n_u; ++i) out.u_ahead[h][i] = u[i];
    out.n_ahead = h + 1;
    if (est)
      est->predict(mean);
    else
      model_predict(xp_preview_, u);
  }
}

}  // namespace hddservo::controller
