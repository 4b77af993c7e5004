#pragma once
// Shim & Morris, "Discrete-Time Closed-Form Solution of Time-Optimal Seek Control for Hard Disk
// Drives": the seek reference generator of a 2-DOF loop.
//
// Model. The 3rd-order VCM of eq. (1) in the paper's coordinates X = [pos, vel, cur] =
// [track, track/sample, A], input the amplifier voltage u [V], discretized with ZOH at Ts, eq. (2):
//   X(k+1) = Phi X(k) + Gamma u(k).
// Closed form. From rest at 0 (eq. (3) with X(0) = 0)
//   X(kf) = sum_{j=0}^{kf-1} Phi^{kf-1-j} Gamma u(j).
// The input is piecewise constant in a few levels, so every stage is a block sum of table entries:
//   sum_{j=a}^{b-1} Phi^{kf-1-j} Gamma = P(kf-a) - P(kf-b),  P(m) = sum_{i=0}^{m-1} Phi^i Gamma
// (the convolution table of Section IV holds G(i) = Phi^i Gamma and its running sum P).
//   four-stage, eq. (4)-(5):  u = u_max on [0, k_sw), u_min on [k_sw, k_settle), 0 on [k_settle,
//   kf) five-stage, eq. (7)-(8):  u = u_max on [0, k_cv), u_cv on [k_cv, k_sw), u_min on [k_sw,
//   k_settle), 0
// so X(kf) = A U + C u_cv with A (3x2) and C (3x1) read from the table, U = [u_max, u_min], and the
// over-determined A U = Y_f - C u_cv (Y_f = [D, 0, 0]) is solved in the weighted least-squares
// sense, eq. (6)/(9):   U = (A^T R^{-1} A)^{-1} A^T R^{-1} (Y_f - C u_cv). u_cv is the coasting
// voltage that holds velocity v_cv with zero current (x2' = x3' = 0 in eq. (1)):
//   u_cv = -A_c(3,2) v_cv / B_c(3)  (= Ke v / (Ra TPI Ts) in eq. (1)'s notation).
//
// Intermediate levels, eq. (10)-(11) (the extracted (10) is garbled; derived again from (3)). At
// every level change a -> b, n samples take the values a + w_i (b - a), i = 1..n (weights 0 < w_i <
// 1, ascending; the paper's example is n = 1, w = 1/2, "the half value of the two control
// voltages"). Where the new level is zero (the settle transition u_min -> 0) the n samples are the
// last n of the u_min stage (the paper's Phi^{kf-1-(k_settle-1)} Gamma u_min/2 term); elsewhere
// they are the first n samples of the new stage (the paper's Phi^{kf-1} Gamma u_max/2 term at j =
// 0). Every sample is still linear in (u_max, u_min, u_cv), so the same pseudo-inverse (11)
// applies, with single table entries G(kf-1-j) for the intermediate samples.
//
// Seek-time selection (the paper's Fig. 4, computed): the smallest kf, with k_sw, k_settle (and
// k_cv for five stages) searched, whose solved voltages satisfy |u| <= the supply, whose
// final-state residuals are within tolerance, and whose profile never exceeds the velocity safety
// limit.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "refgen/planner.hpp"

