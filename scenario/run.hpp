#pragma once
// `servo sim`: a scenario run offline in lockstep, summarised with the same schema as a real-time
// run.
#include <nlohmann/json.hpp>
#include <string>

#include "scenario/controller_misses.hpp"
#include "scenario/scenario.hpp"

namespace hddservo::scenario {

struct SimResult {
  Trace trace;
  std::vector<monitor::SeekRecord> seeks;
  monitor::Summary summary;
};

// `controller_misses`: replay a launch's controller misses (LockstepOptions::controller_misses,
// read_controller_misses); the summary then says what was replayed (`controller_misses_replayed`).
SimResult simulate(const ScenarioSpec& spec,
                   const ControllerMissRecord* controller_misses = nullptr);

// --plots: the position/input trace, the track-following PES trace and spectrum with its cumulative
// 3-sigma, and (when the plant model is known, i.e. not in a replay) Bode plots of the plant,
// continuous and discrete. Returns the files written.
std::vector<std::string> write_run_plots(const std::string& dir, const Trace& trace,
                                         const std::vector<monitor::SeekRecord>& seeks,
                                         const monitor::RunInfo& info,
                                         const plant::PlantModel* model);

// The scenario as it was run, as one self-contained YAML file (DIR/scenario.yaml): plant (with its
// plant_overrides and --cases variation merged in), controller and refgen inline, the effective
// seed and duration (after --seed/--duration), seeks as kept, criteria and real-time settings, and
// disturbance `file:` paths made absolute. load_scenario() reads it back to the same run (tests
// check the digest).
std::string resolved_scenario_yaml(const ScenarioSpec& spec);
void write_resolved_scenario(const std::string& path, const ScenarioSpec& spec);

// What a run directory records beside summary.json for the report: DIR/scenario.yaml (the resolved
// scenario), DIR/machine.json (report::machine_info()) and DIR/loop.json (scenario/loop.hpp). The
// mains call it once, before the run.
void write_run_record(const std::string& dir, const ScenarioSpec& spec);

// Trace as CSV (one row per sample), for plotting elsewhere and for golden comparisons.
void write_trace_csv(const std::string& path, const Trace& trace);

}  // namespace hddservo::scenario
