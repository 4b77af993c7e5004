#pragma once
// summary.json as one typed record: every key every writer sets (the monitor, `servo sim`, `servo
// replay`, the launcher) is one field of a struct below, and the verdict (`passed`, `failures`) has
// one rule.
//
// Adding a key is one member and one line in its struct's fields() (the key's name, next to the
// member). to_json writes the record, from_json reads one back and refuses a key the record does
// not have (naming it, with its path), and summary_key_table() lists every key for
// docs/summary_json.md, whose generated block a test compares with it
// (tests/monitor/summary_record_test.cpp).
//
// How a member's C++ type says what the key does:
//   T                 always written;
//   std::optional<T>  written only when set (absent otherwise);
//   Nullable<T>       always written, null when not set;
//   Number            a JSON number kept as it came (integer or floating), for values whose writer
//   chooses
//                     (a criterion's bound; the plant's stall report, printed with %.9g);
//   nlohmann::json    a section another module owns and documents (the plant's safety report, ...).
// nlohmann::json objects keep their keys sorted, so the order of fields() does not change the
// bytes.
#include <algorithm>
#include <array>
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

namespace hddservo::monitor {

// A key that is always written, null when it has no value.
template <class T>
struct Nullable : std::optional<T> {
  Nullable() = default;
  Nullable(std::nullopt_t) {}                        // NOLINT(google-explicit-constructor)
  Nullable(T v) : std::optional<T>(std::move(v)) {}  // NOLINT(google-explicit-constructor)
  Nullable& operator=(T v) {
    std::optional<T>::operator=(std::move(v));
    return *this;
  }
};

// A JSON number as its writer made it (an integer stays an integer, 1.0 stays 1.0); null is
// refused.
struct Number {
  nlohmann::json value = 0;
  Number() = default;
  template <class T, class = std::enable_if_t<std::is_arithmetic_v<T>>>
  Number(T v) : value(v) {}  // NOLINT(google-explicit-constructor): a number is a Number
  double as_double() const { return value.get<double>(); }
  int64_t as_int() const { return value.get<int64_t>(); }
};
void to_json(nlohmann::json& j, const Number& n);
void from_json(const nlohmann::json& j, Number& n);

// summary.json read back with a key it does not know, a missing key or a value of the wrong type:
// the key's path (e.g. `pes.benchmark.rpe_pp`) and what was expected.
struct SummaryKeyError : std::runtime_error {
  std::string path, detail;
  SummaryKeyError(std::string key_path, std::string what)
      : std::runtime_error(key_path.empty() ? what : key_path + ": " + what),
        path(std::move(key_path)),
        detail(std::move(what)) {}
};

// A record is a struct with `using is_record = void;` and a static fields(self, f) that calls
// f(key, member) for each of its keys.
template <class T>
concept Record = requires {
  typename T::is_record;
};

// [first sample, length] of a run of samples (gaps, skipped runs).
using SampleRun = std::array<int64_t, 2>;

struct EmulatorStall {
  using is_record = void;
  Number seq, wall_s;
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("seq", s.seq);
    f("wall_s", s.wall_s);
  }
};

// `plant`: what ran (the monitor's), and the emulator's stalls (the plant's safety report's
// "emulator" object: a launcher's own summary may have only those).
struct PlantSection {
  using is_record = void;
  std::optional<std::string> name, output_unit, input_unit;
  std::optional<Number> emulator_stalls, emulator_stall_wall_s, emulator_stall_max_s;
  std::optional<std::vector<EmulatorStall>> emulator_stall_longest;
  // The plant's loop: samples published and its wall time from sample 0's first scheduled tick to
  // the loop's end, stalls included [s] (what `rate` is computed from).
  std::optional<Number> loop_samples, loop_wall_s;
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("name", s.name);
    f("output_unit", s.output_unit);
    f("input_unit", s.input_unit);
    f("emulator_stalls", s.emulator_stalls);
    f("emulator_stall_wall_s", s.emulator_stall_wall_s);
    f("emulator_stall_max_s", s.emulator_stall_max_s);
    f("emulator_stall_longest", s.emulator_stall_longest);
    f("loop_samples", s.loop_samples);
    f("loop_wall_s", s.loop_wall_s);
  }
};