namespace hddservo::refgen {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// Eq. (1) in paper coordinates and eq. (2).
struct ShimModel {
  Mat3 Ac = Mat3::Zero();  // continuous
  Vec3 Bc = Vec3::Zero();
  Mat3 Phi = Mat3::Zero();  // ZOH at Ts
  Vec3 Gamma = Vec3::Zero();
  double sample_time_s = 0.0;
  // u_cv holding velocity v [track/sample] at zero current [V].
  double coast_voltage(double v_track_per_sample) const {
    return -Ac(2, 1) * v_track_per_sample / Bc(2);
  }
};

ShimModel shim_model_from_continuous(const Mat3& Ac, const Vec3& Bc, double Ts);
// From a plant's design model: it must be a 3-state linear model without input delay and with one
// control update per sample; the coordinates are changed to [position, velocity * Ts, current].
// Throws invalid_argument.
ShimModel shim_model_from_plant(const PlantDesignModel& model);

// Beyond the paper: a current-driven plant (ieej_v1: the input is the coil current, a rigid body
// y'' = a i at low frequency) has no electrical state to shape. The profile is designed on the
// rigid body behind a first-order current loop of bandwidth wc [rad/s], the paper's third state:
//   pos' = vel,  vel' = a i,  i' = wc (u - i),  |u| <= current limit,
// so the closed form yields a current reference with bounded slew instead of a bang-bang step (the
// plant's 4.1 kHz arm mode is excited less). u is the current command of the design model only; the
// plant is fed the sample-held current (ShimParams::feedforward_acceleration_constant).
ShimModel shim_model_current_loop(double a, double wc, double Ts);

// Section IV's table: G(i) = Phi^i Gamma and P(m) = sum_{i<m} G(i), i < N, m <= N. Built once per
// plant.
class ConvolutionTable {
 public:
  ConvolutionTable() = default;
  ConvolutionTable(const Mat3& Phi, const Vec3& Gamma, int length);
  int length() const { return static_cast<int>(G_.size()); }
  const Vec3& G(int i) const { return G_[static_cast<size_t>(i)]; }
  // sum_{j=a}^{b-1} Phi^{kf-1-j} Gamma, 0 <= a <= b <= kf <= N.
  Vec3 block(int kf, int a, int b) const {
    return b == a + 1 ? G_[static_cast<size_t>(kf - 1 - a)]
                      : Vec3(P_[static_cast<size_t>(kf - a)] - P_[static_cast<size_t>(kf - b)]);
  }

 private:
  std::vector<Vec3> G_;
  std::vector<Vec3> P_;  // N + 1 entries
};

struct SeekTiming {
  int stages = 4;    // 4: short seek, 5: with coasting
  int k_cv = 0;      // first coasting sample (five stages)
  int k_sw = 0;      // first deceleration sample
  int k_settle = 0;  // first zero-voltage sample
  int k_f = 0;       // seek time [samples]: X(k_f) is the target at rest
};

inline constexpr int kMaxIntermediate = 4;

// u(j) = c_max u_max + c_min u_min + c_cv u_cv on samples [a, b).
struct VoltagePiece {
  int a = 0, b = 0;
  double c_max = 0.0, c_min = 0.0, c_cv = 0.0;
};
struct VoltageShape {
  std::array<VoltagePiece, 4 + 4 * kMaxIntermediate + 4> pieces{};
  int count = 0;
};
// The pieces of the input for a timing and intermediate weights; false if a stage is too short for
// them.
bool voltage_shape(const SeekTiming& t, const std::vector<double>& weights, VoltageShape& shape);
// The input sequence u(0..k_f-1) [V] for given levels (for the direct eq. (3) check and the
// profile).
std::vector<double> voltage_sequence(const SeekTiming& t, const std::vector<double>& weights,
                                     double u_max, double u_min, double u_cv);

struct SeekSolution {
  SeekTiming timing;
  double u_max = 0.0, u_min = 0.0, u_cv = 0.0;  // [V]
  Vec3 final_error =
      Vec3::Zero();           // X(k_f) - [D, 0, 0] predicted by the solve [track, track/sample, A]
  double cost = 0.0;          // final_error^T R^{-1} final_error
  double max_velocity = 0.0;  // max |x2| over the profile [track/sample] (set by the search)
  bool valid = false;
};

// timing: how a seek's stage lengths are found: exact (the search of Section III at every seek) or
// table (Section IV's processor-friendly timing, interpolated from a TransitionTable built at
// configure time).
enum class ShimTiming { exact, table };
inline const EnumNames<ShimTiming>& shim_timing_names() {
  static const EnumNames<ShimTiming> names{{ShimTiming::exact, "exact"},
                                           {ShimTiming::table, "table"}};
  return names;
}

struct ShimParams {
  Mat3 R = Eigen::Vector3d(0.25, 0.5, 1.0).asDiagonal();  // final-state weights, eq. (6)
  double voltage_limit_v = 0.0;                           // |u| <= supply [V]
  double velocity_limit_track_per_s = 0.0;                // velocity safety limit
  double coast_velocity_fraction = 0.95;                  // v_cv = fraction * limit (five stages)
  double position_tolerance_track = 0.05;                 // accepted final-state residuals
  double velocity_tolerance_track_per_s = 50.0;
  double current_tolerance_a = 0.01;
  int stop_samples_max =
      24;  // k_f - k_settle searched in 0..stop_samples_max (the current decays as e^{-kTs R/L})
  int table_length = 2048;                   // N: longest seek time [samples]
  std::vector<double> intermediate_weights;  // eq. (10)-(11); empty: none
  double last_track = 1e9;                   // seeks outside [0, last_track] are refused
  ShimTiming timing = ShimTiming::exact;     // table: Section IV, from the TransitionTable
  // > 0 for a current-driven plant (shim_model_current_loop): the feed-forward is then the held
  // current that reproduces the profile's velocity at every sample [track/(s^2 A)]; 0: the voltage
  // u(k) itself.
  double feedforward_acceleration_constant = 0.0;
};

// Counters of one search (for the report and the benchmark).
struct SearchStats {
  int64_t solves = 0;
  int64_t velocity_checks = 0;
};

class TransitionTable;

class ShimMorrisPlanner final : public SeekPlanner {
 public:
  ShimMorrisPlanner(const ShimModel& model, ShimParams params);
  ~ShimMorrisPlanner() override;
  std::string name() const override { return "shim"; }
  void plan(double from, double to, std::vector<ReferenceSample>& profile) const override;

