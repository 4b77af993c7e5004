#pragma once
// `servo sim`: a scenario run offline in lockstep, summarised with the same schema as a real-time
// run.
#include <nlohmann/json.hpp>
#include <string>

#include "scenario/scenario.hpp"

namespace hddservo::scenario {

struct SimResult {
  Trace trace;
  std::vector<monitor::SeekRecord> seeks;
  monitor::Summary summary;
};

// `plant_skips`: replay a launch's skipped samples offline (LockstepOptions::plant_skips); the
// summary then says so (`plant_skips_replayed`: runs and samples).
SimResult simulate(const ScenarioSpec& spec,
                   const std::vector<std::pair<int64_t, int64_t>>* plant_skips = nullptr);
// A launch's summary.json `skipped_runs`, checked for a replay of `spec`: the same number of
// samples, runs inside the run, sorted and apart, and fewer than the 10,000 a summary lists (more
// could have been cut). Throws std::runtime_error naming the file, the key and what was expected.
// The file is read as a configuration file is (read_checked_text): a FIFO or a directory is refused
// before it is opened for a blocking read, and a file past kMaxSummaryFileBytes (16 MiB; a
// summary's largest part, its skipped_runs, is at most 10,000 pairs, about 250 kB) before it is
// read.
inline constexpr std::size_t kMaxSummaryFileBytes = std::size_t{16} << 20;
std::vector<std::pair<int64_t, int64_t>> read_plant_skips(const std::string& summary_path,
                                                          const ScenarioSpec& spec);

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
