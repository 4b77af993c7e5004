#pragma once
// The steps of `servo reproduce shim` that its files share (experiments/shim_experiment.cpp runs
// them in order; the public API is experiments/shim_experiment.hpp).
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "monitor/seek_metrics.hpp"
#include "refgen/shim_morris.hpp"
#include "scenario/scenario.hpp"

namespace hddservo::experiments::shim_steps {

// Sections 1-4 of the experiment on the planner alone (experiments/shim_profile_tables.cpp): the
// table of the five seek lengths (1 .. 10000 tracks: chosen samples, voltages [V], final-state
// errors, max |di/dt| [A/s] with 0, 1, 2 intermediate levels), the seek time curve of Fig. 4,
// Section IV's transition table against the exact search, and the reference plots of Figs. 4, 5, 6,
// 8, 9 in `out_dir`. `max_len`: the longest seek of the curve [track]. Returns the JSON entries
// "rows", "seek_time_curve" and "fast_timing".
nlohmann::json profile_tables(const refgen::ShimMorrisPlanner& planner,
                              const std::string& plant_name, double max_len,
                              const std::string& out_dir, std::ostream& log);

// Settling, overshoot and peak input of each of the scenario's seeks in a trace, on the true head
// position (experiments/across_papers.cpp).
std::vector<monitor::SeekMetrics> per_seek_metrics(const scenario::ScenarioSpec& spec,
                                                   const scenario::Trace& t);

// Across the three papers (experiments/across_papers.cpp): the scenario's seeks with PTOS and CNF
// (step reference) from ptos_vcm.yaml and cnf_vcm.yaml in the scenario's ../controllers beside the
// 2-DOF + Shim profile rows `closed_loop`; settle [ms] / overshoot [track] per seek and law, and
// with `with_scan` the design scans that picked the two configs. Returns the JSON entries
// "across_papers" and (with_scan) "across_design_scan".
nlohmann::json across_papers(const std::string& scenario_path, const scenario::ScenarioSpec& spec,
                             const std::string& plant_name, const nlohmann::json& closed_loop,
                             bool with_scan, std::ostream& log);

}  // namespace hddservo::experiments::shim_steps
