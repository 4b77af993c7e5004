#include "plant/ieej_model.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>

#include "plant/safety.hpp"

namespace hddservo::plant {
namespace {

constexpr int kCases = 30;
constexpr int kBenchmarkModes = 7;
// Frequency deviations of modes 2..7 [%], per frequency set (the benchmark's variation table).
constexpr std::array<std::array<double, 6>, 5> kFrequencyDelta{{
    {0, 0, 0, 0, 0, 0},
    {+15, +15, +10, +10, +5, +5},
    {-15, -15, -10, -10, -5, -5},
    {+15, -15, -10, +10, +5, +5},
    {-15, +15, +10, -10, -5, -5},
}};
constexpr std::array<double, 3> kLoopGain{1.0, 1.1, 0.9};

struct CaseIndex {
  int frequency_set, gain_set, loop_gain;
};

CaseIndex split_case(int c) {
  if (c < 1 || c > kCases)
    throw std::invalid_argument("variation case must be 0..30, got " + std::to_string(c));
  const int idx = c - 1;
  return {idx / 6, (idx / 3) % 2, idx % 3};
}

// Ver.2 (hdd_plantparam_v2.m): 18 models, row m of pert_idx = (frequency row, damping row, gain
// row), each a multiplicative change of all 7 modes [%]; loop gains 1 + DeltaKp, DeltaKp = 0, +10,
// -10 % as in Ver.1.
constexpr int kModelsV2 = 18;
constexpr std::array<std::array<double, 7>, 3> kDeltaFnV2{
    {{0, 0, 0, 0, 0, 0, 0}, {0, 1, 2.5, 0.5, 0.5, 0.5, 0.5}, {0, -2, -5, -2, -2, -2, -2}}};
constexpr std::array<std::array<double, 7>, 3> kDeltaZetaV2{
    {{0, 0, 0, 0, 0, 0, 0}, {0, 0, 0, 0, -50, -50, -50}, {0, 0, 0, 0, 100, 100, 100}}};
constexpr std::array<std::array<double, 7>, 2> kDeltaGainV2{
    {{0, 0, 0, 0, 0, 0, 0}, {0, -200, 20, -200, 0, 0, 0}}};
// pert_idx rows (1-based in the file): frequency row runs slowest, then damping, then gain.
std::array<int, 3> pert_idx_v2(int model) {
  const int i = model - 1;
  return {i / 6, (i / 2) % 3, i % 2};
}

}  // namespace

int ieej_variation_count(int version) {
  if (version == 1) return kCases;
  if (version == 2) return 3 * kModelsV2;
  throw std::invalid_argument("IEEJ benchmark version must be 1 or 2, got " +
                              std::to_string(version));
}

int ieej_model_count(int version) { return ieej_variation_count(version) / 3; }

std::string ieej_variation_label(int c, int version) {
  if (c == 0) return "case 0: nominal";
  if (version == 2) return "case " + std::to_string(c) + ": " + ieej_benchmark_label(c, 2);
  const CaseIndex k = split_case(c);
  std::string freq;
  for (int i = 0; i < 6; ++i) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "%s%+g", i ? "/" : "", kFrequencyDelta[k.frequency_set][i]);
    freq += buf;
  }
  char out[160];
  std::snprintf(out, sizeof out, "case %d: freq %s %%, %s, loop gain %.1f", c, freq.c_str(),
                k.gain_set == 0 ? "k as listed" : "k6,k7 flipped", kLoopGain[k.loop_gain]);
  return out;
}

IeejBenchmarkCase ieej_benchmark_case(int c, int version) {
  const int n = ieej_variation_count(version);
  if (c < 1 || c > n)
    throw std::invalid_argument("variation case must be 1.." + std::to_string(n) + ", got " +
                                std::to_string(c));
  return {(c - 1) / 3 + 1, (c - 1) % 3};
}

int ieej_case_number(int model, int loop_gain_index, int version) {
  const int models = ieej_model_count(version);
  if (model < 1 || model > models)
    throw std::invalid_argument("benchmark model must be 1.." + std::to_string(models) + ", got " +
                                std::to_string(model));
  if (loop_gain_index < 0 || loop_gain_index > 2)
    throw std::invalid_argument("loop gain index must be 0 (1.0), 1 (+10 %) or 2 (-10 %), got " +
                                std::to_string(loop_gain_index));
  return 3 * (model - 1) + loop_gain_index + 1;
}

std::string ieej_benchmark_label(int c, int version) {
  const IeejBenchmarkCase b = ieej_benchmark_case(c, version);
  static const char* const gains[3] = {"loop gain 1", "loop gain +10 %", "loop gain -10 %"};
  return "Model " + std::to_string(b.model) + ", " + gains[b.loop_gain_index];
}

