#pragma once
// The disturbance sources behind `make_disturbances` (plant/disturbance.hpp documents the YAML
// keys): resonant-filtered noise (the IEEJ benchmark's flutter / NRRO and the audio-vibration
// sets), the repeatable run-out table of one revolution, and any signal replayed from a CSV file.
// Everything is designed and allocated in the constructors; next() is real-time safe.
#include <Eigen/Dense>
#include <cstdint>
#include <string>
#include <vector>

#include "plant/disturbance.hpp"

namespace hddservo::plant {

// ---------------------------------------------------------------------------------------------
// Resonant-filtered white noise.
//
// One mode is the output of H(s) = K w^2 / (s^2 + 2 zeta w s + w^2) driven by continuous white
// noise of two-sided power spectral density S_w. Its stationary variance is
//   sigma^2 = S_w / (2 pi) * int |H(jv)|^2 dv = S_w K^2 w^4 / (4 zeta w^3) = S_w K^2 w / (4 zeta).
// The IEEJ benchmark writes its flutter modes as K = 2 zeta A (peak gain |H(jw)| = A), so
//   sigma^2 = A^2 zeta w S_w                                                      (resonant_rms)
// and normalises its driving noise as whitenoise(N, Ts) * sqrt(2 Ts) = randn (unit variance samples
// held for Ts by lsim), whose two-sided PSD is Ts: S_w = Ts = 60/7200/220 s (kIeejNoisePsd).
//
// Exact discretisation at the call period T. With the well-scaled state x = [q, q'/w]
//   x' = [[0, w], [-w, -2 zeta w]] x + [0, K w]^T v,   y = q,
// the stationary covariance is P = sigma^2 I (var q = var(q')/w^2 = S_w K^2 w / (4 zeta), cov = 0),
// and the sampled process is exactly x_{k+1} = Ad x_k + e_k, Ad = e^{A T}, with e_k white Gaussian
// of covariance Qd = int_0^T e^{As} B S_w B^T e^{A^T s} ds = P - Ad P Ad^T = sigma^2 (I - Ad Ad^T)
// (the discrete Lyapunov equation that the stationary P satisfies). We draw e_k = L n_k, L L^T =
// Qd, n_k ~ N(0, I), and start each mode from its stationary distribution x_0 = sigma n, so every
// sample, from the first, has variance sigma^2 exactly; the sampled process has no ZOH or aliasing
// error. (The benchmark's lsim holds its noise for Ts, which scales each mode's variance by about
// sinc^2(f Ts): -0.5 % at 750 Hz, -11 % at 5 kHz; we model the ideal white noise.)
struct ResonantMode {
  double frequency_hz = 0.0;  // f = w / (2 pi), undamped natural frequency [Hz]
  double zeta = 0.0;          // damping ratio, 0 < zeta <= 1
  double rms = 0.0;  // stationary standard deviation of this mode's output [unit where it enters]
};

// sigma = A sqrt(zeta w S_w) for the benchmark's form A 2 zeta w^2 / (s^2 + 2 zeta w s + w^2).
double resonant_rms(double amplitude, double zeta, double frequency_hz, double noise_psd);

// Two-sided PSD of the benchmark's driving noise: its PES sample time Ts = 60/7200/220 s [1/Hz].
inline constexpr double kIeejNoisePsd = 60.0 / 7200.0 / 220.0;

// The IEEJ benchmark's flutter / suspension modes (hdd_distparam_v1): frequency [Hz], zeta, A
// [track].
struct FlutterMode {
  double frequency_hz, zeta, amplitude;
};
const std::vector<FlutterMode>& ieej_flutter_modes();

// flutter.preset: ieej_v1, the benchmark's nine modes (ieej_flutter_modes).
enum class FlutterPreset { ieej_v1 };
inline const EnumNames<FlutterPreset>& flutter_preset_names() {
  static const EnumNames<FlutterPreset> names{{FlutterPreset::ieej_v1, "ieej_v1"}};
  return names;
}

// Sum of independent resonant modes, each with its own Rng (seeded from `seed` and its index).
class ResonantNoise final : public Disturbance {
 public:
  ResonantNoise(std::string name, const std::vector<ResonantMode>& modes, double sample_time_s,
                uint64_t seed);
  std::string name() const override { return name_; }
  double next() noexcept override;
  void restart() override;
  // Blocks of samples (the same numbers as next()): each mode's Gaussians drawn in bulk, then the
  // modes' recurrences stepped side by side, up to twelve modes in the lanes of three vectors.
  void add_to(double* dst, size_t n) override;

