#pragma once
// The IEEJ NSS HDD benchmark's PES metrics (PESEval.m / PES_PlotTD.m of the benchmark).
//
// After dropping the first `drop_s` seconds (the benchmark: 10 ms), the PES is cut into R whole
// revolutions of N sectors, pes[r N + n] (n the sector, counted from the first kept sample):
//   RPE[n]    = (1/R) sum_r pes[r N + n]                 repeatable position error, per sector
//   RPEpp     = max_n RPE[n] - min_n RPE[n]
//   NRPE      = PES - RPE (each sample minus its sector's mean)
//   var[n]    = 1/(R-1) sum_r (pes[r N + n] - RPE[n])^2  per-sector variance (the benchmark's
//   std(.,0,2)) NRPE 3sig = 3 sqrt((1/N) sum_n var[n]) total 3sig = 3 std(PES) over every kept
//   sample (unbiased, mean removed), rms = sqrt(mean(PES^2)).
// The %-of-track-pitch values divide by the track pitch in the PES's unit (1 for PES in tracks).
// Offline analysis: allocates, throws std::invalid_argument on unusable input (fewer than 2
// revolutions).
#include <cstdint>
#include <vector>

namespace hddservo::monitor {

struct PesMetrics {
  double total_3sigma = 0.0, rms = 0.0, rpe_pp = 0.0, nrpe_3sigma = 0.0;  // [output unit]
  double total_3sigma_pct_tp = 0.0, rpe_pp_pct_tp = 0.0,
         nrpe_3sigma_pct_tp = 0.0;  // [% of track pitch]
  int64_t samples = 0;              // kept after the drop (all used by total_3sigma and rms)
  int revolutions = 0;              // whole revolutions used by RPE and NRPE
};

PesMetrics pes_metrics(const std::vector<double>& pes, double sample_time_s,
                       int sectors_per_revolution, double drop_s,
                       double track_pitch_in_output_unit);

// RPE per sector (the same cut as pes_metrics), for plots and tests.
std::vector<double> repeatable_pes(const std::vector<double>& pes, double sample_time_s,
                                   int sectors_per_revolution, double drop_s);

}  // namespace hddservo::monitor
