#include "refgen/shim_morris.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "common/discretize.hpp"

namespace hddservo::refgen {

ShimModel shim_model_from_continuous(const Mat3& Ac, const Vec3& Bc, double Ts) {
  ShimModel m;
  m.Ac = Ac;
  m.Bc = Bc;
  m.sample_time_s = Ts;
  ContinuousStateSpace cs;
  cs.A = Ac;
  cs.B = Bc;
  cs.C = Eigen::RowVectorXd{{1.0, 0.0, 0.0}};
  const DiscreteStateSpace d = zoh(cs, Ts);  // eq. (2)
  m.Phi = d.A.topLeftCorner(3, 3);
  m.Gamma = d.B.head(3);
  return m;
}

ShimModel shim_model_from_plant(const PlantDesignModel& model) {
  if (!model.linear)
    throw std::invalid_argument("the shim profile needs a linear plant model (vcm_emf)");
  const ContinuousPlantDesign& s = *model.linear;
  if (s.continuous.A.rows() != 3 || s.input_delay_s != 0.0 || model.info.control_substeps != 1 ||
      s.velocity_row.size() != 3 || s.current_row.size() != 3)
    throw std::invalid_argument(
        "the shim profile needs the 3rd-order model of Shim & Morris eq. (1) (position, velocity, "
        "current; "
        "no input delay; one control update per sample), e.g. model: vcm_emf");
  const double Ts = model.info.sample_time_s;
  // New coordinates z = S x = [position, velocity * Ts, current] (the paper's X).
  Eigen::Matrix3d S;
  S.row(0) = s.continuous.C;
  S.row(1) = s.velocity_row * Ts;
  S.row(2) = s.current_row;
  Eigen::FullPivLU<Eigen::Matrix3d> lu(S);
  if (!lu.isInvertible())
    throw std::invalid_argument("the plant's position, velocity and current rows are dependent");
  const Mat3 Ac = S * s.continuous.A * lu.inverse();
  const Vec3 Bc = S * s.continuous.B;
  return shim_model_from_continuous(Ac, Bc, Ts);
}

ShimModel shim_model_current_loop(double a, double wc, double Ts) {
  if (!(a > 0.0) || !(wc > 0.0) || !(Ts > 0.0))
    throw std::invalid_argument("current-loop design model: a, wc and Ts must be > 0");
  // [position, velocity * Ts, current]:  x1' = x2 / Ts,  x2' = a Ts x3,  x3' = wc (u - x3).
  Mat3 Ac = Mat3::Zero();
  Ac(0, 1) = 1.0 / Ts;
  Ac(1, 2) = a * Ts;
  Ac(2, 2) = -wc;
  return shim_model_from_continuous(Ac, Vec3(0.0, 0.0, wc), Ts);
}

ConvolutionTable::ConvolutionTable(const Mat3& Phi, const Vec3& Gamma, int length) {
  G_.resize(static_cast<size_t>(length));
  P_.resize(static_cast<size_t>(length) + 1);
  Vec3 g = Gamma;
  P_[0].setZero();
  for (int i = 0; i < length; ++i) {
    G_[static_cast<size_t>(i)] = g;
    P_[static_cast<size_t>(i) + 1] = P_[static_cast<size_t>(i)] + g;
    g = Phi * g;
  }
}

namespace {

struct Level {
  int start;
  double c[3];  // coefficients of (u_max, u_min, u_cv)
};

bool add_piece(VoltageShape& shape, int a, int b, const double* c) {
  if (b <= a) return true;
  if (c[0] == 0.0 && c[1] == 0.0 && c[2] == 0.0) return true;  // zero input contributes nothing
  if (shape.count >= static_cast<int>(shape.pieces.size())) return false;
  shape.pieces[static_cast<size_t>(shape.count++)] = VoltagePiece{a, b, c[0], c[1], c[2]};
  return true;
}

}  // namespace

bool voltage_shape(const SeekTiming& t, const std::vector<double>& weights, VoltageShape& shape) {
  shape.count = 0;
  const int n = static_cast<int>(weights.size());
  if (n > kMaxIntermediate) return false;
  Level levels[4];
  int count = 0;
  levels[count++] = {0, {1.0, 0.0, 0.0}};
  if (t.stages == 5) {
    if (t.k_cv <= 0 || t.k_cv >= t.k_sw) return false;
    levels[count++] = {t.k_cv, {0.0, 0.0, 1.0}};
  }
  levels[count++] = {t.k_sw, {0.0, 1.0, 0.0}};
  levels[count++] = {t.k_settle, {0.0, 0.0, 0.0}};
  if (!(0 < t.k_sw && t.k_sw < t.k_settle && t.k_settle <= t.k_f)) return false;
  const double zero[3] = {0.0, 0.0, 0.0};
  for (int i = 0; i + 1 < count; ++i) {  // the nonzero plateaus; the last (zero) one adds nothing
    const int s = levels[i].start, e = levels[i + 1].start;
    const double* c = levels[i].c;
    const double* prev = i == 0 ? zero : levels[i - 1].c;
    const bool tail = (i + 2 == count);  // next level is zero: its intermediates close this stage
    const int head_n = n, tail_n = tail ? n : 0;
    if (e - s < head_n + tail_n + 1) return false;
    for (int k = 0; k < head_n; ++k) {
      const double w = weights[static_cast<size_t>(k)];
      const double v[3] = {prev[0] + w * (c[0] - prev[0]), prev[1] + w * (c[1] - prev[1]),
                           prev[2] + w * (c[2] - prev[2])};
      if (!add_piece(shape, s + k, s + k + 1, v)) return false;
    }
    if (!add_piece(shape, s + head_n, e - tail_n, c)) return false;
    for (int k = 0; k < tail_n; ++k) {
      const double w = weights[static_cast<size_t>(k)];
      const double v[3] = {(1.0 - w) * c[0], (1.0 - w) * c[1], (1.0 - w) * c[2]};
      if (!add_piece(shape, e - tail_n + k, e - tail_n + k + 1, v)) return false;
    }
  }
  return true;
}

std::vector<double> voltage_sequence(const SeekTiming& t, const std::vector<double>& weights,
                                     double u_max, double u_min, double u_cv) {
  VoltageShape shape;
  if (!voltage_shape(t, weights, shape))
    throw std::invalid_argument("voltage_sequence: infeasible timing");
  std::vector<double> u(static_cast<size_t>(t.k_f), 0.0);
  for (int p = 0; p < shape.count; ++p) {
    const VoltagePiece& q = shape.pieces[static_cast<size_t>(p)];
    for (int j = q.a; j < q.b; ++j)
      u[static_cast<size_t>(j)] = q.c_max * u_max + q.c_min * u_min + q.c_cv * u_cv;
  }
  return u;
}

ShimMorrisPlanner::ShimMorrisPlanner(const ShimModel& model, ShimParams params)
    : model_(model), params_(std::move(params)) {
  if (params_.voltage_limit_v <= 0.0)
    throw std::invalid_argument("the shim profile needs a supply limit > 0 V");
  if (params_.velocity_limit_track_per_s <= 0.0)
    throw std::invalid_argument("the shim profile needs a velocity limit > 0");
  if (static_cast<int>(params_.intermediate_weights.size()) > kMaxIntermediate)
    throw std::invalid_argument("at most 4 intermediate levels");
  table_ = ConvolutionTable(model_.Phi, model_.Gamma, params_.table_length);
  W_ = params_.R.inverse();
  // Five-stage search window: samples to reach v_cv from rest at +V, and to stop from v_cv at -V.
  const double Ts = model_.sample_time_s;
  const double v_cv = params_.coast_velocity_fraction * params_.velocity_limit_track_per_s * Ts;
  Vec3 x = Vec3::Zero();
  for (k_acc_ = 0; k_acc_ < params_.table_length && x(1) < v_cv; ++k_acc_)
    x = model_.Phi * x + model_.Gamma * params_.voltage_limit_v;
  x = Vec3(0.0, v_cv, 0.0);
  for (k_dec_ = 0; k_dec_ < params_.table_length && x(1) > 0.0; ++k_dec_)
    x = model_.Phi * x - model_.Gamma * params_.voltage_limit_v;
}

ShimMorrisPlanner::~ShimMorrisPlanner() = default;

SeekSolution ShimMorrisPlanner::solve_columns(double D, const SeekTiming& t,
                                              const Eigen::Matrix<double, 3, 2>& A,
                                              const Vec3& C) const {
  SeekSolution s;
  s.timing = t;
  s.u_cv = t.stages == 5
               ? model_.coast_voltage(params_.coast_velocity_fraction *
                                      params_.velocity_limit_track_per_s * model_.sample_time_s)
               : 0.0;
  const Vec3 Yf(D, 0.0, 0.0);
  const Vec3 Y = Yf - C * s.u_cv;  // eq. (9): Y_f - Y_cv
  const Eigen::Matrix2d N = A.transpose() * W_ * A;
  const Eigen::Vector2d rhs = A.transpose() * W_ * Y;
  const double det = N(0, 0) * N(1, 1) - N(0, 1) * N(1, 0);
  if (!(std::abs(det) > 0.0)) return s;
  const Eigen::Vector2d U((N(1, 1) * rhs(0) - N(0, 1) * rhs(1)) / det,
                          (N(0, 0) * rhs(1) - N(1, 0) * rhs(0)) / det);
  s.u_max = U(0);
  s.u_min = U(1);
  s.final_error = A * U + C * s.u_cv - Yf;
  s.cost = s.final_error.dot(W_ * s.final_error);
  s.valid = std::isfinite(s.cost);
  return s;
}

SeekSolution ShimMorrisPlanner::solve(double D, const SeekTiming& t,
                                      const std::vector<double>& weights) const {
  VoltageShape shape;
  if (t.k_f > table_.length() || !voltage_shape(t, weights, shape)) return SeekSolution{t};
  Eigen::Matrix<double, 3, 2> A = Eigen::Matrix<double, 3, 2>::Zero();
  Vec3 C = Vec3::Zero();
  for (int p = 0; p < shape.count; ++p) {
    const VoltagePiece& q = shape.pieces[static_cast<size_t>(p)];
    const Vec3 blk = table_.block(t.k_f, q.a, q.b);  // sum_{j=a}^{b-1} Phi^{kf-1-j} Gamma
    A.col(0) += q.c_max * blk;
    A.col(1) += q.c_min * blk;
    C += q.c_cv * blk;
  }
  return solve_columns(D, t, A, C);
}

SeekSolution ShimMorrisPlanner::solve_by_recursion(double D, const SeekTiming& t,
                                                   const std::vector<double>& weights) const {
  VoltageShape shape;
  if (!voltage_shape(t, weights, shape)) return SeekSolution{t};
  // Per-sample coefficients of (u_max, u_min, u_cv), then X <- Phi X + Gamma c(j) for j = 0..kf-1.
  std::vector<Eigen::Vector3d> c(static_cast<size_t>(t.k_f), Eigen::Vector3d::Zero());
  for (int p = 0; p < shape.count; ++p) {
    const VoltagePiece& q = shape.pieces[static_cast<size_t>(p)];
    for (int j = q.a; j < q.b; ++j)
      c[static_cast<size_t>(j)] = Eigen::Vector3d(q.c_max, q.c_min, q.c_cv);
  }
  Mat3 X = Mat3::Zero();  // columns: responses to u_max, u_min, u_cv
  for (int j = 0; j < t.k_f; ++j)
    X = model_.Phi * X + model_.Gamma * c[static_cast<size_t>(j)].transpose();
  return solve_columns(D, t, X.leftCols<2>(), X.col(2));
}

bool ShimMorrisPlanner::acceptable(const SeekSolution& s) const {
  const double V = params_.voltage_limit_v;
  return s.valid && s.u_max > 0.0 && s.u_max <= V && s.u_min < 0.0 && s.u_min >= -V &&
         std::abs(s.final_error(0)) <= params_.position_tolerance_track &&
         std::abs(s.final_error(1)) <=
             params_.velocity_tolerance_track_per_s * model_.sample_time_s &&
         std::abs(s.final_error(2)) <= params_.current_tolerance_a;
}

void ShimMorrisPlanner::simulate(const SeekSolution& s, const std::vector<double>& weights,
                                 std::vector<Vec3>& states, std::vector<double>& inputs) const {
  inputs = voltage_sequence(s.timing, weights, s.u_max, s.u_min, s.u_cv);
  inputs.push_back(0.0);
  states.assign(static_cast<size_t>(s.timing.k_f) + 1, Vec3::Zero());
  for (int k = 0; k < s.timing.k_f; ++k)  // eq. (2)
    states[static_cast<size_t>(k) + 1] =
        model_.Phi * states[static_cast<size_t>(k)] + model_.Gamma * inputs[static_cast<size_t>(k)];
}

double ShimMorrisPlanner::profile_max_velocity(const SeekSolution& s,
                                               const std::vector<double>& weights) const {
  VoltageShape shape;
  if (!voltage_shape(s.timing, weights, shape)) return std::numeric_limits<double>::infinity();
  Vec3 x = Vec3::Zero();
  double vmax = 0.0;
  int next_piece = 0;
  double u = 0.0;
  for (int k = 0; k < s.timing.k_f; ++k) {
    // Pieces are in sample order; samples between them have zero input.
    while (next_piece < shape.count && shape.pieces[static_cast<size_t>(next_piece)].b <= k)
      ++next_piece;
    u = 0.0;
    if (next_piece < shape.count) {
      const VoltagePiece& q = shape.pieces[static_cast<size_t>(next_piece)];
      if (q.a <= k) u = q.c_max * s.u_max + q.c_min * s.u_min + q.c_cv * s.u_cv;
    }
    x = model_.Phi * x + model_.Gamma * u;
    vmax = std::max(vmax, std::abs(x(1)));
  }
  return vmax;
}

Vec3 ShimMorrisPlanner::state_at(const VoltageShape& shape, const SeekSolution& s, int k) const {
  Vec3 x = Vec3::Zero();
  for (int p = 0; p < shape.count; ++p) {
    const VoltagePiece& q = shape.pieces[static_cast<size_t>(p)];
    if (q.a >= k) break;
    x += table_.block(k, q.a, std::min(q.b, k)) *
         (q.c_max * s.u_max + q.c_min * s.u_min + q.c_cv * s.u_cv);
  }
  return x;
}

bool ShimMorrisPlanner::velocity_below(const SeekSolution& s, const std::vector<double>& weights,
                                       double x2lim) const {
  VoltageShape shape;
  if (!voltage_shape(s.timing, weights, shape)) return false;
  const int span =
      4 * static_cast<int>(std::ceil(1.0 / (-model_.Ac(2, 2) * model_.sample_time_s))) + 4;
  const int starts[2] = {s.timing.k_sw, s.timing.stages == 5 ? s.timing.k_cv : s.timing.k_sw};
  for (int k0 : starts)
    for (int k = k0 + 1; k <= std::min(s.timing.k_f, k0 + span); ++k)
      if (std::abs(state_at(shape, s, k)(1)) > x2lim) return false;
  return true;
}

SeekSolution ShimMorrisPlanner::search(double D, const std::vector<double>& weights,
                                       SearchStats* stats) const {
  const int n = static_cast<int>(weights.size());
  const double x2lim = params_.velocity_limit_track_per_s * model_.sample_time_s;  // [track/sample]
  const int N = table_.length();
  // Lower bounds on k_f: no profile peaking at or below the limit covers D in fewer than D / x2lim
  // samples, and none faster than bang-bang at the largest current the supply can drive against or
  // with the back-EMF, i_max = (V + u_cv(limit)) / R:  k_f >= 2 sqrt(D / a_max), a_max
  // [track/sample^2].
  const double R_over_L = -model_.Ac(2, 2), inv_L = model_.Bc(2);
  const double i_max =
      (params_.voltage_limit_v + std::abs(model_.coast_voltage(x2lim))) * inv_L / R_over_L;
  const double a_max = std::abs(model_.Ac(1, 2)) * model_.sample_time_s * i_max;
  int kf = std::max({2 * n + 2, static_cast<int>(std::floor(D / x2lim)),
                     static_cast<int>(std::floor(2.0 * std::sqrt(D / a_max)))});
  bool try5 = false;
  std::vector<SeekSolution> cands;
  cands.reserve(4096);
  const int kcv_lo = std::max(n + 1, k_acc_ - 4), kcv_hi = k_acc_ + 8;
  const int dec_lo = std::max(2 * n + 1, k_dec_ - 4), dec_hi = 2 * k_dec_ + 4;
  for (; kf <= N; ++kf) {
    cands.clear();
    for (int m = 0; m <= params_.stop_samples_max; ++m) {
      const int ks = kf - m;
      for (int ksw = n + 1; ksw <= ks - (2 * n + 1); ++ksw) {  // four stages, eq. (4)-(6)
        const SeekSolution s = solve(D, SeekTiming{4, 0, ksw, ks, kf}, weights);
        if (stats) ++stats->solves;
        if (acceptable(s)) cands.push_back(s);
      }
      if (!try5) continue;
      for (int kcv = kcv_lo; kcv <= kcv_hi; ++kcv) {  // five stages, eq. (7)-(9)
        for (int dl = dec_lo; dl <= dec_hi; ++dl) {
          const int ksw = ks - dl;
          if (ksw - kcv < n + 1) break;
          const SeekSolution s = solve(D, SeekTiming{5, kcv, ksw, ks, kf}, weights);
          if (stats) ++stats->solves;
          if (acceptable(s)) cands.push_back(s);
        }
      }
    }
    std::sort(cands.begin(), cands.end(),
              [](const SeekSolution& a, const SeekSolution& b) { return a.cost < b.cost; });
    bool velocity_bound = false;
    for (SeekSolution& s : cands) {
      // Cheap necessary test first: the velocity peaks within a few electrical time constants of a
      // voltage drop (k_sw, k_cv); X(k) there is a block sum of table entries too.
      if (!velocity_below(s, weights, x2lim)) {
        if (s.timing.stages == 4) velocity_bound = true;
        continue;
      }
      if (stats) ++stats->velocity_checks;
      s.max_velocity = profile_max_velocity(s, weights);
      if (s.max_velocity <= x2lim) return s;
      if (s.timing.stages == 4) velocity_bound = true;
    }
    if (velocity_bound && !try5) {
      try5 = true;  // the four-stage profiles are now fast enough to hit the velocity limit: coast
      --kf;         // redo this k_f with five stages too
    }
  }
  std::ostringstream os;
  os << "seek of " << D << " tracks: no profile within " << N
     << " samples (table_length) respects the supply " << params_.voltage_limit_v
     << " V, the velocity limit " << params_.velocity_limit_track_per_s
     << " track/s and the final-state tolerances";
  throw std::invalid_argument(os.str());
}

void ShimMorrisPlanner::build_transition_table(const std::vector<double>& grid_lengths) {
  auto t = std::make_unique<TransitionTable>();
  for (double L : grid_lengths)
    t->entries.push_back({L, search(L, params_.intermediate_weights).timing});
  std::sort(t->entries.begin(), t->entries.end(),
            [](const auto& a, const auto& b) { return a.length < b.length; });
  transition_ = std::move(t);
}

SeekTiming TransitionTable::lookup(double D, int stages) const {
  // The two grid entries of this stage count nearest to D (in log D): interpolate between them, or
  // extrapolate past the 4/5 boundary. Four stages: bang-bang-like, k_f grows as sqrt(D):
  // interpolate in sqrt(D). Five stages: the coast grows linearly with D: interpolate in D.
  std::vector<const Entry*> same;
  for (const Entry& e : entries)
    if (e.timing.stages == stages) same.push_back(&e);
  if (same.empty()) return {};
  if (same.size() == 1) return same.front()->timing;
  size_t i = 1;
  while (i + 1 < same.size() && same[i]->length < D) ++i;
  const Entry& a = *same[i - 1];
  const Entry& b = *same[i];
  const SeekTiming& ta = a.timing;
  const SeekTiming& tb = b.timing;
  const double f = stages == 4 ? (std::sqrt(D) - std::sqrt(a.length)) /
                                     (std::sqrt(b.length) - std::sqrt(a.length))
                               : (D - a.length) / (b.length - a.length);
  auto lerp = [f](int x, int y) { return static_cast<int>(std::lround(x + f * (y - x))); };
  SeekTiming t;
  t.stages = stages;
  t.k_f = std::max(1, lerp(ta.k_f, tb.k_f));
  // Stage lengths interpolate more smoothly than absolute samples.
  const int stop = std::max(0, lerp(ta.k_f - ta.k_settle, tb.k_f - tb.k_settle));
  const int dec = std::max(1, lerp(ta.k_settle - ta.k_sw, tb.k_settle - tb.k_sw));
  t.k_settle = t.k_f - stop;
  t.k_sw = t.k_settle - dec;
  t.k_cv = stages == 5 ? lerp(ta.k_cv, tb.k_cv) : 0;
  return t;
}

SeekTiming TransitionTable::lookup(double D) const {
  if (entries.empty()) return {};
  // Stage count of the nearer grid entry (in log D).
  const Entry* best = &entries.front();
  for (const Entry& e : entries)
    if (std::abs(std::log(e.length / D)) < std::abs(std::log(best->length / D))) best = &e;
  return lookup(D, best->timing.stages);
}

SeekSolution ShimMorrisPlanner::fast_timing(double D, const std::vector<double>& weights,
                                            SearchStats* stats) const {
  if (!transition_) return search(D, weights, stats);
  // Near the 4/5-stage boundary both stage counts are tried (each from its own grid entries).
  const double D4max = [&] {
    double m = 0.0;
    for (const auto& e : transition_->entries)
      if (e.timing.stages == 4) m = std::max(m, e.length);
    return m;
  }();
  SeekSolution result;
  for (int stages : {4, 5}) {
    if (stages == 4 && D > 2.0 * D4max) continue;
    if (stages == 5 && D < 0.5 * D4max) continue;
    const SeekTiming t0 = transition_->lookup(D, stages);
    if (t0.k_f <= 0) continue;
    const SeekSolution s = nudge(D, t0, weights, stats);
    if (s.valid && (!result.valid || s.timing.k_f < result.timing.k_f)) result = s;
  }
  if (result.valid) return result;
  return search(D, weights, stats);  // outside what the table covers: exact search
}

SeekSolution ShimMorrisPlanner::nudge(double D, const SeekTiming& t0,
                                      const std::vector<double>& weights,
                                      SearchStats* stats) const {
  const double x2lim = params_.velocity_limit_track_per_s * model_.sample_time_s;
  // k_f from the table's value upward, the transition samples within +-2 of the table's.
  for (int dkf = -2; dkf <= 16; ++dkf) {
    SeekSolution best;
    best.cost = std::numeric_limits<double>::infinity();
    for (int dsw = -2; dsw <= 2; ++dsw)
      for (int dst = -2; dst <= 2; ++dst)
        for (int dcv = (t0.stages == 5 ? -2 : 0); dcv <= (t0.stages == 5 ? 2 : 0); ++dcv) {
          SeekTiming t = t0;
          t.k_f += dkf;
          t.k_settle += dkf + dst;
          t.k_sw += dkf + dst + dsw;
          if (t.stages == 5) t.k_cv += dcv;
          if (t.k_settle > t.k_f) continue;
          SeekSolution s = solve(D, t, weights);
          if (stats) ++stats->solves;
          if (!acceptable(s) || s.cost >= best.cost) continue;
          s.max_velocity = profile_max_velocity(s, weights);
          if (stats) ++stats->velocity_checks;
          if (s.max_velocity <= x2lim) best = s;
        }
    if (best.valid) return best;
  }
  return SeekSolution{t0};
}

void ShimMorrisPlanner::plan(double from, double to, std::vector<ReferenceSample>& profile) const {
  profile.clear();
  if (!std::isfinite(from) || !std::isfinite(to))
    throw std::invalid_argument("seek endpoints must be finite");
  if (to < 0.0 || to > params_.last_track) {
    std::ostringstream os;
    os << "target " << to << " track is outside the data band [0, " << params_.last_track
       << "] (last_track)";
    throw std::invalid_argument(os.str());
  }
  const double D = to - from;
  if (D == 0.0) {
    profile.push_back(ReferenceSample{to, 0.0, 0.0, 0.0});
    return;
  }
  const double sign = D > 0.0 ? 1.0 : -1.0;
  const SeekSolution s = params_.timing == ShimTiming::table
                             ? fast_timing(std::abs(D), params_.intermediate_weights)
                             : search(std::abs(D), params_.intermediate_weights);
  std::vector<Vec3> states;
  std::vector<double> inputs;
  simulate(s, params_.intermediate_weights, states, inputs);
  const double Ts = model_.sample_time_s;
  profile.reserve(states.size());
  for (size_t k = 0; k < states.size(); ++k) {
    const Vec3& x = states[k];
    profile.push_back(
        ReferenceSample{from + sign * x(0), sign * x(1) / Ts, sign * x(2), sign * inputs[k]});
  }
  if (params_.feedforward_acceleration_constant > 0.0) {
    // Current-driven plant: its input is held over each sample, so the feed-forward is the current
    // whose held value gives the profile's velocity change over that sample,
    //   u_ff(k) = (v(k+1) - v(k)) / (a Ts)   [A],
    // i.e. the sample mean of the design model's current (velocities match the plant's at every
    // sample).
    const double a = params_.feedforward_acceleration_constant;
    for (size_t k = 0; k + 1 < profile.size(); ++k)
      profile[k].feedforward = (profile[k + 1].velocity - profile[k].velocity) / (a * Ts);
    profile.back().feedforward = 0.0;
  }
}

std::unique_ptr<SeekPlanner> make_shim_planner(const Config& c, const PlantDesignModel& model) {
  const PlantInfo& plant = model.info;
  c.expect_only({"profile", "lead_samples", "R_diagonal", "voltage_limit_v", "current_limit_a",
                 "current_loop_hz", "velocity_limit_track_per_s", "coast_velocity_fraction",
                 "final_tolerance", "stop_samples_max", "table_length", "intermediate_levels",
                 "timing", "timing_grid_points"});
  ShimParams p;
  if (c.has("R_diagonal")) {
    const std::vector<double> r = c.numbers("R_diagonal", Range::positive());
    if (r.size() != 3)
      c.fail("R_diagonal", "expected 3 positive numbers (position, velocity, current)");
    p.R = Eigen::Vector3d(r[0], r[1], r[2]).asDiagonal();
  }
  const bool current_driven = plant.input_unit == "A";
  if (!current_driven && plant.input_unit != "V")
    c.fail("profile", "the shim profile needs a voltage- or current-driven plant, got input unit " +
                          plant.input_unit);
  const double supply = plant.input_limit;
  if (supply <= 0.0)
    c.fail("profile", "the shim profile needs the plant's input_limit (amplifier limit) > 0");
  if (current_driven) {
    // The plant's input is the coil current (ieej_v1): the profile's command level is a current.
    if (c.has("voltage_limit_v"))
      c.fail("voltage_limit_v", "expected current_limit_a: the plant is current-driven");
    if (!c.has("current_loop_hz"))
      c.fail("current_loop_hz",
             "expected the design current loop's bandwidth [Hz] for a current-driven plant");
    p.voltage_limit_v = c.number("current_limit_a", supply, Range{0.0, supply, true});
  } else {
    for (const char* k : {"current_limit_a", "current_loop_hz"})
      if (c.has(k))
        c.fail(k,
               "applies to a current-driven plant only (this one is voltage-driven: use "
               "voltage_limit_v)");
    p.voltage_limit_v = c.number("voltage_limit_v", supply, Range{0.0, supply, true});
  }
  p.velocity_limit_track_per_s = c.number("velocity_limit_track_per_s", Range::positive());
  p.coast_velocity_fraction = c.number("coast_velocity_fraction", 0.95, Range{0.0, 1.0, true});
  if (auto t = c.find("final_tolerance")) {
    t->expect_only({"position_track", "velocity_track_per_s", "current_a"});
    p.position_tolerance_track =
        t->number("position_track", p.position_tolerance_track, Range::positive());
    p.velocity_tolerance_track_per_s =
        t->number("velocity_track_per_s", p.velocity_tolerance_track_per_s, Range::positive());
    p.current_tolerance_a = t->number("current_a", p.current_tolerance_a, Range::positive());
  }
  p.stop_samples_max = static_cast<int>(c.integer("stop_samples_max", 24, 0, 64));
  p.table_length = static_cast<int>(c.integer("table_length", 2048, 16, 1 << 20));
  if (c.has("intermediate_levels")) {
    p.intermediate_weights = c.numbers("intermediate_levels", Range{0.0, 1.0, true});
    if (p.intermediate_weights.size() > static_cast<size_t>(kMaxIntermediate))
      c.fail("intermediate_levels", "expected at most 4 weights in (0, 1)");
    for (size_t i = 0; i < p.intermediate_weights.size(); ++i)
      if (p.intermediate_weights[i] >= 1.0 ||
          (i > 0 && p.intermediate_weights[i] <= p.intermediate_weights[i - 1]))
        c.fail("intermediate_levels", "expected ascending weights in (0, 1)");
  }
  p.last_track = plant.last_track;
  p.timing = c.enumerated("timing", ShimTiming::exact, shim_timing_names());
  const long grid = c.integer("timing_grid_points", 24, 2, 256);
  ShimModel m;
  try {
    if (current_driven) {
      const double nyquist = 0.5 / plant.sample_time_s;
      const double wc =
          2.0 * std::numbers::pi * c.number("current_loop_hz", Range{0.0, nyquist, true});
      p.feedforward_acceleration_constant = measured_acceleration_constant(model);
      m = shim_model_current_loop(p.feedforward_acceleration_constant, wc, plant.sample_time_s);
    } else {
      m = shim_model_from_plant(model);
    }
  } catch (const std::invalid_argument& e) {
    c.fail("profile", e.what());
  }
  auto planner = std::make_unique<ShimMorrisPlanner>(m, p);
  if (p.timing == ShimTiming::table) {
    std::vector<double> lengths;
    const double hi = std::min(plant.last_track, 0.9 * p.velocity_limit_track_per_s *
                                                     p.table_length * plant.sample_time_s);
    for (long i = 0; i < grid; ++i)
      lengths.push_back(
          std::exp(std::log(hi) * static_cast<double>(i) / static_cast<double>(grid - 1)));
    planner->build_transition_table(lengths);
  }
  return planner;
}

}  // namespace hddservo::refgen