// `rate` of a live launch (monitor/summary.hpp add_rate): the rate the loop was asked for and the
// one it achieved, beside the two kinds of lateness, each null where the plant sent no report.
struct RateSection {
  using is_record = void;
  Nullable<double> nominal_hz, effective_hz, effective_over_nominal;
  Nullable<Number> loop_samples, loop_wall_s, control_misses, emulator_stalls,
      emulator_stall_wall_s;
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("nominal_hz", s.nominal_hz);
    f("effective_hz", s.effective_hz);
    f("effective_over_nominal", s.effective_over_nominal);
    f("loop_samples", s.loop_samples);
    f("loop_wall_s", s.loop_wall_s);
    f("control_misses", s.control_misses);
    f("emulator_stalls", s.emulator_stalls);
    f("emulator_stall_wall_s", s.emulator_stall_wall_s);
  }
};

struct SeekRow {
  using is_record = void;
  int64_t id = 0, start_seq = 0;
  double from = 0.0, target = 0.0, length = 0.0;
  bool settled = false;
  Nullable<double> settling_time_s;
  double overshoot = 0.0, peak_abs_u = 0.0;
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("id", s.id);
    f("start_seq", s.start_seq);
    f("from", s.from);
    f("target", s.target);
    f("length", s.length);
    f("settled", s.settled);
    f("settling_time_s", s.settling_time_s);
    f("overshoot", s.overshoot);
    f("peak_abs_u", s.peak_abs_u);
  }
};

// `pes.benchmark`: the IEEJ benchmark's cut of the longest following window
// (monitor/pes_metrics.hpp).
struct PesBenchmark {
  using is_record = void;
  int64_t first_sample = 0, end_sample = 0;
  int sectors_per_revolution = 0;
  double drop_s = 0.0;
  int revolutions = 0;
  double total_3sigma = 0.0, rpe_pp = 0.0, nrpe_3sigma = 0.0;
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("first_sample", s.first_sample);
    f("end_sample", s.end_sample);
    f("sectors_per_revolution", s.sectors_per_revolution);
    f("drop_s", s.drop_s);
    f("revolutions", s.revolutions);
    f("total_3sigma", s.total_3sigma);
    f("rpe_pp", s.rpe_pp);
    f("nrpe_3sigma", s.nrpe_3sigma);
  }
};

struct PesSection {
  using is_record = void;
  int64_t samples = 0;
  double mean = 0.0, rms = 0.0, total_3sigma = 0.0;
  // A rotating plant's (servo_sectors), in % of the track pitch.
  std::optional<double> total_3sigma_pct_tp, nrpe_3sigma_pct_tp, rpe_pp_pct_tp;
  std::optional<PesBenchmark> benchmark;
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("samples", s.samples);
    f("mean", s.mean);
    f("rms", s.rms);
    f("total_3sigma", s.total_3sigma);
    f("total_3sigma_pct_tp", s.total_3sigma_pct_tp);
    f("nrpe_3sigma_pct_tp", s.nrpe_3sigma_pct_tp);
    f("rpe_pp_pct_tp", s.rpe_pp_pct_tp);
    f("benchmark", s.benchmark);
  }
};

struct WriteGateSection {
  using is_record = void;
  double threshold = 0.0;
  int64_t reenable_samples = 0, samples = 0, inhibited = 0;
  double inhibit_ratio = 0.0;
  int64_t over_threshold = 0, writes_over_threshold = 0;
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("threshold", s.threshold);
    f("reenable_samples", s.reenable_samples);
    f("samples", s.samples);
    f("inhibited", s.inhibited);
    f("inhibit_ratio", s.inhibit_ratio);
    f("over_threshold", s.over_threshold);
    f("writes_over_threshold", s.writes_over_threshold);
  }
};

// A loop's latency histogram (common/histogram.hpp); bins sparse, [bin index, count].
struct LatencySection {
  using is_record = void;
  int64_t count = 0, p50 = 0, p99 = 0, p999 = 0, max = 0, max_seq = -1, overflow = 0;
  int32_t bin_ns = 0;
  std::vector<std::array<int64_t, 2>> bins;
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("count", s.count);
    f("p50", s.p50);
    f("p99", s.p99);
    f("p999", s.p999);
    f("max", s.max);
    f("max_seq", s.max_seq);
    f("overflow", s.overflow);
    f("bin_ns", s.bin_ns);
    f("bins", s.bins);
  }
};

