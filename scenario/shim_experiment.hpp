#pragma once
// `servo reproduce shim`: Shim & Morris (paper 000) reproduced on vcm_emf.
//   - seeks of 1, 10, 100, 1000, 10000 tracks: chosen samples (k_cv, k_sw, k_settle, k_f), voltages, the
//     final-state errors, and max |di/dt| with 0, 1, 2 intermediate levels, at the timing chosen for
//     no levels (fixed) and with the timing re-chosen for the levels;
//   - the seek time vs length curve (the paper's Fig. 4, computed);
//   - Section IV's processor-friendly timing (transition table) against the exact search;
//   - reference plots like Figs. 4, 5, 6, 8, 9 (SVG);
//   - closed-loop seeks through scenario::run_lockstep with the 2-DOF law (settling time, overshoot).
// Writes DIR/reproduce_shim.json; returns it.
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>

namespace hddservo::scenario {

// `scenario_path`: a scenario YAML with the vcm_emf plant, the shim refgen section and a two_dof controller
// (config/scenarios/shim_seek.yaml).
nlohmann::json run_shim_experiment(const std::string& scenario_path, const std::string& out_dir, std::ostream& log);

// max |i(k+1) - i(k)| / Ts over a current profile [A/s] (the discrete rate of change, as in Fig. 9).
double max_didt(const std::vector<double>& current_a, double sample_time_s);

}  // namespace hddservo::scenario
