#pragma once
// `servo reproduce shim`: Shim & Morris ("Discrete-Time Closed-Form Solution of Time-Optimal Seek
// Control for Hard Disk Drives") reproduced on vcm_emf.
//   - seeks of 1, 10, 100, 1000, 10000 tracks: chosen samples (k_cv, k_sw, k_settle, k_f),
//     voltages, the final-state errors, and max |di/dt| with 0, 1, 2 intermediate levels, at the
//     timing chosen for no levels (fixed) and with the timing re-chosen for the levels;
//   - the seek time vs length curve (the paper's Fig. 4, computed);
//   - Section IV's processor-friendly timing (transition table) against the exact search;
//   - reference plots like Figs. 4, 5, 6, 8, 9 (SVG);
//   - closed-loop seeks through scenario::run_lockstep with the 2-DOF law (settling time,
//     overshoot);
//   - across the three papers: the same seeks with PTOS and CNF (the CNF paper's laws, step
//     reference), from config/controllers/ptos_vcm.yaml and cnf_vcm.yaml, and the design scans
//     that picked them.
// Writes DIR/reproduce_shim.json; returns it. Files: shim_experiment.cpp (the run, the closed
// loop), shim_profile_tables.cpp (the planner's tables and figures), across_papers.cpp (PTOS / CNF
// and their scans).
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "common/config.hpp"
#include "monitor/seek_metrics.hpp"
#include "scenario/scenario.hpp"

namespace hddservo::experiments {

using scenario::ScenarioSpec;
using scenario::SeekSpec;
using scenario::Trace;

// `scenario_path`: a scenario YAML with the vcm_emf plant, the shim refgen section and a two_dof
// controller (config/scenarios/shim_seek.yaml). PTOS and CNF of the across-papers table come from
// ptos_vcm.yaml and cnf_vcm.yaml in the scenario's ../controllers; `with_scan` adds their design
// scans (scan_ptos, scan_cnf).
nlohmann::json run_shim_experiment(const std::string& scenario_path, const std::string& out_dir,
                                   std::ostream& log, bool with_scan = true);

// --- Across the three papers: PTOS and CNF (step reference) on the scenario's plant and seeks ---

// The scenario's seeks through run_lockstep with `law` (a controller YAML) and a step planner: the
// laws plan the motion themselves. Metrics on the true head position, one entry per seek, in the
// scenario's order.
std::vector<monitor::SeekMetrics> run_step_law_seeks(const ScenarioSpec& spec, const Config& law);

// The design rule of the scan: a design is admissible when every seek settles in its window and
// every overshoot is within the settle band; among admissible designs the smallest worst settling
// time wins, ties (within one sample) going to the smaller mean settling time.
struct AcrossScore {
  bool all_settled = false;
  double max_overshoot = 0.0;   // [track]
  double worst_settle_s = 0.0;  // max over the seeks [s]
  double mean_settle_s = 0.0;   // [s]
};
AcrossScore score_across(const std::vector<monitor::SeekMetrics>& seeks);
bool across_admissible(const AcrossScore& s, double settle_band);
bool across_better(const AcrossScore& a, const AcrossScore& b,
                   double sample_time_s);  // a strictly preferred

// One candidate of the scan: the base config with its `design:` / `estimator:` entries overridden.
struct AcrossCandidate {
  nlohmann::json
      design;  // the overridden entries, e.g. {"design": {"bandwidth_hz": 300}, "estimator": {...}}
  AcrossScore score;
  bool admissible = false;
};
struct AcrossScan {
  std::vector<AcrossCandidate> candidates;
  int pick = -1;  // index into candidates, -1 if none is admissible
};
// The grid of config/controllers/ptos_vcm.yaml's and cnf_vcm.yaml's comments, around the base
// config.
AcrossScan scan_ptos(const ScenarioSpec& spec, const Config& base);
AcrossScan scan_cnf(const ScenarioSpec& spec, const Config& base);

// max |i(k+1) - i(k)| / Ts over a current profile [A/s] (the discrete rate of change, as in Fig.
// 9).
double max_didt(const std::vector<double>& current_a, double sample_time_s);

}  // namespace hddservo::experiments
