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
                                         uint64_t seed = 11, double duration_s = 2.0);

// The main peak of each audio-vibration preset [Hz] (plant/disturbance_sources.cpp: 1200, 900,
// 2500).
double vibration_main_peak_hz(int preset);

// How much of the experiment runs. The defaults are `servo reproduce fssmc`'s; a test runs the same
// code with shorter runs, a smaller design scan and fewer plant variations (at -O0 the full
// experiment takes more than 15 minutes).
struct FssmcExperimentOptions {
  double comparison_s = 2.0;   // each run of the per-set comparison (Figs. 6-8, Fig. 9) [s]
  double three_peak_s = 0.5;   // each run of the paper's three-peak filter with b = 0.3 [s]
  double tuning_s = 1.0;       // each run of the design scan [s]
  double sensitivity_s = 2.0;  // each peak-sensitivity measurement of the scan [s]
  std::vector<double> scan_b = {0.2, 0.3, 0.4, 0.5, 0.6, 0.8};  // peak_filter b
  std::vector<double> scan_phase_deg = {0.0, 60.0, 90.0, 105.0, 120.0, 135.0, 150.0};  // [deg]
  double adaptive_s = 2.0;       // each run of the adaptive comparison [s]
  double adaptive_drop_s = 0.5;  // its transient left out of the metrics [s]
  int variation_cases = 30;      // ieej_v1 variation_case 1 .. this
  double variation_s = 0.5;      // each run of the variations check [s]
};

// Runs everything; `repo_dir` holds config/; writes DIR/reproduce_fssmc.json and SVGs; returns the
// JSON.
nlohmann::json run_fssmc_experiment(const std::string& repo_dir, const std::string& out_dir,
                                    std::ostream& log, const FssmcExperimentOptions& options = {});

}  // namespace hddservo::experiments
