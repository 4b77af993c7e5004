#include "plant/disturbance_sources.hpp"

#include <unsupported/Eigen/MatrixFunctions>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <sstream>
#include <stdexcept>

namespace hddservo::plant {

double resonant_rms(double amplitude, double zeta, double frequency_hz, double noise_psd) {
  // sigma^2 = A^2 zeta w S_w (derivation in the header).
  return std::abs(amplitude) * std::sqrt(zeta * 2.0 * std::numbers::pi * frequency_hz * noise_psd);
}

const std::vector<FlutterMode>& ieej_flutter_modes() {
  // IEEJ NSS HDD benchmark Ver.1, hdd_distparam_v1.m: disk flutter (0,0) 900 Hz, (0,1)+- 900 -+
  // 120, (0,2)+- 990 -+ 240, (0,3)+- 1440 -+ 360; suspension 3000 and 5000 Hz. Amplitudes in track.
  static const std::vector<FlutterMode> modes = {
      {750, 0.01, 0.09},   {780, 0.01, 0.17},   {900, 0.01, 0.20},
      {1020, 0.01, 0.17},  {1080, 0.005, 0.06}, {1230, 0.01, 0.09},
      {1800, 0.005, 0.06}, {3000, 0.002, 0.06}, {5000, 0.002, 0.12}};
  return modes;
}

std::vector<ResonantMode> audio_vibration_preset(int preset) {
  // Each set: a dominant narrow-band peak where the FSSMC paper's set has its main peak, plus a
  // subharmonic and a harmonic at lower levels (loudspeaker tones excite the drive's chassis at the
  // tone and its harmonics). Levels [track rms] are chosen so that the main peak dominates the PES
  // of the benchmark loop, as in the paper's Figs. 6-8 (total PES 3-sigma about 0.3-0.4 track).
  switch (preset) {
    case 1:
      return {{1200.0, 0.02, 0.08}, {600.0, 0.02, 0.015}, {2400.0, 0.01, 0.02}};
    case 2:
      return {{900.0, 0.02, 0.08}, {450.0, 0.02, 0.015}, {1800.0, 0.01, 0.02}};
    case 3:
      return {{2500.0, 0.01, 0.06}, {1250.0, 0.02, 0.02}, {3800.0, 0.01, 0.01}};
    default:
      throw std::invalid_argument("audio_vibration preset must be 1, 2 or 3");
  }
}

ResonantNoise::ResonantNoise(std::string name, const std::vector<ResonantMode>& modes,
                             double sample_time_s, uint64_t seed)
    : name_(std::move(name)), spec_(modes) {
  if (!(sample_time_s > 0.0))
    throw std::invalid_argument("resonant noise: sample time must be > 0");
  modes_.reserve(modes.size());
  for (size_t i = 0; i < modes.size(); ++i) {
    const ResonantMode& m = modes[i];
    if (!(m.frequency_hz > 0.0) || !(m.zeta > 0.0) || m.zeta > 1.0 || !(m.rms >= 0.0))
      throw std::invalid_argument("resonant noise: need frequency > 0, 0 < zeta <= 1, rms >= 0");
    const double w = 2.0 * std::numbers::pi * m.frequency_hz;
    Eigen::Matrix2d A;
    A << 0.0, w, -w, -2.0 * m.zeta * w;
    Mode mode;
    mode.Ad = (A * sample_time_s).exp();
    // Qd = sigma^2 (I - Ad Ad^T), symmetrised against rounding.
    Eigen::Matrix2d Qd =
        m.rms * m.rms * (Eigen::Matrix2d::Identity() - mode.Ad * mode.Ad.transpose());
    Qd = 0.5 * (Qd + Qd.transpose());
    if (m.rms > 0.0) {
      Eigen::LLT<Eigen::Matrix2d> llt(Qd);
      if (llt.info() != Eigen::Success)
        throw std::invalid_argument(
            "resonant noise: the discrete noise covariance is not positive definite "
            "(a mode far above the Nyquist frequency?)");
      mode.L = llt.matrixL();
    } else {
      mode.L.setZero();
    }
    mode.rms = m.rms;
    mode.seed = source_seed(seed, std::to_string(i));
    mode.rng.reseed(mode.seed);
    modes_.push_back(mode);
  }
  restart();
}

void ResonantNoise::restart() {
  for (Mode& m : modes_) {
    m.rng.reseed(m.seed);
    // Stationary start: x_0 ~ N(0, sigma^2 I).
    const double a = m.rng.gaussian();
    const double b = m.rng.gaussian();
    m.x = Eigen::Vector2d(m.rms * a, m.rms * b);
  }
}

double ResonantNoise::next() noexcept {
  double y = 0.0;
  for (Mode& m : modes_) {
    y += m.x(0);
    const double a = m.rng.gaussian();
    const double b = m.rng.gaussian();
    const Eigen::Vector2d n(a, b);
    m.x = m.Ad * m.x + m.L * n;
  }
  return y;
}

namespace {

// Up to twelve modes side by side (three AVX2 vectors, so the recurrences' latency chains overlap;
// the benchmark's flutter has nine modes); unused lanes are all zero.
constexpr size_t kModeLanes = 12;
struct ModeLanes {
  alignas(32) double a00[kModeLanes] = {}, a01[kModeLanes] = {}, a10[kModeLanes] = {},
                     a11[kModeLanes] = {};
  alignas(32) double l00[kModeLanes] = {}, l01[kModeLanes] = {}, l10[kModeLanes] = {},
                     l11[kModeLanes] = {};
  alignas(32) double x0[kModeLanes] = {}, x1[kModeLanes] = {};
};

// For k < len: position[k][lane] = x_0 at sample k, then x <- Ad x + L n_k with n_k =
// (noise[2k][lane], noise[2k + 1][lane]): next()'s m.x = m.Ad * m.x + m.L * n, each product row a_0
// x_0 + a_1 x_1 and then the two products summed, the same IEEE operations in the same order (no
// FMA: none is formed without -ffp-contract, and AVX2 does not enable FMA). Cloned for AVX2
// (run-time dispatch).
__attribute__((target_clones("avx512f", "avx2", "default"))) void step_mode_lanes(
    ModeLanes& g, const double* noise, double* position, size_t len) {
  for (size_t k = 0; k < len; ++k) {
    const double* n0 = noise + 2 * k * kModeLanes;
    const double* n1 = n0 + kModeLanes;
    for (size_t l = 0; l < kModeLanes; ++l) {
      position[k * kModeLanes + l] = g.x0[l];
      const double t0 =
          (g.a00[l] * g.x0[l] + g.a01[l] * g.x1[l]) + (g.l00[l] * n0[l] + g.l01[l] * n1[l]);
      const double t1 =
          (g.a10[l] * g.x0[l] + g.a11[l] * g.x1[l]) + (g.l10[l] * n0[l] + g.l11[l] * n1[l]);
      g.x0[l] = t0, g.x1[l] = t1;
    }
  }
}

}  // namespace

void ResonantNoise::add_to(double* dst, size_t n) {
  const size_t modes = modes_.size();
  if (modes == 0 || n == 0) return;
  const size_t groups = (modes + kModeLanes - 1) / kModeLanes;
  constexpr size_t kBlock =
      512;  // samples per block: a group's noise and positions (144 KiB) fit in L2
  std::vector<ModeLanes> lanes(groups);
  for (size_t i = 0; i < modes; ++i) {
    ModeLanes& g = lanes[i / kModeLanes];
    const size_t l = i % kModeLanes;
    const Mode& m = modes_[i];
    g.a00[l] = m.Ad(0, 0), g.a01[l] = m.Ad(0, 1), g.a10[l] = m.Ad(1, 0), g.a11[l] = m.Ad(1, 1);
    g.l00[l] = m.L(0, 0), g.l01[l] = m.L(0, 1), g.l10[l] = m.L(1, 0), g.l11[l] = m.L(1, 1);
    g.x0[l] = m.x(0), g.x1[l] = m.x(1);
  }
  // noise[group][2 k + j][lane], position[group][k][lane]; unused lanes stay 0.
  std::vector<double> noise(groups * 2 * kBlock * kModeLanes, 0.0),
      position(groups * kBlock * kModeLanes, 0.0);
  for (size_t start = 0; start < n; start += kBlock) {
    const size_t len = std::min(kBlock, n - start);
    for (size_t i = 0; i < modes; ++i)
      modes_[i].rng.fill_gaussian(
          &noise[(i / kModeLanes) * 2 * kBlock * kModeLanes + i % kModeLanes], 2 * len, kModeLanes);
    for (size_t g = 0; g < groups; ++g)
      step_mode_lanes(lanes[g], &noise[g * 2 * kBlock * kModeLanes],
                      &position[g * kBlock * kModeLanes], len);
    // next()'s y = sum of the modes' x_0 in mode order, from 0.
    for (size_t k = 0; k < len; ++k) {
      double y = 0.0;
      for (size_t i = 0; i < modes; ++i)
        y += position[((i / kModeLanes) * kBlock + k) * kModeLanes + i % kModeLanes];
      dst[start + k] += y;
    }
  }
  for (size_t i = 0; i < modes; ++i) {
    const ModeLanes& g = lanes[i / kModeLanes];
    modes_[i].x = Eigen::Vector2d(g.x0[i % kModeLanes], g.x1[i % kModeLanes]);
  }
}

double ResonantNoise::variance() const {
  double v = 0.0;
  for (const auto& m : spec_) v += m.rms * m.rms;
  return v;
}

std::vector<double> rro_revolution(int sectors, const std::vector<double>& harmonics,
                                   const std::vector<double>& amplitudes,
                                   const std::vector<double>& phases_rad,
                                   const std::vector<double>& written_in) {
  if (sectors < 1) throw std::invalid_argument("rro: sectors per revolution must be >= 1");
  if (harmonics.size() != amplitudes.size() || phases_rad.size() != amplitudes.size())
    throw std::invalid_argument("rro: harmonics, amplitudes and phases must have the same length");
  if (!written_in.empty() && written_in.size() != static_cast<size_t>(sectors))
    throw std::invalid_argument("rro: the written-in sequence must have one value per sector");
  std::vector<double> table(sectors, 0.0);
  // Summed in SetRRO.m's order: the harmonics one by one, then the written-in value.
  for (int n = 0; n < sectors; ++n) {
    double v = 0.0;
    for (size_t j = 0; j < harmonics.size(); ++j)
      v += amplitudes[j] *
           std::sin(2.0 * std::numbers::pi * harmonics[j] * n / sectors + phases_rad[j]);
    table[n] = written_in.empty() ? v : v + written_in[n];
  }
  return table;
}

void RepeatingTable::add_to(double* dst, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    dst[i] += table_[index_];
    if (++index_ == table_.size()) index_ = 0;
  }
}