// `timing.<process>`: one loop's timing report.
struct LoopTimingSection {
  using is_record = void;
  bool realtime = false;
  int64_t period_ns = 0, cycles = 0, overruns = 0, deadline_misses = 0, missing_inputs = 0,
          refused_inputs = 0, skipped_inputs = 0, allocations = 0, last_seq = -1;
  LatencySection wake_latency_ns, exec_time_ns;
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("realtime", s.realtime);
    f("period_ns", s.period_ns);
    f("cycles", s.cycles);
    f("overruns", s.overruns);
    f("deadline_misses", s.deadline_misses);
    f("missing_inputs", s.missing_inputs);
    f("refused_inputs", s.refused_inputs);
    f("skipped_inputs", s.skipped_inputs);
    f("allocations", s.allocations);
    f("last_seq", s.last_seq);
    f("wake_latency_ns", s.wake_latency_ns);
    f("exec_time_ns", s.exec_time_ns);
  }
};

// `criteria[]`: one criterion judged; measured null when it cannot be evaluated.
struct CriterionRow {
  using is_record = void;
  std::string name;
  Number bound;
  Nullable<Number> measured;
  bool passed = false;
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("name", s.name);
    f("bound", s.bound);
    f("measured", s.measured);
    f("passed", s.passed);
  }
};

// `messages`: what the monitor received (monitor/trace_builder.hpp MessageCounts).
struct MessagesSection {
  using is_record = void;
  int64_t positions = 0, truths = 0, controls = 0, references = 0, timing_reports = 0, events = 0,
          duplicates = 0, out_of_order = 0, bad_values = 0, non_finite_positions = 0,
          non_finite_truths = 0, unknown = 0, out_of_run = 0, bad_key = 0, positions_from_truth = 0,
          controls_from_truth = 0;
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("positions", s.positions);
    f("truths", s.truths);
    f("controls", s.controls);
    f("references", s.references);
    f("timing_reports", s.timing_reports);
    f("events", s.events);
    f("duplicates", s.duplicates);
    f("out_of_order", s.out_of_order);
    f("bad_values", s.bad_values);
    f("non_finite_positions", s.non_finite_positions);
    f("non_finite_truths", s.non_finite_truths);
    f("unknown", s.unknown);
    f("out_of_run", s.out_of_run);
    f("bad_key", s.bad_key);
    f("positions_from_truth", s.positions_from_truth);
    f("controls_from_truth", s.controls_from_truth);
  }
};

// `gaps` (runs, at most 1,000 each) and `gap_runs` (how many in all), per channel.
template <class T>
struct PerChannel {
  using is_record = void;
  T position{}, truth{}, control{}, reference{};
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("position", s.position);
    f("truth", s.truth);
    f("control", s.control);
    f("reference", s.reference);
  }
};

// `log`: servo replay's reading of the log (transport/lcm_log_reader.hpp).
struct LogSection {
  using is_record = void;
  std::string path;
  int64_t events = 0;
  int64_t other_channels = 0;  // events on channels not the run's (e.g. LCM_SELF_TEST)
  int64_t corrupt_bytes = 0, corrupt_runs = 0, truncated_bytes = 0;
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("path", s.path);
    f("events", s.events);
    f("other_channels", s.other_channels);
    f("corrupt_bytes", s.corrupt_bytes);
    f("corrupt_runs", s.corrupt_runs);
    f("truncated_bytes", s.truncated_bytes);
  }
};

// `controller_misses_replayed`: servo sim --controller-misses-from
// (scenario/controller_misses.hpp): the summary whose record was replayed and the exceptions in it.
struct ControllerMissesReplayed {
  using is_record = void;
  std::string record;
  int64_t late_answers = 0;          // accepted controls in force after the tick after their sample
  int64_t never_in_force = 0;        // accepted controls never in force (a newer one was first)
  int64_t refused_controls = 0;      // controls the plant refused (stale, ...)
  int64_t unpublished_ticks = 0;     // ticks whose position went only into the truth
  int64_t superseded_positions = 0;  // received positions the controller never answered
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("record", s.record);
    f("late_answers", s.late_answers);
    f("never_in_force", s.never_in_force);
    f("refused_controls", s.refused_controls);
    f("unpublished_ticks", s.unpublished_ticks);
    f("superseded_positions", s.superseded_positions);
  }
};

