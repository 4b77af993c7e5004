#pragma once
// `servo reproduce ieej`: the IEEJ NSS HDD benchmark (Ver.1) scored the way its authors score it
// (example1/evperf.m, PES_PlotTD.m): for each controller, the track-following scenario
// config/scenarios/ieej_follow.yaml (every benchmark disturbance, RRO as SetRRO.m builds it, 1000
// revolutions after a 10 ms drop) on the 30 plant variations, and per case
//   NRPE 3-sigma = NRPE6sigma / 2 = 3 sqrt(mean_n var_r(PES[r, n]))     [% of track pitch]
//   RPEpp        = max_n RPE[n] - min_n RPE[n],  RPE[n] = mean_r PES[r, n]  [% TP]
//   total 3-sigma = 3 std(PES)                                            [% TP]
// (monitor/pes_metrics.hpp); then the mean and the worst over the 30 cases, the worst case named as
// the benchmark names it ("Model m, loop gain +10 %", plant/ieej_model.hpp) with our case number
// beside it. Controllers: the benchmark's example (followdemo.m,
// config/controllers/ieej_baseline.yaml) and every law in config/ that tracks on ieej_v1. For the
// example also: whether its 30-case scores fall inside the ranges evperf.m plots them on (NRPE
// 3-sigma 7-10 %TP, RPEpp 10-14 %TP), and the spread of its nominal score over other RRO harmonic
// phases (the benchmark draws them at random, SetRRO.m; our preset fixes 0). Then the same
// controllers on the benchmark's Ver.2 plant (hdd_plantparam_v2.m, config/plants/ieej_v2.yaml, the
// same disturbances, hdd_distparam_v2.m) over its 54 cases (model m = 1..18 x the three loop
// gains). The table's runs go through the fast simulator (experiments/ieej_batch.hpp: the same loop
// as `servo sim` and the real-time trio, summed in another order, scores equal to 1e-9 relative);
// score_ieej_case is the `servo sim` path, kept for single cases and for the tests that hold the
// two together.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "common/config.hpp"
#include "scenario/scenario.hpp"

namespace hddservo::experiments {

using scenario::ScenarioSpec;
using scenario::SeekSpec;
using scenario::Trace;

struct IeejScore {
  double nrpe_3sigma = 0.0;   // [% TP]
  double rpe_pp = 0.0;        // [% TP]
  double total_3sigma = 0.0;  // [% TP]
  bool finite = true;  // false if the metrics are missing or not finite, or total 3-sigma > 100 %
                       // TP (the loop does not hold the track: diverged)
};

struct IeejRunOptions {
  std::optional<double> duration_s;               // default: the scenario's (1001 revolutions)
  std::optional<std::vector<double>> rro_phases;  // override the RRO preset's harmonic phases [rad]
  uint64_t seed = 1;
  int threads = 1;  // for the laws run case by case on the fast path (BatchOptions::threads)
};

// One case c (0: nominal, 1..30) of `scenario_path` run with `controller` in place of the
// scenario's controller. `pes` (optional) receives the track-following PES (measured - target)
// [track].
IeejScore score_ieej_case(const std::string& scenario_path, const Config& controller, int c,
                          const IeejRunOptions& options, std::vector<double>* pes = nullptr);

// The same scores on the fast path (experiments/ieej_batch.hpp) for a list of cases: one
// disturbance record for all (the scenario's seed), the cases of an ieej_baseline-law controller as
// one batch, any other law case by case through the controller and refgen nodes. Equal to
// score_ieej_case to 1e-9 relative (the plant's sums ordered differently; tests/experiments).
// `pes`: the first case's PES from sample 0 [track].
std::vector<IeejScore> score_ieej_cases_fast(const std::string& scenario_path,
                                             const Config& controller,
                                             const std::vector<int>& cases,
                                             const IeejRunOptions& options,
                                             std::vector<double>* pes = nullptr);

struct IeejLawScores {
  std::string controller;        // controller file stem, e.g. "ieej_baseline"
  std::string law;               // law name
  int version = 1;               // plant: ieej_v1 (30 cases) or ieej_v2 (54)
  std::vector<IeejScore> cases;  // cases[c - 1], c = 1..30 (54)
  IeejScore mean, worst;
  int worst_nrpe_case = 0, worst_rpe_pp_case = 0, worst_total_case = 0;  // our case numbers
  int diverged = 0;  // cases that are not finite (then mean and worst are undefined)
};

// The 30 cases of one controller, with mean and worst.
IeejLawScores score_ieej_law(const std::string& scenario_path, const std::string& controller_path,
                             const IeejRunOptions& options);
// Mean and worst of already scored cases (every case must be finite for a finite mean; a diverged
// case is the worst of every metric).
void summarize_ieej_cases(IeejLawScores& s);

struct IeejExperimentOptions {
  std::optional<double> duration_s;  // shorter runs for a quick look (default: the scenario's)
  int phase_sets = 16;  // random RRO phase sets for the spread (nominal case, example only)
  bool plant_v2 =
      true;         // also score every controller on ieej_v2 (config/scenarios/ieej_v2_follow.yaml)
  int threads = 1;  // threads for the cases of the laws run case by case (same numbers)
};

// Runs everything; `repo_dir` holds config/; writes DIR/reproduce_ieej.json and SVGs; prints the
// tables.
nlohmann::json run_ieej_experiment(const std::string& repo_dir, const std::string& out_dir,
                                   std::ostream& log, const IeejExperimentOptions& options = {});

}  // namespace hddservo::experiments
