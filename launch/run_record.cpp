#include "launch/run_record.hpp"

#include <algorithm>
#include <cstdio>

#include "monitor/summary.hpp"

namespace hddservo::launch {

monitor::Summary summary_or_launchers_own(const nlohmann::json& monitors,
                                          const std::vector<hddservo::event_t>& events,
                                          int64_t samples_expected) {
  std::string unreadable;
  if (monitors.is_object()) {
    try {
      return monitor::summary_from_json(monitors, "the monitor's summary");
    } catch (const monitor::SummaryKeyError& e) {
      unreadable = e.what();
    }
  }
  monitor::Summary s;
  s.completed = false;
  s.ended_early = true;
  s.samples_expected = samples_expected;
  s.fail("no summary from the monitor: it ended before writing one (the launcher wrote this one)");
  if (!unreadable.empty()) s.fail(unreadable);
  // A monitor that could not write its summary sent its core (processes/monitor_main.cpp).
  for (const auto& e : events)
    if (e.process == "monitor" && e.kind == "summary_unwritten") {
      const nlohmann::json core = nlohmann::json::parse(e.text, nullptr, false);
      if (!core.is_object()) continue;
      nlohmann::json merged = s;
      merged.update(core);
      merged["passed"] = false;  // ended early, whatever the core says
      try {
        s = monitor::summary_from_json(merged, "the monitor's summary_unwritten event");
      } catch (const monitor::SummaryKeyError& err) {
        s.fail(err.what());
      }
      s.fail(
          "summary.json: the monitor could not write it; this summary holds its core (the "
          "launcher's copy)");
    }
  return s;
}

void add_processes_section(monitor::Summary& summary, const RunFacts& facts, bool cut_short) {
  auto at_s = [&](int64_t ns) { return static_cast<double>(ns - facts.launch_started_ns) * 1e-9; };
  std::map<std::string, monitor::ProcessRecord> section;
  bool early = cut_short;
  for (const auto& [name, c] : facts.processes) {
    monitor::ProcessRecord p{.pid = c.pid,
                             .outcome = describe_exit(c),
                             .exit_code = {},
                             .signal = {},
                             .ended_at_s = c.exited ? monitor::Nullable<double>(at_s(c.ended_ns))
                                                    : monitor::Nullable<double>(),
                             .stopped_by_launcher = c.stop_sent,
                             .ended_early = false};
    if (c.exit_code()) p.exit_code = *c.exit_code();
    if (c.signal()) p.signal = signal_name(*c.signal());
    const bool ended_early =
        name == "plant" ? !(c.exited && !c.stop_sent && c.exited_zero())
                        : c.exited && !c.stop_sent &&
                              (facts.plant_done_ns < 0 || c.ended_ns < facts.plant_done_ns);
    p.ended_early =
        ended_early && name != "stress" && name != "rogue";  // load and fault tools end when done
    early = early || p.ended_early;
    section[name] = p;
  }
  summary.processes = section;
  summary.plant_started_at_s = facts.plant_started_ns < 0
                                   ? monitor::Nullable<double>()
                                   : monitor::Nullable<double>(at_s(facts.plant_started_ns));
  summary.ended_early = early;  // fails the run by Summary::passed()
  for (const char* n : {"plant", "controller", "refgen", "monitor", "bridge", "relay"}) {
    const auto it = facts.processes.find(n);
    if (it == facts.processes.end()) continue;
    const Child& c = it->second;
    if (c.exited_zero()) continue;
    std::string why = std::string(n) + ": " + describe_exit(c);
    if (c.signal()) why += " (" + signal_name(*c.signal()) + ")";
    if (c.exited) {
      char when[32];
      std::snprintf(when, sizeof when, " at %.2f s", at_s(c.ended_ns));
      why += when;
    }
    if (!summary.has_failure(why)) summary.fail(why);
  }
  // What the monitor could not write (run.lcmlog, summary.json, trace.csv): its "write_failed"
  // events.
  for (const auto& e : facts.events)
    if (e.process == "monitor" && e.kind == "write_failed" && !summary.has_failure(e.text))
      summary.fail(e.text);
}

void add_safety_from_the_plant(monitor::Summary& summary,
                               const std::vector<hddservo::event_t>& events) {
  if (summary.safety && summary.safety->is_object()) {
    summary.safety_source = "monitor";
    return;
  }
  // No report in the summary: `safety` null until the plant's own is found.
  if (!summary.safety) summary.safety = nlohmann::json();
  summary.safety_source = monitor::Nullable<std::string>();
  for (const auto& e : events) {
    if (e.process != "plant" || e.kind != "safety") continue;
    const nlohmann::json safety = nlohmann::json::parse(e.text, nullptr, false);
    if (!safety.is_object()) continue;
    monitor::take_safety_report(summary, safety);
    summary.safety_source = "launcher";
    return;
  }
}

void add_cpu_section(monitor::Summary& summary, const RunFacts& facts) {
  const int64_t end_ns = facts.plant_done_ns >= 0 ? facts.plant_done_ns : facts.now_ns;
  const double run_wall_s = facts.plant_started_ns < 0
                                ? 0.0
                                : static_cast<double>(end_ns - facts.plant_started_ns) * 1e-9;
  auto recorded = [](const std::map<std::string, std::string>& m, const std::string& name) {
    const auto it = m.find(name);
    return it == m.end() ? std::string() : it->second;
  };
  std::map<std::string, monitor::CpuRecord> cpu;
  for (const auto& [name, c] : facts.processes)
    if (c.exited && name != "stress")
      cpu[name] = {.cpu_s = c.cpu_s,
                   .share = run_wall_s > 0 ? c.cpu_s / run_wall_s : 0.0,
                   .cpus_allowed = recorded(facts.cpus_allowed, name),
                   .scheduling = recorded(facts.scheduling, name),
                   .in_run_cpu_s = std::nullopt,
                   .in_run_wall_s = std::nullopt,
                   .in_run_share = std::nullopt};
  // An observer's own measure of the loop's window (its "cpu_in_run" event: {"cpu_s", "wall_s"}).
  for (const auto& e : facts.events) {
    if (e.kind != "cpu_in_run") continue;
    const auto it = cpu.find(e.process);
    const nlohmann::json window = nlohmann::json::parse(e.text, nullptr, false);
    if (it == cpu.end() || !window.is_object() ||
        !window.value("cpu_s", nlohmann::json()).is_number() ||
        !window.value("wall_s", nlohmann::json()).is_number())
      continue;
    const double cpu_s = window["cpu_s"].get<double>(), wall_s = window["wall_s"].get<double>();
    it->second.in_run_cpu_s = cpu_s;
    it->second.in_run_wall_s = wall_s;
    if (wall_s > 0) it->second.in_run_share = cpu_s / wall_s;
  }
  summary.cpu = cpu;
  summary.cpu_wall_s = run_wall_s;
}

void add_split_section(monitor::Summary& summary, const RunFacts& facts) {
  if (!facts.split) return;
  monitor::SplitSection section{.namespaces = facts.namespaces,
                                .plant_interfaces = facts.plant_interfaces,
                                .host_namespace = facts.host_namespace,
                                .relay = nullptr,
                                .relay_outcome = {},
                                .plant_events_not_relayed = {},
                                .safety_from_the_drive = false};
  for (const auto& e : facts.events)
    if (e.process == "relay" && e.kind == "counts")
      section.relay = nlohmann::json::parse(e.text, nullptr, false);
  if (const auto relay = facts.processes.find("relay"); relay != facts.processes.end())
    section.relay_outcome = describe_exit(relay->second);
  if (section.relay.is_object())
    monitor::judge_loop_allocations(summary, "relay",
                                    section.relay.value("allocations", int64_t{0}));
  for (const auto& e : facts.events)
    if (e.process == "plant" && !facts.relayed_plant_events.count({e.t_mono_ns, e.kind}))
      section.plant_events_not_relayed.push_back(e.kind + " (sample " + std::to_string(e.seq) +
                                                 "): " + e.text.substr(0, 300));
  // With the relay gone before the plant's end, the monitor never got the plant's safety report;
  // the drive's bus had it (add_safety_from_the_plant), and it is the record of what the head did.
  section.safety_from_the_drive =
      summary.safety_source && *summary.safety_source && **summary.safety_source == "launcher";
  summary.split = section;
}

void add_shield_section(monitor::Summary& summary, const RunFacts& facts) {
  if (!facts.shield) {
    summary.shield = monitor::Nullable<nlohmann::json>();
    return;
  }
  nlohmann::json section = facts.shield->to_json();
  section["loop_threads"] = facts.loop_threads;
  summary.shield = monitor::Nullable<nlohmann::json>(section);
}

void add_faults_section(monitor::Summary& summary, FaultSchedule& schedule, const RunFacts& facts,
                        std::ostream& out) {
  for (const auto& [name, c] : facts.processes)
    if (c.exited) schedule.set_outcome(name, describe_exit(c));
  const monitor::FaultsSection& faults =
      summary.faults.emplace(schedule.section(facts.events, summary));
  for (const auto& f : schedule.failures()) summary.fail(f);
  for (const auto& f : faults.process) out << "fault " << nlohmann::json(f).dump() << "\n";
  for (const auto& f : faults.injected) out << "injected: " << f.dump() << "\n";
  for (const auto& [p, o] : faults.observed)
    out << "observed by the " << p << ": " << o.dump() << "\n";
}

void finish_summary(monitor::Summary& summary, const RunFacts& facts, FaultSchedule& schedule,
                    bool cut_short, std::ostream& out) {
  if (!schedule.faults().empty()) add_faults_section(summary, schedule, facts, out);
  add_processes_section(summary, facts, cut_short);
  add_safety_from_the_plant(summary, facts.events);
  monitor::add_rate(summary);
  add_cpu_section(summary, facts);
  add_split_section(summary, facts);
  add_shield_section(summary, facts);
}

int print_verdict(std::ostream& out, const monitor::Summary& record,
                  const std::string& scenario_name, const VerdictPaths& paths, bool written,
                  const std::vector<std::string>& write_errors,
                  const std::function<std::optional<std::string>()>& write_report) {
  nlohmann::json summary = record;  // as written (operator[] on a missing key inserts null: a copy)
  const auto number = [](const nlohmann::json& v) {
    return v.is_null() ? std::string("?") : v.dump();
  };
  out << "scenario " << scenario_name << ": " << number(summary["samples"])
      << " samples, rt=" << number(summary["rt"]) << ", PES 3-sigma "
      << number(summary["pes"]["total_3sigma"]) << " "
      << (summary["plant"].is_object() ? summary["plant"].value("output_unit", "") : "") << "\n";
  for (const auto& s : summary["seeks"])
    out << "  seek " << s["id"] << " " << s["from"] << " -> " << s["target"] << ": settling "
        << (s["settled"].get<bool>()
                ? std::to_string(s["settling_time_s"].get<double>() * 1e3) + " ms"
                : "never")
        << ", overshoot " << s["overshoot"] << "\n";
  for (const auto& [p, t] : summary["timing"].items())
    out << "  " << p << ": cycles " << t["cycles"] << ", deadline misses " << t["deadline_misses"]
        << ", overruns " << t["overruns"] << ", wake latency p50/p99/max "
        << t["wake_latency_ns"]["p50"].get<int64_t>() / 1000 << "/"
        << t["wake_latency_ns"]["p99"].get<int64_t>() / 1000 << "/"
        << t["wake_latency_ns"]["max"].get<int64_t>() / 1000 << " us, allocations "
        << t["allocations"] << "\n";
  if (const nlohmann::json& sf = summary["safety"]; sf.is_object())
    out << "  safety (the plant's report, via the "
        << (summary["safety_source"].is_string() ? summary["safety_source"].get<std::string>()
                                                 : "?")
        << "): retracts " << number(sf["retracts"])
        << (sf["cause"].is_string() ? " (" + sf["cause"].get<std::string>() + ")" : "")
        << ", head within [" << number(sf["min_position"]) << ", " << number(sf["max_position"])
        << "]"
        << (sf.value("parked", false) ? ", parked at sample " + number(sf["parked_seq"]) : "")
        << ", crash-stop hits " << number(sf["crash_stop_hits"]) << "\n";
  if (const nlohmann::json& wg = summary["write_gate"]; wg.is_object())
    out << "  write gate: inhibited " << number(wg["inhibited"]) << " of " << number(wg["samples"])
        << " samples, writes over threshold " << number(wg["writes_over_threshold"]) << "\n";
  out << "summary: " << paths.summary << (written ? "" : " (NOT WRITTEN)")
      << "\nlog:     " << paths.log << "\n";
  if (write_report && written)
    if (const auto page = write_report()) out << "report:  " << *page << "\n";
  std::vector<std::string> problems;
  for (const auto& f : summary["failures"]) problems.push_back(f.get<std::string>());
  problems.insert(problems.end(), write_errors.begin(), write_errors.end());
  if (!problems.empty()) {
    out << "FAILED:\n";
    for (const auto& p : problems) out << "  - " << p << "\n";
    return 1;
  }
  out << "passed\n";
  return 0;
}

}  // namespace hddservo::launch