// `processes.<name>`: how a launched process ended.
struct ProcessRecord {
  using is_record = void;
  int64_t pid = 0;
  std::string outcome;
  Nullable<int64_t> exit_code;
  Nullable<std::string> signal;
  Nullable<double> ended_at_s;
  bool stopped_by_launcher = false, ended_early = false;
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("pid", s.pid);
    f("outcome", s.outcome);
    f("exit_code", s.exit_code);
    f("signal", s.signal);
    f("ended_at_s", s.ended_at_s);
    f("stopped_by_launcher", s.stopped_by_launcher);
    f("ended_early", s.ended_early);
  }
};

// `cpu.<name>`: a reaped process's CPU time over the run's wall time, where it ran, how it was
// scheduled; for an observer (the monitor, the bridge) also its CPU while the loop ran at rate, as
// it measured it itself (common/cpu_window.hpp: its "cpu_in_run" event), without its start-up and
// shutdown.
struct CpuRecord {
  using is_record = void;
  double cpu_s = 0.0, share = 0.0;
  std::string cpus_allowed, scheduling;
  std::optional<double> in_run_cpu_s, in_run_wall_s, in_run_share;
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("cpu_s", s.cpu_s);
    f("share", s.share);
    f("cpus_allowed", s.cpus_allowed);
    f("scheduling", s.scheduling);
    f("in_run_cpu_s", s.in_run_cpu_s);
    f("in_run_wall_s", s.in_run_wall_s);
    f("in_run_share", s.in_run_share);
  }
};

// `split`: a --split launch's namespaces and relay.
struct SplitSection {
  using is_record = void;
  std::map<std::string, std::string> namespaces;
  std::vector<std::string> plant_interfaces;
  std::string host_namespace;
  nlohmann::json
      relay;  // the relay's "counts" event (transport/bus_relay.hpp), null when none came
  std::optional<std::string> relay_outcome;
  std::vector<std::string> plant_events_not_relayed;
  bool safety_from_the_drive = false;
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("namespaces", s.namespaces);
    f("plant_interfaces", s.plant_interfaces);
    f("host_namespace", s.host_namespace);
    f("relay", s.relay);
    f("relay_outcome", s.relay_outcome);
    f("plant_events_not_relayed", s.plant_events_not_relayed);
    f("safety_from_the_drive", s.safety_from_the_drive);
  }
};

// `faults.process[]`: one kill or stop as the launcher carried it out.
struct FaultProcessRow {
  using is_record = void;
  std::string spec, kind, process, signal;
  double at_s = 0.0;
  bool done = false;
  int64_t pid = -1;
  std::string outcome;
  std::optional<double> done_at_s;
  std::optional<int64_t> about_sample;
  std::optional<double> duration_s;
  std::optional<bool> resumed;
  std::optional<double> resumed_at_s;
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("spec", s.spec);
    f("kind", s.kind);
    f("process", s.process);
    f("signal", s.signal);
    f("at_s", s.at_s);
    f("done", s.done);
    f("pid", s.pid);
    f("outcome", s.outcome);
    f("done_at_s", s.done_at_s);
    f("about_sample", s.about_sample);
    f("duration_s", s.duration_s);
    f("resumed", s.resumed);
    f("resumed_at_s", s.resumed_at_s);
  }
};

// `faults.observed.monitor`: the monitor's side of a fault run, from this summary.
struct FaultsObservedByMonitor {
  using is_record = void;
  MessagesSection messages;
  Nullable<int64_t> monitor_lost_samples, skipped_samples;
  std::map<std::string, int64_t> gap_samples;
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("messages", s.messages);
    f("monitor_lost_samples", s.monitor_lost_samples);
    f("skipped_samples", s.skipped_samples);
    f("gap_samples", s.gap_samples);
  }
};

