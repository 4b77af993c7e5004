#include "plant/disturbance.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <stdexcept>

#include "plant/disturbance_sources.hpp"

namespace hddservo::plant {

WhiteNoise::WhiteNoise(std::string name, double sigma, uint64_t seed)
    : name_(std::move(name)), sigma_(sigma), seed_(seed), rng_(seed) {}

void WhiteNoise::add_to(double* dst, size_t n) {
  constexpr size_t kBlock = 1024;
  double g[kBlock];
  for (size_t i = 0; i < n; i += kBlock) {
    const size_t len = std::min(kBlock, n - i);
    rng_.fill_gaussian(g, len);
    for (size_t j = 0; j < len; ++j)
      dst[i + j] += sigma_ * g[j];  // next()'s sigma * gaussian(), added
  }
}

uint64_t source_seed(uint64_t scenario_seed, const std::string& source_name) {
  // FNV-1a over the name, then one splitmix64 round with the scenario seed.
  uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : source_name) h = (h ^ c) * 1099511628211ULL;
  uint64_t z = scenario_seed ^ h;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

void DisturbanceSet::restart() {
  for (auto* group : {&sensor, &output, &input})
    for (auto& d : *group) d->restart();
}

void DisturbanceSet::let_time_pass(int64_t samples, int substeps) noexcept {
  if (samples <= 0) return;
  for (auto* group : {&sensor, &output})
    for (auto& d : *group) d->let_time_pass(samples);
  for (auto& d : input) d->let_time_pass(samples * substeps);
}

namespace {

// A child that must be a mapping (so expect_only can check its keys).
Config mapping(const Config& parent, const std::string& key) {
  Config c = parent.at(key);
  if (!c.is_map())
    parent.fail(key, "expected a mapping (e.g. { preset: ... }), got a " +
                         std::string(c.is_sequence() ? "list" : "scalar"));
  return c;
}

std::string resolve(const Config& c, const std::string& file) {
  const std::filesystem::path p(file);
  if (p.is_absolute() || c.directory().empty()) return p.string();
  return (std::filesystem::path(c.directory()) / p).string();
}

// Builds a ResonantNoise, turning design errors into errors at the config key.
std::unique_ptr<Disturbance> resonant(const Config& c, const std::string& name,
                                      const std::vector<ResonantMode>& modes, double T,
                                      uint64_t seed) {
  try {
    return std::make_unique<ResonantNoise>(name, modes, T, source_seed(seed, name));
  } catch (const std::invalid_argument& e) {
    c.fail(e.what());
  }
}

std::unique_ptr<Disturbance> make_flutter(const Config& c, const PlantInfo& plant, uint64_t seed) {
  c.expect_only({"preset", "modes", "noise_psd", "scale"});
  if (c.has("preset") == c.has("modes")) c.fail("give exactly one of 'preset' or 'modes'");
  const double psd = c.number("noise_psd", kIeejNoisePsd, Range::positive());
  const double scale = c.number("scale", 1.0, Range::non_negative());
  std::vector<FlutterMode> list;
  if (c.has("preset")) {
    switch (c.enumerated("preset", flutter_preset_names())) {
      case FlutterPreset::ieej_v1:
        list = ieej_flutter_modes();
        break;
    }
  } else {
    const Config modes = c.at("modes");
    if (!modes.is_sequence() || modes.size() == 0)
      c.fail("modes", "expected a non-empty list of modes");
    for (size_t i = 0; i < modes.size(); ++i) {
      const Config m = modes.at(i);
      m.expect_only({"frequency_hz", "zeta", "amplitude"});
      list.push_back({m.number("frequency_hz", Range::positive()),
                      m.number("zeta", Range{0.0, 1.0, true}),
                      m.number("amplitude", Range::non_negative())});
    }
  }
  std::vector<ResonantMode> modes;
  for (const auto& m : list)
    modes.push_back(
        {m.frequency_hz, m.zeta, resonant_rms(scale * m.amplitude, m.zeta, m.frequency_hz, psd)});
  return resonant(c, "flutter", modes, plant.sample_time_s, seed);
}

std::unique_ptr<Disturbance> make_audio(const Config& c, const PlantInfo& plant, uint64_t seed) {
  c.expect_only({"preset", "peaks", "scale"});
  if (c.has("preset") == c.has("peaks"))
    c.fail("give exactly one of 'preset' (1, 2 or 3) or 'peaks'");
  const double scale = c.number("scale", 1.0, Range::non_negative());
  std::vector<ResonantMode> peaks;
  if (c.has("preset")) {
    peaks = audio_vibration_preset(static_cast<int>(c.integer("preset", 1, 3)));
  } else {
    const Config list = c.at("peaks");
    if (!list.is_sequence() || list.size() == 0)
      c.fail("peaks", "expected a non-empty list of peaks");
    for (size_t i = 0; i < list.size(); ++i) {
      const Config p = list.at(i);
      p.expect_only({"frequency_hz", "zeta", "bandwidth_hz", "level"});
      const double f = p.number("frequency_hz", Range::positive());
      if (p.has("zeta") == p.has("bandwidth_hz"))
        p.fail("give exactly one of 'zeta' or 'bandwidth_hz'");
      // Half-power bandwidth of a lightly damped resonance: 2 zeta f.
      const double zeta = p.has("zeta")
                              ? p.number("zeta", Range{0.0, 1.0, true})
                              : p.number("bandwidth_hz", Range{0.0, 2.0 * f, true}) / (2.0 * f);
      peaks.push_back({f, zeta, p.number("level", Range::non_negative())});
    }
  }
  for (auto& p : peaks) p.rms *= scale;
  return resonant(c, "audio_vibration", peaks, plant.sample_time_s, seed);
}

std::unique_ptr<Disturbance> make_rro(const Config& c, const PlantInfo& plant, uint64_t seed) {
  c.expect_only({"preset", "sectors_per_revolution", "spindle_rpm", "harmonics", "amplitudes",
                 "phases_rad", "written_in", "written_in_csv", "written_in_sigma", "scale"});
  // ieej_v1: the benchmark's RRO as SetRRO.m builds it (harmonics + written-in sequence);
  // ieej_v1_harmonics: the three harmonics alone. Both with fixed phases (kIeejRroPhasesRad).
  const bool preset = c.has("preset");
  const std::optional<RroPreset> preset_kind =
      preset ? std::optional(c.enumerated("preset", rro_preset_names())) : std::nullopt;
  if (preset && (c.has("harmonics") || c.has("amplitudes")))
    c.fail("preset", "give either 'preset' or 'harmonics'/'amplitudes', not both");
  const bool preset_written_in = preset_kind == RroPreset::ieej_v1;
  if (preset_written_in) {
    for (const char* key : {"written_in", "written_in_csv", "written_in_sigma"})
      if (c.has(key))
        c.fail(key,
               "preset ieej_v1 already includes the benchmark's written-in sequence; use preset "
               "ieej_v1_harmonics to give another one");
  }
  const long n = c.integer("sectors_per_revolution", preset ? 220 : -1, 1, 1000000);
  if (n < 1) c.fail("missing required key 'sectors_per_revolution'");
  if (preset_written_in && n != 220)
    c.fail("sectors_per_revolution",
           "preset ieej_v1's written-in sequence has 220 sectors, got " + std::to_string(n));
  const double rpm = c.number("spindle_rpm", preset ? 7200.0 : 0.0, Range::non_negative());
  if (rpm > 0.0) {
    // The revolution is N plant samples: N T = 60 / rpm.
    const double rev_s = n * plant.sample_time_s;
    if (std::abs(rev_s * rpm / 60.0 - 1.0) > 1e-6)
      c.fail(c.has("spindle_rpm") ? "spindle_rpm" : "preset",
             std::to_string(n) +
                 " sectors at the plant's T = " + std::to_string(plant.sample_time_s) + " s make " +
                 std::to_string(60.0 / rev_s) + " rpm, not " + std::to_string(rpm));
  }
  std::vector<double> amplitudes =
      preset ? std::vector<double>(std::begin(kIeejRroAmplitudes), std::end(kIeejRroAmplitudes))
             : (c.has("amplitudes") ? c.numbers("amplitudes", Range::non_negative())
                                    : std::vector<double>{});
  std::vector<double> harmonics;
  if (preset) {
    harmonics = {1.0, 2.0, 3.0};
  } else if (c.has("harmonics")) {
    harmonics = c.numbers("harmonics", Range::positive());
  } else {
    for (size_t j = 0; j < amplitudes.size(); ++j) harmonics.push_back(static_cast<double>(j + 1));
  }
  if (harmonics.size() != amplitudes.size())
    c.fail("harmonics", "expected as many harmonics as amplitudes (" +
                            std::to_string(amplitudes.size()) + "), got " +
                            std::to_string(harmonics.size()));
  for (size_t j = 0; j < harmonics.size(); ++j)
    if (harmonics[j] >= 0.5 * n)
      c.fail("harmonics", "harmonic " + std::to_string(harmonics[j]) +
                              " is at or above the Nyquist rate of " + std::to_string(n) +
                              " sectors");
  Rng rng(source_seed(seed, "rro"));
  std::vector<double> phases;
  if (c.has("phases_rad")) {
    phases = c.numbers("phases_rad");
    if (phases.size() != amplitudes.size())
      c.fail("phases_rad", "expected one phase per amplitude (" +
                               std::to_string(amplitudes.size()) + "), got " +
                               std::to_string(phases.size()));
  } else if (preset) {
    phases.assign(std::begin(kIeejRroPhasesRad),
                  std::end(kIeejRroPhasesRad));  // fixed: not the seed's
  } else {
    // Seeded random phases, uniform on [0, 2 pi) (the benchmark: rand(1) * 2 pi per harmonic).
    for (size_t j = 0; j < amplitudes.size(); ++j)
      phases.push_back(2.0 * std::numbers::pi * rng.uniform());
  }
  const int sources =
      int(c.has("written_in")) + int(c.has("written_in_csv")) + int(c.has("written_in_sigma"));
  if (sources > 1) c.fail("give at most one of 'written_in', 'written_in_csv', 'written_in_sigma'");
  std::vector<double> written;
  if (preset_written_in) {
    written = ieej_rro_written_in();
  } else if (c.has("written_in")) {
    written = c.numbers("written_in");
    if (written.size() != static_cast<size_t>(n))
      c.fail("written_in", "expected " + std::to_string(n) + " values (one per sector), got " +
                               std::to_string(written.size()));
  } else if (c.has("written_in_csv")) {
    const std::string path = resolve(c, c.string("written_in_csv"));
    const CsvSeries s = read_csv_series(path);
    if (s.key_column != "sample")
      c.fail("written_in_csv", path + ": the first column must be \"sample\" (the sector index)");
    if (s.key.size() != static_cast<size_t>(n) || s.key.back() != static_cast<double>(n - 1))
      c.fail("written_in_csv", path + ": expected sectors 0.." + std::to_string(n - 1) +
                                   ", one row each, got " + std::to_string(s.key.size()) + " rows");
    written = s.value;
  } else if (c.has("written_in_sigma")) {
    const double sigma = c.number("written_in_sigma", Range::non_negative());
    Rng wi(source_seed(seed, "rro.written_in"));
    for (long i = 0; i < n; ++i) written.push_back(sigma * wi.gaussian());
  }
  if (amplitudes.empty() && written.empty())
    c.fail("nothing to repeat: give 'preset', 'amplitudes' or a written-in sequence");
  std::vector<double> table =
      rro_revolution(static_cast<int>(n), harmonics, amplitudes, phases, written);
  const double scale = c.number("scale", 1.0, Range::non_negative());
  for (double& v : table) v *= scale;
  return std::make_unique<RepeatingTable>("rro", std::move(table));
}

void add_replay(const Config& r, size_t index, const PlantInfo& plant, DisturbanceSet& set) {
  r.expect_only({"file", "at", "column", "after_end", "scale"});
  const std::string path = resolve(r, r.string("file"));
  const ReplayAt at = r.enumerated("at", replay_at_names());
  const AfterEnd after = r.enumerated("after_end", AfterEnd::zero, after_end_names());
  const double scale = r.number("scale", 1.0, Range{});
  const CsvSeries s = read_csv_series(path, r.string("column", ""));
  const double period =
      at == ReplayAt::input ? plant.sample_time_s / plant.control_substeps : plant.sample_time_s;
  auto d = std::make_unique<CsvReplay>("replay[" + std::to_string(index) + "]:" + path, s, period,
                                       after, scale);
  switch (at) {
    case ReplayAt::output:
      set.output.push_back(std::move(d));
      break;
    case ReplayAt::sensor:
      set.sensor.push_back(std::move(d));
      break;
    case ReplayAt::input:
      set.input.push_back(std::move(d));
      break;
  }
}

}  // namespace

DisturbanceSet make_disturbances(const std::optional<Config>& cfg, const PlantInfo& plant,
                                 uint64_t seed) {
  DisturbanceSet set;
  if (!cfg) return set;
  if (!cfg->is_map()) cfg->fail("expected a mapping of disturbance sources");
  cfg->expect_only({"sensor_noise_sigma", "force_noise_sigma", "force_noise_sigma_at", "flutter",
                    "rro", "audio_vibration", "replay"});
  if (const double s = cfg->number("sensor_noise_sigma", 0.0, Range::non_negative()); s > 0.0)
    set.sensor.push_back(
        std::make_unique<WhiteNoise>("sensor_noise", s, source_seed(seed, "sensor_noise")));
  const ForceNoiseSigmaAt force_at = cfg->enumerated(
      "force_noise_sigma_at", ForceNoiseSigmaAt::substep, force_noise_sigma_at_names());
  if (const double s = cfg->number("force_noise_sigma", 0.0, Range::non_negative()); s > 0.0) {
    // "sample": the benchmark's 1 sigma with sampling T; per sub-sample T/n_u the same PSD needs
    // sigma sqrt(n_u).
    const double per_substep = force_at == ForceNoiseSigmaAt::sample
                                   ? s * std::sqrt(static_cast<double>(plant.control_substeps))
                                   : s;
    set.input.push_back(
        std::make_unique<WhiteNoise>("force_noise", per_substep, source_seed(seed, "force_noise")));
  }
  if (cfg->has("flutter"))
    set.output.push_back(make_flutter(mapping(*cfg, "flutter"), plant, seed));
  if (cfg->has("rro")) set.output.push_back(make_rro(mapping(*cfg, "rro"), plant, seed));
  if (cfg->has("audio_vibration"))
    set.output.push_back(make_audio(mapping(*cfg, "audio_vibration"), plant, seed));
  if (cfg->has("replay")) {
    const Config r = cfg->at("replay");
    if (r.is_map()) {
      add_replay(r, 0, plant, set);
    } else if (r.is_sequence()) {
      for (size_t i = 0; i < r.size(); ++i) {
        const Config item = r.at(i);
        if (!item.is_map()) item.fail("expected a mapping { file: ..., at: ... }");
        add_replay(item, i, plant, set);
      }
    } else {
      cfg->fail("replay", "expected a list of { file: ..., at: output|sensor|input } mappings");
    }
  }
  return set;
}

}  // namespace hddservo::plant