IeejParams apply_ieej_variation(const IeejParams& nominal, int c) {
  IeejParams p = nominal;
  p.variation_case = c;
  if (c == 0) return p;
  if (static_cast<int>(p.modes.size()) != kBenchmarkModes)
    throw std::invalid_argument("variation cases need the benchmark's 7 modes, the model has " +
                                std::to_string(p.modes.size()));
  if (p.benchmark_version == 2) {
    // hdd_plantparam_v2.m: MechFn = MechFn0 (1 + DeltaFn(row)), likewise zeta and gain; loop gain 1
    // + DeltaKp.
    const IeejBenchmarkCase b = ieej_benchmark_case(c, 2);
    const std::array<int, 3> row = pert_idx_v2(b.model);
    for (int i = 0; i < kBenchmarkModes; ++i) {
      p.modes[i].frequency_hz *= 1.0 + kDeltaFnV2[row[0]][i] / 100.0;
      p.modes[i].damping *= 1.0 + kDeltaZetaV2[row[1]][i] / 100.0;
      p.modes[i].gain *= 1.0 + kDeltaGainV2[row[2]][i] / 100.0;
    }
    p.loop_gain *= kLoopGain[b.loop_gain_index];
    return p;
  }
  const CaseIndex k = split_case(c);
  for (int i = 1; i < kBenchmarkModes; ++i)
    p.modes[i].frequency_hz *= 1.0 + kFrequencyDelta[k.frequency_set][i - 1] / 100.0;
  if (k.gain_set == 1) {
    p.modes[5].gain = -p.modes[5].gain;
    p.modes[6].gain = -p.modes[6].gain;
  }
  p.loop_gain *= kLoopGain[k.loop_gain];
  return p;
}

IeejParams load_ieej_v1(const Config& c) {
  c.expect_only(with_safety_keys({"model", "name", "source", "sample_time_s", "spindle_rpm",
                                  "servo_sectors", "control_substeps", "input_limit", "last_track",
                                  "force_constant_n_per_a", "mass_kg", "track_pitch_m", "loop_gain",
                                  "modes", "input_delay_s", "seek_mode", "variation_case"}));
  IeejParams p;
  // ieej_v1: hdd_plantparam_v1.m and its 30 cases; ieej_v2: hdd_plantparam_v2.m and its 54.
  p.benchmark_version = ieej_benchmark_version(plant_model_kind(c));
  p.name = c.string("name", p.benchmark_version == 2 ? "ieej_v2" : "ieej_v1");
  p.sample_time_s = c.number("sample_time_s", Range{1e-7, 1.0});
  // Optional cross-check: Ts = 60 / (rpm * sectors), the servo sector period.
  if (c.has("spindle_rpm") || c.has("servo_sectors")) {
    const double rpm = c.number("spindle_rpm", Range::positive());
    const double sectors = static_cast<double>(c.integer("servo_sectors", 1, 100000));
    const double ts = 60.0 / rpm / sectors;
    if (std::abs(ts - p.sample_time_s) > 1e-9 * ts)
      c.fail("sample_time_s",
             "expected 60 / (spindle_rpm * servo_sectors) = " + std::to_string(ts) + " s, got " +
                 std::to_string(p.sample_time_s));
  }
  p.control_substeps = static_cast<int>(c.integer("control_substeps", 2, 1, 4));
  p.input_limit = c.number("input_limit", 0.0, Range::non_negative());
  p.last_track = c.number("last_track", 1e9, Range::positive());
  p.force_constant_n_per_a = c.number("force_constant_n_per_a", Range::positive());
  p.mass_kg = c.number("mass_kg", Range::positive());
  p.track_pitch_m = c.number("track_pitch_m", Range::positive());
  p.loop_gain = c.number("loop_gain", 1.0, Range::positive());
  p.input_delay_s = c.number("input_delay_s", Range::closed(0.0, 1e-3));
  p.seek_mode = c.boolean("seek_mode", false);
  p.variation_case = static_cast<int>(
      c.integer("variation_case", 0, 0, ieej_variation_count(p.benchmark_version)));

  const Config modes = c.at("modes");
  if (!modes.is_sequence() || modes.size() == 0) modes.fail("expected a non-empty list of modes");
  const double nyquist_sub = 0.5 * p.control_substeps / p.sample_time_s;
  for (size_t i = 0; i < modes.size(); ++i) {
    const Config m = modes.at(i);
    m.expect_only({"frequency_hz", "damping", "gain"});
    IeejMode mode;
    // Modes far above the control Nyquist frequency are allowed (they alias, as in the drive), but
    // a frequency beyond 10x Nyquist is almost certainly a unit error.
    mode.frequency_hz = m.number("frequency_hz", Range{0.0, 10.0 * nyquist_sub, false});
    mode.damping = m.number("damping", Range::closed(0.0, 10.0));
    mode.gain = m.number("gain", Range::closed(-100.0, 100.0));
    if (mode.frequency_hz == 0.0 && mode.damping != 0.0)
      m.fail("damping", "expected 0 for a rigid-body mode (frequency_hz 0)");
    if (mode.frequency_hz > 0.0 && mode.damping == 0.0)
      m.fail("damping", "expected > 0 for a flexible mode");
    p.modes.push_back(mode);
  }
  if (p.variation_case > 0 && p.modes.size() != kBenchmarkModes)
    c.fail("variation_case", "expected 0 unless `modes` lists the benchmark's 7 modes, got " +
                                 std::to_string(p.variation_case) + " with " +
                                 std::to_string(p.modes.size()) + " modes");
  p = apply_ieej_variation(p, p.variation_case);
  if (p.seek_mode)
    p.modes[0] = IeejMode{0.0, 0.0, 1.0};  // the benchmark's seek model: mode 1 -> 1/s^2
  return p;
}