// `faults`: a --fault launch (launch/launch_faults.hpp).
struct FaultsSection {
  using is_record = void;
  std::vector<std::string> specs;
  std::vector<FaultProcessRow> process;
  std::vector<nlohmann::json> injected;  // each injector's own "fault_counts" event
  // By process: each process's latest "counts" event (the nodes' counts by cause), and `monitor`, a
  // FaultsObservedByMonitor.
  std::map<std::string, nlohmann::json> observed;
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("specs", s.specs);
    f("process", s.process);
    f("injected", s.injected);
    f("observed", s.observed);
  }
};

// The IEEJ scores of one variation (`cases[]`) and their mean and worst (`cases_mean`,
// `cases_worst`).
struct CaseScores {
  using is_record = void;
  std::optional<double> total_3sigma_pct_tp, nrpe_3sigma_pct_tp, rpe_pp_pct_tp, total_3sigma;
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("total_3sigma_pct_tp", s.total_3sigma_pct_tp);
    f("nrpe_3sigma_pct_tp", s.nrpe_3sigma_pct_tp);
    f("rpe_pp_pct_tp", s.rpe_pp_pct_tp);
    f("total_3sigma", s.total_3sigma);
  }
};

struct CaseRow {
  using is_record = void;
  int64_t case_number = 0;
  std::string label, benchmark_label;
  bool passed = false;
  int64_t law_errors = 0;
  CaseScores scores;  // flattened into the row
  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("case", s.case_number);
    f("label", s.label);
    f("benchmark_label", s.benchmark_label);
    f("passed", s.passed);
    f("law_errors", s.law_errors);
    CaseScores::fields(s.scores, f);
  }
};

// summary.json. Every key is optional at this level: the monitor's summary has the measurements,
// the launcher adds what it saw, and a launcher's own summary (no monitor summary came) has only
// the verdict and what the launcher knows. `passed` is not a member: it is passed(), written from
// the verdict's rule.
struct Summary {
  using is_record = void;
  std::optional<std::string> scenario, mode;
  std::optional<PlantSection> plant;
  std::optional<std::string> law, law_library;
  std::optional<double> sample_time_s;
  std::optional<int64_t> samples;
  std::optional<double> duration_s, time_scale;
  std::optional<std::string> digest;
  std::optional<std::vector<SeekRow>> seeks;
  std::optional<double> settle_band, settle_window_s;
  std::optional<PesSection> pes;
  std::optional<Nullable<WriteGateSection>> write_gate;
  std::optional<int64_t> control_misses, saturated_samples, law_errors;
  std::optional<bool> rt;
  std::optional<std::map<std::string, LoopTimingSection>> timing;
  std::optional<std::vector<CriterionRow>> criteria;
  // The run's completeness (monitor/trace_builder.hpp add_completeness; the sim: complete by
  // construction).
  std::optional<bool> completed;
  std::optional<bool> ended_early;  // the launcher's; the monitor writes false
  std::optional<int64_t> samples_expected, samples_seen;
  std::optional<bool> log_complete;
  std::optional<Nullable<int64_t>> skipped_samples;
  std::optional<int64_t> monitor_lost_samples;
  std::optional<std::vector<SampleRun>> skipped_runs;
  std::optional<PerChannel<std::vector<SampleRun>>> gaps;
  std::optional<PerChannel<int64_t>> gap_runs;
  std::optional<MessagesSection> messages;
  std::optional<nlohmann::json> events;  // [{process, kind, seq, text}] as the monitor lists them
  std::optional<nlohmann::json> safety;  // the plant's safety report (drive_safety.md), or null
  std::optional<Nullable<std::string>> safety_source;
  std::optional<Nullable<std::string>> log_write_error;
  std::optional<nlohmann::json>
      monitor_intake;  // transport/hot_channel_intake.hpp intake_report_json
  std::optional<LogSection> log;
  std::optional<ControllerMissesReplayed> controller_misses_replayed;
  // The launcher's (launch/run_record.hpp).
  std::optional<std::map<std::string, ProcessRecord>> processes;
  std::optional<Nullable<double>> plant_started_at_s;
  std::optional<std::map<std::string, CpuRecord>> cpu;
  std::optional<double> cpu_wall_s;
  std::optional<SplitSection> split;
  std::optional<Nullable<nlohmann::json>>
      shield;  // launch/cpu_shield.hpp ShieldReport::to_json + loop_threads
  std::optional<FaultsSection> faults;
  std::optional<RateSection> rate;
  // servo sim --cases.
  std::optional<std::string>
      cases_path;  // servo sim --cases: "fast" (experiments/ieej_cases.hpp) or "reference"
  std::optional<std::vector<CaseRow>> cases;
  std::optional<CaseScores> cases_mean, cases_worst;
  // The verdict: every reason the run fails, in the order found.
  std::vector<std::string> failures;