RepeatingTable::RepeatingTable(std::string name, std::vector<double> one_period)
    : name_(std::move(name)), table_(std::move(one_period)) {
  if (table_.empty()) throw std::invalid_argument("repeating table: empty");
}

// ---------------------------------------------------------------------------------------------
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> split_fields(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string f;
  while (std::getline(ss, f, ',')) out.push_back(trim(f));
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

[[noreturn]] void csv_fail(const std::string& path, int line, const std::string& what) {
  throw ConfigError(path + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + what);
}

double parse_field(const std::string& path, int line, const std::string& column,
                   const std::string& text) {
  if (text.empty()) csv_fail(path, line, "column '" + column + "': expected a number, got nothing");
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v))
    csv_fail(path, line, "column '" + column + "': expected a number, got \"" + text + "\"");
  return v;
}

}  // namespace

CsvSeries read_csv_series(const std::string& path, const std::string& value_column) {
  std::istringstream in(read_checked_text(path, kMaxDataFileBytes,
                                          "a regular CSV file (a disturbance data file)",
                                          "a disturbance data file"));
  CsvSeries s;
  s.path = path;
  std::vector<std::string> header;
  size_t value_index = 1;
  std::string raw;
  int line = 0;
  while (std::getline(in, raw)) {
    ++line;
    const std::string text = trim(raw);
    if (text.empty() || text[0] == '#') continue;
    const std::vector<std::string> fields = split_fields(text);
    if (header.empty()) {
      header = fields;
      if (header.size() < 2)
        csv_fail(
            path, line,
            "expected a header row \"time_s,<name>\" or \"sample,<name>\", got \"" + text + "\"");
      if (header[0] != "time_s" && header[0] != "sample")
        csv_fail(path, line,
                 "the first column must be \"time_s\" or \"sample\", got \"" + header[0] + "\"");
      s.key_column = header[0];
      if (!value_column.empty()) {
        value_index = 0;
        for (size_t i = 1; i < header.size(); ++i)
          if (header[i] == value_column) value_index = i;
        if (value_index == 0)
          csv_fail(path, line, "no column \"" + value_column + "\" in the header");
      }
      s.value_column = header[value_index];
      continue;
    }
    if (fields.size() != header.size())
      csv_fail(path, line,
               "expected " + std::to_string(header.size()) +
                   " comma-separated fields (as in the header), got " +
                   std::to_string(fields.size()));
    const double key = parse_field(path, line, header[0], fields[0]);
    const double value = parse_field(path, line, header[value_index], fields[value_index]);
    if (key < 0.0)
      csv_fail(path, line,
               "column '" + header[0] + "': expected a number >= 0, got \"" + fields[0] + "\"");
    if (s.key_column == "sample" && key != std::floor(key))
      csv_fail(path, line,
               "column 'sample': expected a whole sample index, got \"" + fields[0] + "\"");
    if (!s.key.empty() && !(key > s.key.back()))
      csv_fail(path, line,
               "column '" + header[0] + "' must increase strictly (previous row " +
                   std::to_string(s.line.back()) + ": " + fields[0] + " is not after it)");
    s.key.push_back(key);
    s.value.push_back(value);
    s.line.push_back(line);
  }
  if (header.empty())
    csv_fail(path, 0, "no header row (expected \"time_s,<name>\" or \"sample,<name>\")");
  if (s.key.empty()) csv_fail(path, 0, "no data rows after the header");
  return s;
}

