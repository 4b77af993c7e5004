#pragma once
// What the launcher adds to the monitor's summary.json (README, "summary.json"), from what it saw
// of the run: its children, the events it received, the times it took. Each section is one function
// of the summary and a RunFacts; the pass/fail rules they apply are the monitor's
// (monitor/summary.hpp).
#include <sys/types.h>

#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "hddservo/event_t.hpp"
#include "launch/cpu_shield.hpp"
#include "launch/launch_faults.hpp"
#include "launch/supervisor.hpp"
#include "monitor/summary_record.hpp"

namespace hddservo::launch {

struct RunFacts {
  std::map<std::string, Child> processes;  // every child of the launch, by name
  std::vector<hddservo::event_t> events;   // every event of the run, as the launcher received them
  int64_t launch_started_ns = 0;           // monotonic; the processes' times count from it
  int64_t plant_started_ns = -1,
          plant_done_ns = -1;  // the run's wall time: the plant's start to its end
  int64_t now_ns = 0;          // when the record is made (the end of a run cut short)
  int64_t samples_expected = 0;
  // Recorded while the plant ran: each process's Cpus_allowed_list and scheduling
  // (launch/supervisor.hpp).
  std::map<std::string, std::string> cpus_allowed, scheduling;
  // --split: each process's network namespace, the plant's interfaces, the launcher's own
  // namespace, and the plant events that came over the relay as (t_mono_ns, kind).
  bool split = false;
  std::map<std::string, std::string> namespaces;
  std::vector<std::string> plant_interfaces;
  std::string host_namespace;
  std::set<std::pair<int64_t, std::string>> relayed_plant_events;
  // The CPU shield (launch/launch_shield.hpp): its report once restored (nullopt: the launch asked
  // for none), and, recorded with the placement, how many of each process's threads were in the
  // loop's cpuset.
  std::optional<ShieldReport> shield;
  std::map<std::string, int> loop_threads;
};

// The run's summary as the monitor wrote it (`monitors`, the parsed file: a non-object when there
// was none), or, with none from the monitor (it was killed), a summary of the launcher's own that
// says so: a run always leaves a verdict. A monitor that could not write its summary sent its core
// in a "summary_unwritten" event, which this one then holds. The monitor's summary is read through
// the record (monitor/summary_record.hpp); one that does not match it is refused by name, in a
// summary of the launcher's own.
monitor::Summary summary_or_launchers_own(const nlohmann::json& monitors,
                                          const std::vector<hddservo::event_t>& events,
                                          int64_t samples_expected);

// `processes`: how each process ended and when (pid, outcome, exit_code, signal, ended_at_s,
// stopped_by_launcher, ended_early), `plant_started_at_s` and `ended_early`: true when the run did
// not reach its planned end: `cut_short` (the launcher stopped it), a plant that did not exit 0 by
// itself, or any process that ended before the plant without being told (stress and rogue end when
// they are done). A loop process that did not exit 0 is a failure naming it; so is each of the
// monitor's "write_failed".
void add_processes_section(monitor::Summary& summary, const RunFacts& facts, bool cut_short);

// `safety` from the plant's "safety" event as the launcher received it (a split launch's from the
// drive's bus) when the monitor's summary has none (the monitor died, could not write, or, split,
// the relay was gone); `safety_source` says whose it is: "monitor", "launcher" or null.
void add_safety_from_the_plant(monitor::Summary& summary,
                               const std::vector<hddservo::event_t>& events);

// `cpu`: each reaped process's CPU time over the run's wall time (share 0.5 is half a core), where
// it could run and how it was scheduled; `cpu_wall_s`. A run cut short has one too: what ran is
// part of its verdict.
void add_cpu_section(monitor::Summary& summary, const RunFacts& facts);

// `split` (a split launch only): namespaces, plant_interfaces, host_namespace, the relay's counts
// and outcome, plant_events_not_relayed (what the host, the monitor too, missed),
// safety_from_the_drive. The relay is a real-time loop: its allocations are judged by the monitor's
// rule.
void add_split_section(monitor::Summary& summary, const RunFacts& facts);

// `shield`: null when the launch asked for no CPU shield; else the shield's report
// (ShieldReport::to_json: cpu, applied, what moved and what could not, restored, problems) with
// loop_threads.
void add_shield_section(monitor::Summary& summary, const RunFacts& facts);

// `faults` (launch/launch_faults.hpp) with each targeted process's outcome, the failures of the
// process faults, and one line per fault record on `out`.
void add_faults_section(monitor::Summary& summary, FaultSchedule& schedule, const RunFacts& facts,
                        std::ostream& out);

// Every section above, in that order (faults only when there are faults), and `rate`
// (monitor/summary.hpp add_rate) once the plant's report is in.
void finish_summary(monitor::Summary& summary, const RunFacts& facts, FaultSchedule& schedule,
                    bool cut_short, std::ostream& out);

// The verdict on `out` from the summary in memory (so it is printed even when it could not be
// written): the run's numbers, where the summary and the log are, the report (write_report, when
// given and the summary was written: its path, or nullopt when it could not be made), then "passed"
// or "FAILED:" with every failure and write error. Returns the launcher's exit status: 0 only when
// nothing failed.
struct VerdictPaths {
  std::string summary, log;
};
int print_verdict(std::ostream& out, const monitor::Summary& summary,
                  const std::string& scenario_name, const VerdictPaths& paths, bool written,
                  const std::vector<std::string>& write_errors,
                  const std::function<std::optional<std::string>()>& write_report);

}  // namespace hddservo::launch