  // The one rule of the verdict: a run passes when nothing failed it and it reached its planned end
  // (`ended_early`, the launcher's, fails it even when no process left a failure behind).
  bool passed() const { return failures.empty() && !ended_early.value_or(false); }
  void fail(const std::string& why) { failures.push_back(why); }
  bool has_failure(const std::string& why) const;
  nlohmann::json as_json() const;  // what summary.json holds
  // A key's value as summary.json holds it (null when absent), and the whole text: for tests and
  // printing.
  nlohmann::json operator[](const std::string& key) const {
    return as_json().value(key, nlohmann::json());
  }
  std::string dump(int indent = -1) const { return as_json().dump(indent); }

  template <class S, class F>
  static void fields(S& s, F&& f) {
    f("scenario", s.scenario);
    f("mode", s.mode);
    f("plant", s.plant);
    f("law", s.law);
    f("law_library", s.law_library);
    f("sample_time_s", s.sample_time_s);
    f("samples", s.samples);
    f("duration_s", s.duration_s);
    f("time_scale", s.time_scale);
    f("digest", s.digest);
    f("seeks", s.seeks);
    f("settle_band", s.settle_band);
    f("settle_window_s", s.settle_window_s);
    f("pes", s.pes);
    f("write_gate", s.write_gate);
    f("control_misses", s.control_misses);
    f("saturated_samples", s.saturated_samples);
    f("law_errors", s.law_errors);
    f("rt", s.rt);
    f("timing", s.timing);
    f("criteria", s.criteria);
    f("completed", s.completed);
    f("ended_early", s.ended_early);
    f("samples_expected", s.samples_expected);
    f("samples_seen", s.samples_seen);
    f("log_complete", s.log_complete);
    f("skipped_samples", s.skipped_samples);
    f("monitor_lost_samples", s.monitor_lost_samples);
    f("skipped_runs", s.skipped_runs);
    f("gaps", s.gaps);
    f("gap_runs", s.gap_runs);
    f("messages", s.messages);
    f("events", s.events);
    f("safety", s.safety);
    f("safety_source", s.safety_source);
    f("log_write_error", s.log_write_error);
    f("monitor_intake", s.monitor_intake);
    f("log", s.log);
    f("controller_misses_replayed", s.controller_misses_replayed);
    f("processes", s.processes);
    f("plant_started_at_s", s.plant_started_at_s);
    f("cpu", s.cpu);
    f("cpu_wall_s", s.cpu_wall_s);
    f("split", s.split);
    f("shield", s.shield);
    f("faults", s.faults);
    f("rate", s.rate);
    f("cases_path", s.cases_path);
    f("cases", s.cases);
    f("cases_mean", s.cases_mean);
    f("cases_worst", s.cases_worst);
    f("failures", s.failures);
  }
};

// ---- JSON through the fields ----