CsvReplay::CsvReplay(std::string name, const CsvSeries& series, double call_period_s,
                     AfterEnd after_end, double scale)
    : name_(std::move(name)), after_end_(after_end) {
  if (!(call_period_s > 0.0)) throw std::invalid_argument("csv replay: call period must be > 0");
  at_.reserve(series.key.size());
  value_.reserve(series.value.size());
  for (size_t i = 0; i < series.key.size(); ++i) {
    at_.push_back(series.key_column == "time_s" ? series.key[i] / call_period_s : series.key[i]);
    value_.push_back(scale * series.value[i]);
  }
  const size_t n = at_.size();
  const double spacing = n >= 2 ? at_[n - 1] - at_[n - 2] : 1.0;
  period_ = at_[n - 1] + spacing;
  restart();
}

void CsvReplay::restart() {
  k_ = 0;
  base_ = 0.0;
  cursor_ = 0;
}

void CsvReplay::let_time_pass(int64_t calls) noexcept {
  if (calls <= 0) return;
  k_ += calls;
  double p = static_cast<double>(k_) - base_;
  // Wrapped one repetition at a time, as next() does, so that base_ is the same double bit for bit.
  while (after_end_ == AfterEnd::repeat && p >= period_) {
    base_ += period_;
    p = static_cast<double>(k_) - base_;
  }
  // The row at or before p (next() scans on from there): a binary search, since a pause may jump
  // far.
  const auto after = std::upper_bound(at_.begin(), at_.end(), p);
  cursor_ = after == at_.begin() ? 0 : static_cast<size_t>(after - at_.begin()) - 1;
}

double CsvReplay::next() noexcept {
  const size_t n = at_.size();
  double p = static_cast<double>(k_) - base_;
  ++k_;
  if (after_end_ == AfterEnd::repeat && p >= period_) {
    base_ += period_;
    p -= period_;
    cursor_ = 0;
  }
  if (p <= at_[0]) return value_[0];
  while (cursor_ + 1 < n && at_[cursor_ + 1] <= p) ++cursor_;
  if (cursor_ + 1 >= n) {  // at or past the last row
    if (p == at_[n - 1]) return value_[n - 1];
    switch (after_end_) {
      case AfterEnd::zero:
        return 0.0;
      case AfterEnd::hold:
        return value_[n - 1];
      case AfterEnd::repeat: {
        // Between the last row and the start of the next repetition: towards the first value.
        const double f = (p - at_[n - 1]) / (period_ - at_[n - 1]);
        return value_[n - 1] + f * (value_[0] - value_[n - 1]);
      }
    }
    return 0.0;
  }
  const double f = (p - at_[cursor_]) / (at_[cursor_ + 1] - at_[cursor_]);
  return value_[cursor_] + f * (value_[cursor_ + 1] - value_[cursor_]);
}

}  // namespace hddservo::plant
