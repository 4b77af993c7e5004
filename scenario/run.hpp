#pragma once
// `servo sim`: a scenario run offline in lockstep, summarised with the same schema as a real-time run.
#include <nlohmann/json.hpp>
#include <string>

#include "scenario/scenario.hpp"

namespace hddservo::scenario {

struct SimResult {
  Trace trace;
  std::vector<monitor::SeekRecord> seeks;
  nlohmann::json summary;
};

SimResult simulate(const ScenarioSpec& spec);

// --plots: the position/input trace, the track-following PES trace and spectrum with its cumulative
// 3-sigma, and (when the plant model is known, i.e. not in a replay) Bode plots of the plant,
// continuous and discrete. Returns the files written.
std::vector<std::string> write_run_plots(const std::string& dir, const Trace& trace, const std::vector<monitor::SeekRecord>& seeks,
                                         const monitor::RunInfo& info, const plant::PlantModel* model);

// Trace as CSV (one row per sample), for plotting elsewhere and for golden comparisons.
void write_trace_csv(const std::string& path, const Trace& trace);

}  // namespace hddservo::scenario