  // Analytic stationary variance of the sum: sum of rms_i^2 [unit^2].
  double variance() const;
  const std::vector<ResonantMode>& modes() const { return spec_; }
  // Discrete matrices of mode i (for tests): x_{k+1} = Ad x_k + L n_k.
  const Eigen::Matrix2d& transition(size_t i) const { return modes_[i].Ad; }
  const Eigen::Matrix2d& noise_factor(size_t i) const { return modes_[i].L; }

 private:
  struct Mode {
    Eigen::Matrix2d Ad;
    Eigen::Matrix2d L;
    double rms;
    uint64_t seed;
    Rng rng;
    Eigen::Vector2d x;
  };
  std::string name_;
  std::vector<ResonantMode> spec_;
  std::vector<Mode> modes_;
};

// Audio-vibration sets modelled on the FSSMC paper's three (Zheng, Chen & Tomizuka, sec. 5, Figs.
// 6-8: main peaks around 1200 Hz, 900 Hz and 2500 Hz). The paper's data are measured and not
// tabulated; the secondary peaks and the levels are ours (see disturbance_sources.cpp). preset: 1,
// 2 or 3.
std::vector<ResonantMode> audio_vibration_preset(int preset);

// ---------------------------------------------------------------------------------------------
// Repeatable run-out: one revolution of N sector values, repeated: d_k = table[k mod N].
// The benchmark's RRO (SetRRO.m) is sum_j A_j sin(2 pi h_j f_rev t + phi_j) at t = n Ts with
// f_rev Ts = 1/N, i.e. table[n] = sum_j A_j sin(2 pi h_j n / N + phi_j) + written_in[n].
std::vector<double> rro_revolution(int sectors_per_revolution, const std::vector<double>& harmonics,
                                   const std::vector<double>& amplitudes,
                                   const std::vector<double>& phases_rad,
                                   const std::vector<double>& written_in);

// The IEEJ benchmark's RRO (hdd_distparam_v1.m, SetRRO.m): harmonics 1, 2, 3 of the 120 Hz spindle
// at 0.15, 0.03, 0.006 track, and the benchmark's 220-value written-in sequence (RROSequence.mat),
// N = 220.
inline constexpr double kIeejRroAmplitudes[3] = {0.15, 0.03, 0.006};  // [track]
// The harmonics' phases of the `ieej_v1` presets [rad]. SetRRO.m draws them with MATLAB's legacy
// rand('state', 4) generator, which is not reproduced here; so they are fixed at 0 (each harmonic a
// sine starting at sector 0), independent of the scenario seed, and `phases_rad` sets others.
// `servo reproduce ieej` states how the score spreads over other phases.
inline constexpr double kIeejRroPhasesRad[3] = {0.0, 0.0, 0.0};
// RROSequence.mat, 220 values [track], sector 0 first (plant/ieej_rro_sequence.cpp).
const std::vector<double>& ieej_rro_written_in();

// rro.preset: ieej_v1, the benchmark's harmonics with its written-in sequence; ieej_v1_harmonics,
// the harmonics alone (plant/disturbance.hpp).
enum class RroPreset { ieej_v1, ieej_v1_harmonics };
inline const EnumNames<RroPreset>& rro_preset_names() {
  static const EnumNames<RroPreset> names{{RroPreset::ieej_v1, "ieej_v1"},
                                          {RroPreset::ieej_v1_harmonics, "ieej_v1_harmonics"}};
  return names;
}

class RepeatingTable final : public Disturbance {
 public:
  RepeatingTable(std::string name, std::vector<double> one_period);
  std::string name() const override { return name_; }
  double next() noexcept override {
    const double v = table_[index_];
    if (++index_ == table_.size()) index_ = 0;
    return v;
  }
  void restart() override { index_ = 0; }
  // One revolution repeats: `calls` later is (index + calls) mod N.
  void let_time_pass(int64_t calls) noexcept override {
    if (calls > 0)
      index_ = (index_ + static_cast<size_t>(calls % static_cast<int64_t>(table_.size()))) %
               table_.size();
  }
  void add_to(double* dst, size_t n) override;
  const std::vector<double>& table() const { return table_; }

