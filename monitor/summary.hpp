#pragma once
// summary.json: the contract between runs, reports and tests (its record:
// monitor/summary_record.hpp; its keys: docs/summary_json.md).
//
// The same function summarises an offline lockstep run, a live real-time run and a replayed log;
// they differ only in where the Trace and the timing reports come from.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/histogram.hpp"
#include "monitor/summary_record.hpp"
#include "monitor/trace.hpp"

namespace hddservo::monitor {

struct SeekRecord {
  int64_t id = 0;
  int64_t start_seq = 0;  // the seek command's first sample
  double from = 0.0, target = 0.0;
};

// Seeks as the reference stream shows them: a new seek id starts a seek at that sample.
std::vector<SeekRecord> seeks_from_trace(const Trace& trace, double initial_position);

struct LoopTimingStats {
  std::string process;
  bool realtime = false;
  int64_t period_ns = 0, cycles = 0, overruns = 0, deadline_misses = 0, missing_inputs = 0,
          allocations = 0;
  int64_t last_seq = -1;
  int64_t refused_inputs =
      0;  // messages the process's node refused, all causes (its stopped event lists them)
  int64_t skipped_inputs =
      0;  // controller: positions superseded before they were answered (after a stall)
  LatencyHistogram wake, exec;
};

struct Criteria {
  std::optional<double> settle_time_max_s;  // every seek settles within this [s]
  std::optional<double> pes_3sigma_max;     // track-following PES 3-sigma bound [output unit]
  std::optional<int64_t> deadline_misses_max;
  // The fraction of the run's samples the plant skipped (its own overruns: a stalled or stopped
  // plant process), at most; every run is judged on it (scenario key
  // criteria.skipped_samples_fraction_max).
  double skipped_samples_fraction_max = kSkippedSamplesFractionMax;
  // The default, 5 % of the samples: this 2-core VM's loaded launches skip about 1 % (1.17 % of
  // a 1.5 s demo launch at load average 17), a second's stop of the plant 17 %.
  static constexpr double kSkippedSamplesFractionMax = 0.05;
};

struct RunInfo {
  std::string scenario, mode;  // mode: "sim", "launch", "lockstep", "replay"
  std::string plant, law, output_unit = "track", input_unit = "A";
  std::string law_library;   // a plugin law's library, resolved ("" for a built-in law)
  double settle_band = 0.1;  // [output unit]
  double settle_window_s =
      0.02;  // settling is judged over [seek start, start + window) or to the next seek
  double initial_position = 0.0;
  double time_scale = 1.0;
  Criteria criteria;
  int sectors_per_revolution = 0;  // 0: not a rotating-media plant (no RPE/NRPE split)
  double track_pitch = 1.0;        // one track in output units
  // The write gate of track following (common/write_gate.hpp; plant YAML keys): inhibit above this
  // |PES| [output unit] (0: no gate), re-enable after this many good samples.
  double write_fault_threshold = 0.0;
  int64_t write_reenable_samples = 5;
};

// The `write_gate` section of summary.json: the gate run over each track-following window's PES
// (measured - target), each window starting inhibited: samples, inhibited, inhibit_ratio,
// over_threshold, writes_over_threshold (|PES| over the threshold while write was still enabled:
// the gate's one-sample latency). Null when the run has no gate.
Nullable<WriteGateSection> write_gate_summary(const Trace& trace,
                                              const std::vector<SeekRecord>& seeks,
                                              const RunInfo& info);

// RunInfo travels in the log (the monitor's run_info event) so that a replay needs nothing but the
// log.
nlohmann::json run_info_to_json(const RunInfo& info, double sample_time_s,
                                int64_t expected_samples);
RunInfo run_info_from_json(const nlohmann::json& j);

// PES windows: from each settled seek's settling sample to the next seek's start (or the end).
struct PesWindow {
  int64_t begin, end;
};
// Settling of each seek is judged over at most `settle_window` samples from its start.
std::vector<PesWindow> track_following_windows(const Trace& trace,
                                               const std::vector<SeekRecord>& seeks,
                                               double settle_band, int64_t settle_window);

// Track-following PES (measured minus target) over those windows, in sample order.
std::vector<double> following_pes(const Trace& trace, const std::vector<SeekRecord>& seeks,
                                  const RunInfo& info);

// FNV-1a over the exact bytes of measured positions and control outputs: equal digests mean
// bit-for-bit equal runs.
std::string trace_digest(const Trace& trace);

Summary summarize(const Trace& trace, const std::vector<SeekRecord>& seeks,
                  const std::vector<LoopTimingStats>& timing, const RunInfo& info);

// The failure add_safety records when the plant sent no safety report (a launcher that finds the
// report elsewhere, on a split launch's drive bus, takes it back out).
inline constexpr const char* kNoSafetyReport = "the plant sent no safety report";

// Puts the plant's safety report (plant::safety_report_json, carried by its "safety" event) in
// summary.json's `safety` section; a latched retract or a crash-stop hit fails the run, naming the
// cause and the sample. A null report (no "safety" event arrived) is recorded as such and fails
// too. The report's "emulator" object (the plant's stall record: emulator_stalls,
// emulator_stall_wall_s, ...) goes to summary.json's `plant` section instead.
void add_safety(Summary& summary, const nlohmann::json& safety);

// summary.json's `rate` of a live launch (the launcher adds it once the plant's report is filed:
// add_safety, launch/run_record.hpp finish_summary): the loop's rate beside what it lost.
// nominal_hz = 1 / (sample_time_s * time_scale); effective_hz = plant.loop_samples /
// plant.loop_wall_s (the samples the plant published over its loop's wall time, emulator stalls
// included); effective_over_nominal; and, side by side, control_misses, plant.emulator_stalls and
// plant.emulator_stall_wall_s. A value the summary lacks is null (no plant report: the plant died).
void add_rate(Summary& summary);

// The plant's safety report found where the monitor's summary lacks it (the launcher's copy of the
// "safety" event, from a split launch's drive bus): the kNoSafetyReport failure is withdrawn and
// the report is judged as add_safety judges the monitor's.
void take_safety_report(Summary& summary, const nlohmann::json& safety);

// The rule of every real-time loop: it never allocates after start-up. A loop that did fails the
// run; the failure names the process, and the law when it is a plugin's ("plugin:..."), whose
// allocations are its own. nullopt when it did not allocate.
std::optional<std::string> loop_allocations_failure(const std::string& process, int64_t allocations,
                                                    const std::string& law = "");
// The same rule applied to a summary, for a loop whose timing report only the launcher receives
// (the relay of a split launch): the failure appended when it allocated.
void judge_loop_allocations(Summary& summary, const std::string& process, int64_t allocations);

// Writes JSON with a trailing newline, atomically (a temporary file in the same folder, fsync,
// rename); throws std::runtime_error naming the file and the system's error (strerror), leaving no
// partial file.
void write_json(const std::string& path, const nlohmann::json& j);
// summary.json, the record as JSON (summary_record.hpp), written as write_json writes.
void write_summary(const std::string& path, const Summary& summary);
// A summary.json file read back through the record: throws std::runtime_error naming the file when
// it cannot be read or parsed, SummaryKeyError (with the file and the key's path) when it does not
// match the record.
Summary read_summary(const std::string& path);

}  // namespace hddservo::monitor
