#pragma once
// `servo reproduce fssmc`: SMC vs FSSMC (Zheng, Chen & Tomizuka) in track following on the IEEJ
// benchmark plant `ieej_v1` (nominal, 26.4 kHz, control at Tu = T/2 through the notches) under the
// three audio-vibration sets. Per set: total PES 3-sigma of each law and the reduction beside the
// paper's (~20 %, 26 %, 13 %), the PES amplitude reduction at the set's main peak (paper: ~50 %),
// PES spectra with cumulative 3-sigma (Figs. 6-8), the measured sensitivity from vibration to PES
// (Fig. 9). Beyond the paper: the adaptive FSSMC against fixed, known peaks, and both laws over the
// benchmark's 30 plant variations. Every run goes through scenario::run_lockstep (the same math as
// the real-time trio).
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "common/config.hpp"
#include "monitor/spectrum.hpp"
#include "scenario/scenario.hpp"

namespace hddservo::experiments {

using scenario::ScenarioSpec;
using scenario::SeekSpec;
using scenario::Trace;

struct FollowOptions {
  double duration_s = 0.5;  // [s]
  double drop_s = 0.05;     // transient left out of the metrics [s]
  uint64_t seed = 1;
  int vibration = 1;                  // audio_vibration preset 1 | 2 | 3 (0: none)
  double sensor_noise_sigma = 0.015;  // [track] (IEEJ benchmark)
  double force_noise_sigma = 1.0e-4;  // [A] (IEEJ benchmark)
};

struct FollowResult {
  std::string law;
  Trace trace;
  std::vector<double> pes;        // y - r after the drop [track]
  std::vector<double> vibration;  // the output disturbance over the same samples [track]
  double total_3sigma = 0.0;      // 3 std(PES) [track]
  bool finite = true;
};

// One track-following run at position 0 (reference 0) with the given plant and controller YAML.
FollowResult run_follow(const Config& plant_config, const Config& law_config,
                        const FollowOptions& options);

// Peak sensitivity max |S(f)| over 100 Hz .. 10 kHz, measured: a track-following run with white
// sensor noise only (sigma 0.05 track, no vibration, no force noise), where the measured PES is S
// applied to the noise, so |S(f)| = ASD(PES)(f) / (sigma sqrt(2 T)) (Welch, 1024-sample segments, 2
// s). Returns {max |S| (linear), frequency [Hz]}; max |S| is infinite if the loop diverges.
struct PeakSensitivity {
  double max_gain = 0.0;
  double frequency_hz = 0.0;
  double db() const { return 20.0 * std::log10(max_gain); }
};
PeakSensitivity measure_peak_sensitivity(const Config& plant_config, const Config& law_config,
                                         uint64_t seed = 11);

// The main peak of each audio-vibration preset [Hz] (plant/disturbance_sources.cpp: 1200, 900,
// 2500).
double vibration_main_peak_hz(int preset);

// Runs everything; `repo_dir` holds config/; writes DIR/reproduce_fssmc.json and SVGs; returns the
// JSON.
nlohmann::json run_fssmc_experiment(const std::string& repo_dir, const std::string& out_dir,
                                    std::ostream& log);

}  // namespace hddservo::experiments