namespace summary_detail {
template <class T>
struct is_optional : std::false_type {};
template <class T>
struct is_optional<std::optional<T>> : std::true_type {};
template <class T>
struct is_nullable : std::false_type {};
template <class T>
struct is_nullable<Nullable<T>> : std::true_type {};

template <class V>
void put(nlohmann::json& j, const char* key, const V& v) {
  if constexpr (is_nullable<V>::value) {
    if (v)
      put(j, key, *v);
    else
      j[key] = nullptr;
  } else if constexpr (is_optional<V>::value) {
    if (v) put(j, key, *v);
  } else {
    j[key] = v;
  }
}

[[noreturn]] void rethrow_under(const std::string& key);

// A JSON value read as record T, errors under `path`.
template <class T>
T read_as(const nlohmann::json& j, const std::string& path) {
  try {
    return j.get<T>();
  } catch (...) {
    rethrow_under(path);
  }
}

template <class V>
void take_value(const nlohmann::json& value, V& v) {
  if constexpr (is_nullable<V>::value) {
    if (value.is_null()) {
      v.reset();
    } else {
      typename V::value_type inner{};
      take_value(value, inner);
      v = std::move(inner);
    }
  } else if constexpr (is_optional<V>::value) {
    typename V::value_type inner{};
    take_value(value, inner);
    v = std::move(inner);
  } else if constexpr (std::is_same_v<V, double>) {
    if (!value.is_number())
      throw SummaryKeyError("", "expected a number, got " + std::string(value.type_name()));
    v = value.get<double>();
  } else if constexpr (std::is_integral_v<V> && !std::is_same_v<V, bool>) {
    if (!value.is_number_integer())
      throw SummaryKeyError("", "expected an integer, got " + value.dump());
    v = value.get<V>();
  } else if constexpr (std::is_same_v<V, bool>) {
    if (!value.is_boolean())
      throw SummaryKeyError("", "expected true or false, got " + value.dump());
    v = value.get<bool>();
  } else if constexpr (std::is_same_v<V, std::string>) {
    if (!value.is_string()) throw SummaryKeyError("", "expected a string, got " + value.dump());
    v = value.get<std::string>();
  } else {
    v = value.get<V>();
  }
}

template <class V>
void take(const nlohmann::json& j, const char* key, V& v) {
  if (!j.contains(key)) {
    if constexpr (is_optional<V>::value) {
      v.reset();
      return;
    } else {
      throw SummaryKeyError(key, "missing");
    }
  }
  try {
    take_value(j[key], v);
  } catch (...) {
    rethrow_under(key);
  }
}
}  // namespace summary_detail

template <Record T>
void to_json(nlohmann::json& j, const T& r) {
  j = nlohmann::json::object();
  T::fields(r, [&j](const char* key, const auto& v) { summary_detail::put(j, key, v); });
  if constexpr (std::is_same_v<T, Summary>) j["passed"] = r.passed();
}

// Strict: a key the record does not have, a missing key that is not optional, a value of another
// type throw SummaryKeyError naming the key's path. A summary's `passed` must agree with its
// failures.
template <Record T>
void from_json(const nlohmann::json& j, T& r) {
  if (!j.is_object())
    throw SummaryKeyError("", "expected an object, got " + std::string(j.type_name()));
  size_t known = 0;
  T::fields(r, [&](const char* key, auto& v) {
    known += j.contains(key) ? 1 : 0;
    summary_detail::take(j, key, v);
  });
  if constexpr (std::is_same_v<T, Summary>) {
    if (!j.contains("passed") || !j["passed"].is_boolean())
      throw SummaryKeyError("passed", "expected true or false");
    if (j["passed"].get<bool>() != r.passed())
      throw SummaryKeyError(
          "passed",
          std::string(j["passed"].get<bool>() ? "true" : "false") +
              " contradicts failures and ended_early (passed is no failures and not ended early)");
    ++known;
  }
  if (known == j.size()) return;
  std::vector<std::string> names;
  T::fields(r, [&](const char* key, auto&) { names.emplace_back(key); });
  if constexpr (std::is_same_v<T, Summary>) names.emplace_back("passed");
  for (const auto& [key, value] : j.items())
    if (std::find(names.begin(), names.end(), key) == names.end())
      throw SummaryKeyError(key, "not a summary.json key (monitor/summary_record.hpp lists them)");
}

// summary.json text (as written) to the record; throws SummaryKeyError (with `source`, e.g. the
// file, in its text) when it does not match.
Summary summary_from_json(const nlohmann::json& j, const std::string& source);
nlohmann::json summary_to_json(const Summary& s);

// Every key path the record can write, one per line: `path` (its JSON type) [, optional | or null].
// Nested keys are `a.b`, list rows `a[].b`, map entries `a.<name>.b`. docs/summary_json.md holds
// this list between kSummaryKeysBegin and kSummaryKeysEnd.
struct SummaryKey {
  std::string path, type;
  bool optional = false, nullable = false;
};
std::vector<SummaryKey> summary_keys();
std::string summary_key_table();
inline constexpr const char* kSummaryKeysBegin =
    "<!-- summary keys: generated from monitor/summary_record.hpp -->";
inline constexpr const char* kSummaryKeysEnd = "<!-- end of summary keys -->";

}  // namespace hddservo::monitor
