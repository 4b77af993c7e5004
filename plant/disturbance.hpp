#pragma once
// Disturbances: deterministic signals for a config and seed, one value per call, called once per
// (sub-)sample in order. Each source owns its own Rng seeded from (scenario seed, source name), so
// adding or removing one source never changes the numbers another produces.
//
// ---- YAML: a scenario's `disturbances:` mapping (every key optional; an absent mapping: none)
// ----
//   sensor_noise_sigma: 0.015    # [output unit] white Gaussian, one value per sample T, added to
//   the
//                                #   measured position only (the controller sees it; the head does
//                                not move)
//   force_noise_sigma: 1.0e-4    # [input unit] white Gaussian at the plant input (added to the
//   amplifier
//                                #   output), one value per control sub-sample T/n_u
//   force_noise_sigma_at: substep  # substep (default): sigma is per sub-sample, as written above;
//                                #   sample: sigma is "1 sigma with sampling T" as the IEEJ
//                                benchmark defines #   it, so each sub-sample gets sigma sqrt(n_u)
//                                (same PSD as sigma at T)
//   flutter:                     # output (NRRO): sum of resonant-filtered noises
//   (disturbance_sources.hpp)
//     preset: ieej_v1            #   the benchmark's nine modes: 750..5000 Hz, A = .09 .. .12
//     track; or modes:                     #   an explicit list instead of the preset:
//       - { frequency_hz: 900, zeta: 0.01, amplitude: 0.20 }   # A 2 zeta w^2 / (s^2 + 2 zeta w s +
//       w^2)
//     noise_psd: 3.7879e-5       #   two-sided PSD S_w of each driving white noise [1/Hz]; default
//     the
//                                #   benchmark's Ts = 60/7200/220 s (its whitenoise(N,Ts) * sqrt(2
//                                Ts)); #   each mode's variance is A^2 zeta w S_w
//     scale: 1.0                 #   multiplies every amplitude
//   rro:                         # output: repeatable run-out, one table of N sectors repeated
//   every revolution
//     preset: ieej_v1            #   the benchmark's RRO (SetRRO.m): harmonics 1,2,3 of 120 Hz at
//     0.15, 0.03,
//                                #   0.006 track plus its 220-value written-in sequence
//                                (RROSequence.mat), #   N = 220, 7200 rpm, phases fixed at 0 (not
//                                seeded; phases_rad overrides); #   ieej_v1_harmonics: the same
//                                harmonics and phases without the sequence
//     sectors_per_revolution: 220  # N; the revolution lasts N plant samples
//     spindle_rpm: 7200          #   optional check: N T must equal 60 / rpm (refused otherwise)
//     harmonics: [1, 2, 3]       #   multiples of the spindle frequency (default 1..n)
//     amplitudes: [0.15, 0.03, 0.006]  # [output unit]
//     phases_rad: [0, 1, 2]      #   optional; default: a preset's fixed phases, else seeded
//     uniform on [0, 2 pi) written_in: [ ... ]        #   optional per-sector written-in run-out, N
//     values [output unit], or written_in_csv: wi.csv     #   the same from a CSV (header
//     "sample,<name>", sector 0..N-1), or written_in_sigma: 0.01     #   a seeded white Gaussian
//     per-sector sequence of this sigma scale: 1.0                 #   multiplies the whole table
//   audio_vibration:             # output (lumped at the PES, as the FSSMC paper does): narrow-band
//   noise
//     preset: 1                  #   1 | 2 | 3: sets with main peaks near 1200 / 900 / 2500 Hz; or
//     peaks:                     #   an explicit list:
//       - { frequency_hz: 1200, bandwidth_hz: 48, level: 0.08 }  # level: rms [output unit];
//                                #   zeta: 0.02 instead of bandwidth_hz (half-power bandwidth = 2
//                                zeta f)
//     scale: 1.0                 #   multiplies every level
//   replay:                      # signals from CSV files; a list, or one mapping
//     - file: vib.csv            #   relative to the scenario file; header "time_s,<name>" or
//     "sample,<name>"
//       at: output               #   output | sensor | input (input: one value per sub-sample
//       T/n_u) column: vib              #   optional value column (default: the second) after_end:
//       zero          #   zero | hold | repeat scale: 1.0
// The IEEJ benchmark's full set: { sensor_noise_sigma: 0.015, force_noise_sigma: 1.0e-4,
//   force_noise_sigma_at: sample, flutter: { preset: ieej_v1 }, rro: { preset: ieej_v1 } }.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/config.hpp"
#include "common/rng.hpp"
#include "plant/model.hpp"

