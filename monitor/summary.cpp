#include "monitor/summary.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include "common/format.hpp"

#include "common/write_gate.hpp"
#include "monitor/pes_metrics.hpp"
#include "monitor/seek_metrics.hpp"

namespace hddservo::monitor {
namespace {

// The histogram itself rides along, sparse ([bin index, count] for the non-empty bins only: a
// loop's latencies fill tens of the 1000 bins), so a report can draw it without the log.
LatencySection latency_section(const LatencyHistogram& h) {
  LatencySection l{.count = h.count(),
                   .p50 = h.quantile_ns(0.50),
                   .p99 = h.quantile_ns(0.99),
                   .p999 = h.quantile_ns(0.999),
                   .max = h.max_ns(),
                   .max_seq = h.max_seq(),
                   .overflow = h.overflow(),
                   .bin_ns = h.bin_ns(),
                   .bins = {}};
  for (int i = 0; i < LatencyHistogram::kBins; ++i)
    if (const int64_t c = h.bins()[static_cast<size_t>(i)]; c > 0) l.bins.push_back({i, c});
  return l;
}

}  // namespace

std::vector<SeekRecord> seeks_from_trace(const Trace& t, double initial_position) {
  std::vector<SeekRecord> seeks;
  int64_t current = 0;
  double from = initial_position;
  for (size_t k = 0; k < t.size(); ++k) {
    if (t.seek_id[k] != current && t.seek_id[k] != 0) {
      current = t.seek_id[k];
      seeks.push_back({current, static_cast<int64_t>(k), from, t.target[k]});
      from = t.target[k];
    }
  }
  return seeks;
}

std::vector<PesWindow> track_following_windows(const Trace& t, const std::vector<SeekRecord>& seeks,
                                               double band, int64_t settle_window) {
  std::vector<PesWindow> windows;
  const auto n = static_cast<int64_t>(t.size());
  if (seeks.empty()) {
    if (n > 0) windows.push_back({0, n});
    return windows;
  }
  for (size_t i = 0; i < seeks.size(); ++i) {
    const int64_t begin = seeks[i].start_seq;
    const int64_t end = i + 1 < seeks.size() ? seeks[i + 1].start_seq : n;
    if (begin >= end) continue;
    const SeekMetrics m =
        seek_metrics(t.true_position, {}, begin, std::min(end, begin + settle_window),
                     seeks[i].from, seeks[i].target, band, 1.0);
    if (!m.settled) continue;
    const int64_t settled_at = begin + static_cast<int64_t>(std::llround(m.settling_time_s));
    if (settled_at < end) windows.push_back({settled_at, end});
  }
  return windows;
}

std::vector<double> following_pes(const Trace& t, const std::vector<SeekRecord>& seeks,
                                  const RunInfo& info) {
  const int64_t settle_window =
      static_cast<int64_t>(std::llround(info.settle_window_s / t.sample_time_s));
  std::vector<double> pes;
  for (const PesWindow& w : track_following_windows(t, seeks, info.settle_band, settle_window))
    for (int64_t k = w.begin; k < w.end; ++k)
      pes.push_back(t.measured[static_cast<size_t>(k)] - t.target[static_cast<size_t>(k)]);
  return pes;
}

Nullable<WriteGateSection> write_gate_summary(const Trace& t, const std::vector<SeekRecord>& seeks,
                                              const RunInfo& info) {
  if (!(info.write_fault_threshold > 0.0)) return std::nullopt;
  // Reported from the trace here; a drive gates on the same rule at the sample the PES is
  // demodulated (controller side: it holds e_k first). The rule depends only on the PES sequence,
  // so this count is the one the drive's gate would make on the same samples.
  WriteGate gate(info.write_fault_threshold, info.write_reenable_samples);
  const int64_t settle_window =
      static_cast<int64_t>(std::llround(info.settle_window_s / t.sample_time_s));
  for (const PesWindow& w : track_following_windows(t, seeks, info.settle_band, settle_window)) {
    gate.restart();
    for (int64_t k = w.begin; k < w.end; ++k)
      gate.on_sample(t.measured[static_cast<size_t>(k)] - t.target[static_cast<size_t>(k)]);
  }
  const WriteGateCounts& c = gate.counts();
  return WriteGateSection{.threshold = info.write_fault_threshold,
                          .reenable_samples = info.write_reenable_samples,
                          .samples = c.samples,
                          .inhibited = c.inhibited,
                          .inhibit_ratio = c.inhibit_ratio(),
                          .over_threshold = c.over_threshold,
                          .writes_over_threshold = c.writes_over_threshold};
}

std::string trace_digest(const Trace& t) {
  uint64_t h = 1469598103934665603ULL;
  auto mix = [&h](const void* p, size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ULL;
  };
  mix(t.measured.data(), t.measured.size() * sizeof(double));
  mix(t.u.data(), t.u.size() * sizeof(double));
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

Summary summarize(const Trace& t, const std::vector<SeekRecord>& seeks,
                  const std::vector<LoopTimingStats>& timing, const RunInfo& info) {
  Summary j;
  const auto n = static_cast<int64_t>(t.size());
  j.scenario = info.scenario;
  j.mode = info.mode;
  PlantSection& plant = j.plant.emplace();
  plant.name = info.plant;
  plant.output_unit = info.output_unit;
  plant.input_unit = info.input_unit;
  j.law = info.law;
  if (!info.law_library.empty()) j.law_library = info.law_library;
  j.sample_time_s = t.sample_time_s;
  j.samples = n;
  j.duration_s = static_cast<double>(n) * t.sample_time_s;
  j.time_scale = info.time_scale;
  j.digest = trace_digest(t);

  std::vector<std::string>& failures = j.failures;
  std::vector<SeekRow> seek_rows;
  for (size_t i = 0; i < seeks.size(); ++i) {
    const SeekRecord& s = seeks[i];
    const int64_t window =
        static_cast<int64_t>(std::llround(info.settle_window_s / t.sample_time_s));
    const int64_t end =
        std::min(i + 1 < seeks.size() ? seeks[i + 1].start_seq : n, s.start_seq + window);
    if (s.start_seq >= end) continue;
    const SeekMetrics m = seek_metrics(t.true_position, t.applied_u, s.start_seq, end, s.from,
                                       s.target, info.settle_band, t.sample_time_s);
    seek_rows.push_back(
        {.id = s.id,
         .start_seq = s.start_seq,
         .from = s.from,
         .target = s.target,
         .length = std::abs(s.target - s.from),
         .settled = m.settled,
         .settling_time_s = m.settled ? Nullable<double>(m.settling_time_s) : Nullable<double>(),
         .overshoot = m.overshoot,
         .peak_abs_u = m.peak_abs_u});
    if (info.criteria.settle_time_max_s) {
      if (!m.settled)
        failures.push_back("seek " + std::to_string(s.id) + " to " + format_number(s.target) +
                           " never settled within " + format_exact(info.settle_band) + " " +
                           info.output_unit);
      else if (m.settling_time_s > *info.criteria.settle_time_max_s)
        failures.push_back("seek " + std::to_string(s.id) + " settled in " +
                           format_number(m.settling_time_s * 1e3) + " ms, more than the " +
                           format_exact(*info.criteria.settle_time_max_s * 1e3) + " ms allowed");
    }
  }
  j.settle_band = info.settle_band;
  j.settle_window_s = info.settle_window_s;
  j.seeks = seek_rows;

  // Track-following PES: measured position minus the target, inside the windows.
  const std::vector<double> pes = following_pes(t, seeks, info);
  const int64_t settle_window =
      static_cast<int64_t>(std::llround(info.settle_window_s / t.sample_time_s));
  const std::vector<PesWindow> windows =
      track_following_windows(t, seeks, info.settle_band, settle_window);
  double mean = 0.0, sq = 0.0;
  for (double e : pes) mean += e;
  if (!pes.empty()) mean /= static_cast<double>(pes.size());
  for (double e : pes) sq += (e - mean) * (e - mean);
  const double sigma = pes.size() > 1 ? std::sqrt(sq / static_cast<double>(pes.size() - 1)) : 0.0;
  double rms = 0.0;
  for (double e : pes) rms += e * e;
  rms = pes.empty() ? 0.0 : std::sqrt(rms / static_cast<double>(pes.size()));
  PesSection& pes_section = j.pes.emplace();
  pes_section.samples = static_cast<int64_t>(pes.size());
  pes_section.mean = mean;
  pes_section.rms = rms;
  pes_section.total_3sigma = 3.0 * sigma;
  j.write_gate = write_gate_summary(t, seeks, info);
  // The IEEJ benchmark's metrics (monitor/pes_metrics.hpp) on the longest following window, cut to
  // whole servo sectors from a sector-0 boundary, when the plant is a rotating disk.
  const int S = info.sectors_per_revolution;
  if (S > 0 && !windows.empty()) {
    const PesWindow* longest = &windows[0];
    for (const PesWindow& w : windows)
      if (w.end - w.begin > longest->end - longest->begin) longest = &w;
    const int64_t begin = (longest->begin + S - 1) / S * S;
    const double drop_s = 0.01;
    const auto drop = static_cast<int64_t>(std::llround(drop_s / t.sample_time_s));
    if (longest->end - begin >= 2 * S + drop) {
      std::vector<double> e;
      for (int64_t k = begin; k < longest->end; ++k)
        e.push_back(t.measured[static_cast<size_t>(k)] - t.target[static_cast<size_t>(k)]);
      const PesMetrics m = pes_metrics(e, t.sample_time_s, S, drop_s, info.track_pitch);
      pes_section.benchmark = PesBenchmark{.first_sample = begin,
                                           .end_sample = longest->end,
                                           .sectors_per_revolution = S,
                                           .drop_s = drop_s,
                                           .revolutions = m.revolutions,
                                           .total_3sigma = m.total_3sigma,
                                           .rpe_pp = m.rpe_pp,
                                           .nrpe_3sigma = m.nrpe_3sigma};
      pes_section.total_3sigma_pct_tp = m.total_3sigma_pct_tp;
      pes_section.rpe_pp_pct_tp = m.rpe_pp_pct_tp;
      pes_section.nrpe_3sigma_pct_tp = m.nrpe_3sigma_pct_tp;
    }
  }
  if (info.criteria.pes_3sigma_max) {
    if (pes.empty())
      failures.push_back("no track-following samples to judge the PES bound on");
    else if (3.0 * sigma > *info.criteria.pes_3sigma_max)
      failures.push_back("PES 3-sigma " + format_number(3.0 * sigma) + " " + info.output_unit +
                         " exceeds the bound " + format_exact(*info.criteria.pes_3sigma_max));
  }

  int64_t misses = 0, saturated = 0, bad_status = 0;
  for (size_t k = 0; k < t.size(); ++k) {
    misses += t.control_missed[k];
    saturated += t.saturated[k];
    bad_status += t.status[k] != 0 ? 1 : 0;
  }
  j.control_misses = misses;
  j.saturated_samples = saturated;
  j.law_errors = bad_status;

  bool all_rt = !timing.empty();
  std::map<std::string, LoopTimingSection>& tj = j.timing.emplace();
  for (const LoopTimingStats& s : timing) {
    // "rt" is about the loop: the bridge of a shared-memory launch is an observer, real-time or
    // not.
    if (s.process != "bridge") all_rt = all_rt && s.realtime;
    tj[s.process] = {.realtime = s.realtime,
                     .period_ns = s.period_ns,
                     .cycles = s.cycles,
                     .overruns = s.overruns,
                     .deadline_misses = s.deadline_misses,
                     .missing_inputs = s.missing_inputs,
                     .refused_inputs = s.refused_inputs,
                     .skipped_inputs = s.skipped_inputs,
                     .allocations = s.allocations,
                     .last_seq = s.last_seq,
                     .wake_latency_ns = latency_section(s.wake),
                     .exec_time_ns = latency_section(s.exec)};
    if (info.criteria.deadline_misses_max && s.deadline_misses > *info.criteria.deadline_misses_max)
      failures.push_back(s.process + ": " + std::to_string(s.deadline_misses) +
                         " deadline misses, more than " +
                         std::to_string(*info.criteria.deadline_misses_max));
    if (auto why = loop_allocations_failure(s.process, s.allocations, info.law))
      failures.push_back(*why);
  }
  j.rt = all_rt;

  // Each scenario criterion with its bound and the measured value it was judged on (the report's
  // verdict table). settle_time: the slowest seek (null when one never settled); deadline_misses:
  // the worst process.
  std::vector<CriterionRow>& criteria = j.criteria.emplace();
  if (info.criteria.settle_time_max_s) {
    bool all_settled = true;
    double worst = 0.0;
    for (const SeekRow& row : seek_rows)
      if (!row.settled)
        all_settled = false;
      else if (all_settled)
        worst = std::max(worst, row.settling_time_s.value_or(0.0));
    const bool ok = all_settled && worst <= *info.criteria.settle_time_max_s;
    criteria.push_back({.name = "settle_time_max_s",
                        .bound = *info.criteria.settle_time_max_s,
                        .measured = all_settled ? Nullable<Number>(worst) : Nullable<Number>(),
                        .passed = ok});
  }
  if (info.criteria.pes_3sigma_max)
    criteria.push_back({.name = "pes_3sigma_max",
                        .bound = *info.criteria.pes_3sigma_max,
                        .measured = pes.empty() || !std::isfinite(sigma)
                                        ? Nullable<Number>()
                                        : Nullable<Number>(3.0 * sigma),
                        .passed = !pes.empty() && 3.0 * sigma <= *info.criteria.pes_3sigma_max});
  if (info.criteria.deadline_misses_max) {
    int64_t worst = 0;
    for (const LoopTimingStats& s : timing) worst = std::max(worst, s.deadline_misses);
    criteria.push_back({.name = "deadline_misses_max",
                        .bound = *info.criteria.deadline_misses_max,
                        .measured = Number(worst),
                        .passed = worst <= *info.criteria.deadline_misses_max});
  }
  {
    // The plant's skipped samples: its timing report's overruns (indices its clock never ticked); a
    // run with no plant report is a stepped model's, which skips nothing.
    int64_t skipped = 0;
    for (const LoopTimingStats& s : timing)
      if (s.process == "plant") skipped = s.overruns;
    const double fraction = n > 0 ? static_cast<double>(skipped) / static_cast<double>(n) : 0.0;
    const bool ok = fraction <= info.criteria.skipped_samples_fraction_max;
    if (!ok)
      failures.push_back("skipped_samples_fraction_max: the plant skipped " +
                         std::to_string(skipped) + " of " + std::to_string(n) + " samples (" +
                         format_number(100.0 * fraction) + " %), more than " +
                         format_exact(100.0 * info.criteria.skipped_samples_fraction_max) + " %");
    criteria.push_back({.name = "skipped_samples_fraction_max",
                        .bound = info.criteria.skipped_samples_fraction_max,
                        .measured = Number(fraction),
                        .passed = ok});
  }
  {
    int64_t allocations = 0;
    for (const LoopTimingStats& s : timing) allocations += s.allocations;
    criteria.push_back({.name = "rt_loop_allocations",
                        .bound = 0,
                        .measured = Number(allocations),
                        .passed = allocations == 0});
  }
  // A criterion that cannot be evaluated fails the run, by name: its measured value null (nothing
  // to judge, or a seek that never settled) or not finite. A NaN PES makes 3 sigma NaN, and NaN >
  // bound is false: judged by the bound alone, the run would pass with `failures` empty. Any
  // criterion judged false fails the run too, whatever the checks above said.
  for (CriterionRow& c : criteria) {
    if (!c.measured || !std::isfinite(c.measured->as_double())) {
      const bool null = !c.measured;
      c.passed = false;
      c.measured.reset();
      failures.push_back("criterion " + c.name + " cannot be evaluated: its measured value is " +
                         (null ? "null" : "not finite") + ", so the run does not pass");
    } else if (!c.passed && failures.empty()) {
      failures.push_back("criterion " + c.name + " failed: measured " + c.measured->value.dump() +
                         ", bound " + c.bound.value.dump());
    }
  }
  return j;
}

nlohmann::json run_info_to_json(const RunInfo& r, double sample_time_s, int64_t expected_samples) {
  nlohmann::json c = nlohmann::json::object();
  if (r.criteria.settle_time_max_s) c["settle_time_max_s"] = *r.criteria.settle_time_max_s;
  if (r.criteria.pes_3sigma_max) c["pes_3sigma_max"] = *r.criteria.pes_3sigma_max;
  if (r.criteria.deadline_misses_max) c["deadline_misses_max"] = *r.criteria.deadline_misses_max;
  c["skipped_samples_fraction_max"] = r.criteria.skipped_samples_fraction_max;
  nlohmann::json j = {{"scenario", r.scenario},
                      {"mode", r.mode},
                      {"plant", r.plant},
                      {"law", r.law},
                      {"output_unit", r.output_unit},
                      {"input_unit", r.input_unit},
                      {"settle_band", r.settle_band},
                      {"settle_window_s", r.settle_window_s},
                      {"initial_position", r.initial_position},
                      {"time_scale", r.time_scale},
                      {"criteria", c},
                      {"sectors_per_revolution", r.sectors_per_revolution},
                      {"track_pitch", r.track_pitch},
                      {"write_fault_threshold", r.write_fault_threshold},
                      {"write_reenable_samples", r.write_reenable_samples},
                      {"sample_time_s", sample_time_s},
                      {"expected_samples", expected_samples}};
  if (!r.law_library.empty()) j["law_library"] = r.law_library;
  return j;
}

RunInfo run_info_from_json(const nlohmann::json& j) {
  RunInfo r;
  r.scenario = j.at("scenario");
  r.mode = j.at("mode");
  r.plant = j.at("plant");
  r.law = j.at("law");
  r.law_library = j.value("law_library", std::string());
  r.output_unit = j.at("output_unit");
  r.input_unit = j.at("input_unit");
  r.settle_band = j.at("settle_band");
  r.settle_window_s = j.value("settle_window_s", 0.02);
  r.initial_position = j.at("initial_position");
  r.time_scale = j.at("time_scale");
  r.sectors_per_revolution = j.value("sectors_per_revolution", 0);
  r.track_pitch = j.value("track_pitch", 1.0);
  r.write_fault_threshold = j.value("write_fault_threshold", 0.0);
  r.write_reenable_samples = j.value("write_reenable_samples", int64_t{5});
  const auto& c = j.at("criteria");
  if (c.contains("settle_time_max_s"))
    r.criteria.settle_time_max_s = c["settle_time_max_s"].get<double>();
  if (c.contains("pes_3sigma_max")) r.criteria.pes_3sigma_max = c["pes_3sigma_max"].get<double>();
  if (c.contains("deadline_misses_max"))
    r.criteria.deadline_misses_max = c["deadline_misses_max"].get<int64_t>();
  r.criteria.skipped_samples_fraction_max =
      c.value("skipped_samples_fraction_max", Criteria::kSkippedSamplesFractionMax);
  return r;
}

void add_rate(Summary& summary) {
  RateSection rate;
  const std::optional<PlantSection>& plant = summary.plant;
  // Nominal: one sample per wall period T' = T * time_scale [Hz]. Effective: what the loop
  // achieved, the plant's published samples over its loop's wall time [Hz]; every emulator stall
  // lowers it (the world waited), a controller miss does not (the world ran on).
  if (summary.sample_time_s && summary.time_scale && *summary.sample_time_s > 0 &&
      *summary.time_scale > 0)
    rate.nominal_hz = 1.0 / (*summary.sample_time_s * *summary.time_scale);
  if (plant && plant->loop_samples && plant->loop_wall_s) {
    rate.loop_samples = *plant->loop_samples;
    rate.loop_wall_s = *plant->loop_wall_s;
    if (plant->loop_wall_s->as_double() > 0)
      rate.effective_hz = plant->loop_samples->as_double() / plant->loop_wall_s->as_double();
  }
  if (rate.nominal_hz && rate.effective_hz)
    rate.effective_over_nominal = *rate.effective_hz / *rate.nominal_hz;
  if (summary.control_misses) rate.control_misses = Number(*summary.control_misses);
  if (plant && plant->emulator_stalls) rate.emulator_stalls = *plant->emulator_stalls;
  if (plant && plant->emulator_stall_wall_s)
    rate.emulator_stall_wall_s = *plant->emulator_stall_wall_s;
  summary.rate = rate;
}

void add_safety(Summary& summary, const nlohmann::json& safety) {
  summary.safety = safety;
  // The plant's report also carries its emulator's stalls (plant/sample_clock.hpp
  // stall_report_json): timing of the emulator, not safety, so they are filed under `plant`.
  if (safety.is_object() && safety.contains("emulator") && safety["emulator"].is_object()) {
    PlantSection& plant = summary.plant ? *summary.plant : summary.plant.emplace();
    nlohmann::json merged = plant;
    for (const auto& [key, value] : safety["emulator"].items()) merged[key] = value;
    plant = summary_detail::read_as<PlantSection>(merged, "plant");
    summary.safety->erase("emulator");
  }
  if (!safety.is_object()) return summary.fail(kNoSafetyReport);
  if (safety.value("retracts", int64_t{0}) > 0) {
    const auto seq = [&](const char* key) {
      return safety[key].is_null() ? std::string("none")
                                   : std::to_string(safety[key].get<int64_t>());
    };
    summary.fail("plant: emergency retract (" + safety.value("cause", std::string("?")) +
                 ") latched at sample " + seq("latched_seq") + ", no valid control since sample " +
                 seq("last_good_seq") +
                 (safety.value("parked", false) ? ", parked at sample " + seq("parked_seq")
                                                : std::string(", not parked")));
  }
  if (safety.value("crash_stop_hits", int64_t{0}) > 0)
    summary.fail("plant: the head struck a crash stop " +
                 std::to_string(safety["crash_stop_hits"].get<int64_t>()) + " times");
}

void take_safety_report(Summary& summary, const nlohmann::json& safety) {
  std::erase(summary.failures, std::string(kNoSafetyReport));
  add_safety(summary, safety);
}

std::optional<std::string> loop_allocations_failure(const std::string& process, int64_t allocations,
                                                    const std::string& law) {
  if (allocations <= 0) return std::nullopt;
  // A law from a plugin runs in the controller's loop: name it, since its allocations are its own.
  const bool plugin_law = process == "controller" && law.rfind("plugin:", 0) == 0;
  return process + ": " + std::to_string(allocations) + " heap allocations in the real-time loop" +
         (plugin_law ? " (law " + law + ")" : "");
}

void judge_loop_allocations(Summary& summary, const std::string& process, int64_t allocations) {
  if (auto why = loop_allocations_failure(process, allocations)) summary.fail(*why);
}

void write_summary(const std::string& path, const Summary& summary) { write_json(path, summary); }

Summary read_summary(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read (" + std::strerror(errno) + ")");
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded()) throw std::runtime_error(path + ": not JSON (expected a summary.json)");
  return summary_from_json(j, path);
}

void write_json(const std::string& path, const nlohmann::json& j) {
  // Atomic: the whole text goes to a temporary file in the same folder (so rename(2) cannot cross a
  // file system), is fsync'ed, then renamed over `path`. A reader sees the old file or the new one,
  // never a truncated one, and a full disk leaves the old file (or none) and an error naming the
  // file and errno.
  const std::string text = j.dump(2) + "\n";
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  auto fail = [&](const std::string& what, int err) {
    ::unlink(tmp.c_str());
    throw std::runtime_error(path + ": cannot write (" + what + ": " + std::strerror(err) + ")");
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail("open " + tmp, errno);
  for (size_t done = 0; done < text.size();) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : EIO;
      ::close(fd);
      fail("write " + tmp, err);
    }
    done += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    fail("fsync " + tmp, err);
  }
  if (::close(fd) != 0) fail("close " + tmp, errno);
  if (::rename(tmp.c_str(), path.c_str()) != 0) fail("rename " + tmp, errno);
}

}  // namespace hddservo::monitor