 private:
  std::string name_;
  std::vector<double> table_;
  size_t index_ = 0;
};

// ---------------------------------------------------------------------------------------------
// Two-column (or wider) CSV series: a header row, then rows "key,value[,...]"; '#' lines and blank
// lines are skipped. The first column is `time_s` [s] or `sample` (an index, >= 0), strictly
// increasing. Every error is a ConfigError naming the file and the line.
struct CsvSeries {
  std::string path;
  std::string key_column;    // "time_s" or "sample"
  std::string value_column;  // the header name of the column read
  std::vector<double> key, value;
  std::vector<int> line;  // file line of each row (1-based)
};
// The largest data file read (common/config.hpp, read_checked_text: a FIFO, a directory or a device
// is refused before it is opened for a blocking read). A row is about 20 bytes of text and 20 bytes
// of series, so 64 MiB holds some 3 million rows (two minutes of one value per sample at 26.4 kHz).
inline constexpr std::size_t kMaxDataFileBytes = std::size_t{64} << 20;
// `value_column` empty: the second column.
CsvSeries read_csv_series(const std::string& path, const std::string& value_column = "");

// replay[].after_end, what a CsvReplay gives past its last row (below).
enum class AfterEnd { zero, hold, repeat };
inline const EnumNames<AfterEnd>& after_end_names() {
  static const EnumNames<AfterEnd> names{
      {AfterEnd::zero, "zero"}, {AfterEnd::hold, "hold"}, {AfterEnd::repeat, "repeat"}};
  return names;
}

// replay[].at, where a replayed signal enters: added to the head position (output), to the
// measurement only (sensor), or to the plant input, one value per sub-sample (input).
enum class ReplayAt { output, sensor, input };
inline const EnumNames<ReplayAt>& replay_at_names() {
  static const EnumNames<ReplayAt> names{
      {ReplayAt::output, "output"}, {ReplayAt::sensor, "sensor"}, {ReplayAt::input, "input"}};
  return names;
}

// Replays a CSV series, one value per call at the call period T (k-th call: t = k T, or sample k),
// linearly interpolated between rows; before the first row the first value. After the last row:
// zero, the last value held, or the record repeated with period (last key + last row spacing),
// which for a uniformly sampled record of n rows spaced dt is n dt.
class CsvReplay final : public Disturbance {
 public:
  CsvReplay(std::string name, const CsvSeries& series, double call_period_s, AfterEnd after_end,
            double scale);
  std::string name() const override { return name_; }
  double next() noexcept override;
  void restart() override;
  // The record runs in time: the next value is the one of call k + calls (repeats wrapped).
  void let_time_pass(int64_t calls) noexcept override;

 private:
  std::string name_;
  std::vector<double> at_;  // row positions in calls (time_s / T, or the sample index)
  std::vector<double> value_;
  AfterEnd after_end_;
  double period_ = 0.0;  // [calls], for repeat
  int64_t k_ = 0;        // calls so far
  double base_ = 0.0;    // start of the current repetition [calls]
  size_t cursor_ = 0;    // at_[cursor_] <= position < at_[cursor_ + 1]
};

}  // namespace hddservo::plant