LinearPlantSpec ieej_spec(const IeejParams& p) {
  const int n_modes = static_cast<int>(p.modes.size());
  const int n = 2 * n_modes;
  const double kp = p.acceleration_constant();
  LinearPlantSpec s;
  s.info.name = p.name;
  // Not `= "A"`: g++ 12 warns falsely on assigning a 1-char literal (-Wrestrict, GCC bug 105329).
  s.info.input_unit = std::string("A");
  s.info.output_unit = "track";
  s.info.sample_time_s = p.sample_time_s;
  s.info.control_substeps = p.control_substeps;
  s.info.input_limit = p.input_limit;
  s.info.last_track = p.last_track;
  s.input_delay_s = p.input_delay_s;
  s.continuous.A = Eigen::MatrixXd::Zero(n, n);
  s.continuous.B = Eigen::VectorXd::Zero(n);
  s.continuous.C = Eigen::RowVectorXd::Zero(n);
  s.continuous.D = 0.0;
  s.velocity_row = Eigen::RowVectorXd::Zero(n);
  s.current_row = Eigen::RowVectorXd::Zero(n);
  s.current_feedthrough = 1.0;  // current-driven: the coil current is the input
  s.rest_direction = Eigen::VectorXd::Zero(n);

  double dc_gain = 0.0;  // P(0) [track / A] when there is no rigid body
  bool rigid = false;
  for (int i = 0; i < n_modes; ++i) {
    const IeejMode& m = p.modes[i];
    const int q = 2 * i, v = q + 1;
    s.continuous.C(q) = 1.0;
    if (m.frequency_hz == 0.0) {
      // Rigid body: q'' = Kp k u with the state [q, q' Ts] so both entries are tracks-sized.
      const double ts = p.sample_time_s;
      s.continuous.A(q, v) = 1.0 / ts;
      s.continuous.B(v) = kp * m.gain * ts;
      s.velocity_row(v) = 1.0 / ts;
      rigid = true;
    } else {
      const double w = 2.0 * std::numbers::pi * m.frequency_hz;
      s.continuous.A(q, v) = w;
      s.continuous.A(v, q) = -w;
      s.continuous.A(v, v) = -2.0 * m.damping * w;
      s.continuous.B(v) = kp * m.gain / w;
      s.velocity_row(v) = w;
      dc_gain += kp * m.gain / (w * w);
    }
  }
  if (rigid) {
    // A rigid body rests anywhere without current: only its position state carries p.
    for (int i = 0; i < n_modes; ++i)
      if (p.modes[i].frequency_hz == 0.0) {
        s.rest_direction(2 * i) =
            1.0;  // q_i is already in tracks (y = sum q); the first rigid mode carries p
        break;
      }
  } else if (dc_gain != 0.0) {
    // Equilibrium under the holding current u0 = p / P(0): q_i = Kp k_i u0 / w_i^2 (see the
    // header).
    for (int i = 0; i < n_modes; ++i) {
      const double w = 2.0 * std::numbers::pi * p.modes[i].frequency_hz;
      s.rest_direction(2 * i) = kp * p.modes[i].gain / (w * w) / dc_gain;
    }
  }
  return s;
}

std::unique_ptr<LinearPlantModel> make_ieej_v1(const Config& c) {
  return std::make_unique<LinearPlantModel>(ieej_spec(load_ieej_v1(c)));
}

}  // namespace hddservo::plant