  // Eq. (6)/(9)/(11) for a seek of D >= 0 tracks at a given timing, columns from the table.
  SeekSolution solve(double D, const SeekTiming& t, const std::vector<double>& weights) const;
  // The same solve with the columns summed by the recursion of eq. (3) over the seek length: the
  // naive baseline of Section IV (benchmark) and an independent check of the table.
  SeekSolution solve_by_recursion(double D, const SeekTiming& t,
                                  const std::vector<double>& weights) const;
  // Smallest feasible k_f for D > 0 tracks (throws invalid_argument when none within the table).
  SeekSolution search(double D, const std::vector<double>& weights,
                      SearchStats* stats = nullptr) const;
  // The states X(0..k_f) and inputs u(0..k_f) (u(k_f) = 0) of a solution by the recursion (2).
  void simulate(const SeekSolution& s, const std::vector<double>& weights,
                std::vector<Vec3>& states, std::vector<double>& inputs) const;

  const ShimModel& model() const { return model_; }
  const ShimParams& params() const { return params_; }
  const ConvolutionTable& table() const { return table_; }
  // Section IV's processor-friendly timing: built on demand (exact searches at grid lengths).
  void build_transition_table(const std::vector<double>& grid_lengths);
  const TransitionTable* transition_table() const { return transition_.get(); }
  // Timing from the transition table (interpolated), voltages by the closed form, nudged until
  // feasible.
  SeekSolution fast_timing(double D, const std::vector<double>& weights,
                           SearchStats* stats = nullptr) const;

  // Maximum |x2| [track/sample] of the profile of s.
  double profile_max_velocity(const SeekSolution& s, const std::vector<double>& weights) const;

 private:
  SeekSolution solve_columns(double D, const SeekTiming& t, const Eigen::Matrix<double, 3, 2>& A,
                             const Vec3& C) const;
  bool acceptable(const SeekSolution& s) const;
  SeekSolution nudge(double D, const SeekTiming& t0, const std::vector<double>& weights,
                     SearchStats* stats) const;
  Vec3 state_at(const VoltageShape& shape, const SeekSolution& s,
                int k) const;  // X(k) from the table
  bool velocity_below(const SeekSolution& s, const std::vector<double>& weights,
                      double x2lim) const;
  ShimModel model_;
  ShimParams params_;
  ConvolutionTable table_;
  Mat3 W_;  // R^{-1}
  int k_acc_ = 0,
      k_dec_ = 0;  // samples to reach / lose v_cv at full voltage (five-stage search window)
  std::unique_ptr<TransitionTable> transition_;
};

// The processor-friendly path: k_f and the transition samples as functions of seek length, stored
// at grid lengths and interpolated (in sqrt(D) for four stages, in D for five); exact timing at the
// grid points.
class TransitionTable {
 public:
  struct Entry {
    double length = 0.0;
    SeekTiming timing;
  };
  std::vector<Entry> entries;
  // Interpolated timing for D (stages from the nearer grid point).
  SeekTiming lookup(double D) const;
  // Interpolated (or extrapolated) from the grid entries with this stage count.
  SeekTiming lookup(double D, int stages) const;
};

// Builds the planner from a refgen section: profile: shim, plus the keys above (see
// config/scenarios).
std::unique_ptr<SeekPlanner> make_shim_planner(const Config& c, const PlantDesignModel& model);

}  // namespace hddservo::refgen