namespace hddservo::plant {

class Disturbance {
 public:
  virtual ~Disturbance() = default;
  virtual std::string name() const = 0;
  // The value for the next (sub-)sample. Real-time safe.
  virtual double next() noexcept = 0;
  // Back to the first sample, same sequence.
  virtual void restart() = 0;
  // `calls` calls' worth of time went by without a call: the plant paused its model through the
  // rest of a long overrun (plant/plant_node.hpp) while the disk turned on. A source locked to the
  // disk's rotation or to a recorded time base moves on by them, so that its next value is the one
  // of its true time (the RRO of sample k stays the RRO of sector k mod N, as the benchmark's
  // per-sector scores assume). A stationary random source ignores it: which of its draws comes next
  // does not change its statistics. Real-time safe.
  virtual void let_time_pass(int64_t calls) noexcept { (void)calls; }
  // dst[i] += the next n values, i = 0..n-1: the same numbers, bit for bit, as n calls of next(),
  // and the source left where those calls leave it. For drawing a record ahead of an offline run
  // (sources override it to draw in blocks; it may allocate, so it is not for the real-time loop).
  virtual void add_to(double* dst, size_t n) {
    for (size_t i = 0; i < n; ++i) dst[i] += next();
  }
};

// White Gaussian noise, sigma in the unit of where it enters.
class WhiteNoise final : public Disturbance {
 public:
  WhiteNoise(std::string name, double sigma, uint64_t seed);
  std::string name() const override { return name_; }
  double next() noexcept override { return sigma_ * rng_.gaussian(); }
  void restart() override { rng_.reseed(seed_); }
  void add_to(double* dst, size_t n) override;
  double sigma() const { return sigma_; }  // per call [unit where it enters]

 private:
  std::string name_;
  double sigma_;
  uint64_t seed_;
  Rng rng_;
};

// force_noise_sigma_at, what force_noise_sigma is the sigma of: one value per control sub-sample
// T/n_u (substep), or the benchmark's "1 sigma with sampling T" (sample: each sub-sample gets
// sigma sqrt(n_u), the same PSD).
enum class ForceNoiseSigmaAt { substep, sample };
inline const EnumNames<ForceNoiseSigmaAt>& force_noise_sigma_at_names() {
  static const EnumNames<ForceNoiseSigmaAt> names{{ForceNoiseSigmaAt::substep, "substep"},
                                                  {ForceNoiseSigmaAt::sample, "sample"}};
  return names;
}

// Seed for one source: splitmix-style mix of the scenario seed and a hash of the source name.
uint64_t source_seed(uint64_t scenario_seed, const std::string& source_name);

struct DisturbanceSet {
  std::vector<std::unique_ptr<Disturbance>>
      sensor;  // added to the measurement, once per sample [output unit]
  std::vector<std::unique_ptr<Disturbance>>
      output;  // added to the head position seen by the sensor, once per sample [output unit]
  std::vector<std::unique_ptr<Disturbance>>
      input;  // added to the plant input, once per sub-sample [input unit]
  void restart();
  // `samples` plant periods went by unstepped (Disturbance::let_time_pass): sensor and output
  // sources move on by that many calls, input sources by samples x substeps. Real-time safe.
  void let_time_pass(int64_t samples, int substeps) noexcept;
};

// Builds the set that a scenario's `disturbances:` mapping describes (keys above); an absent
// mapping gives none. Throws ConfigError naming file, line and key.
DisturbanceSet make_disturbances(const std::optional<Config>& disturbances, const PlantInfo& plant,
                                 uint64_t seed);

}  // namespace hddservo::plant
