// The launcher's edits of summary.json (launch/run_record.hpp) on sample summaries and run facts,
// each against the exact JSON it must give.
#include "launch/run_record.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <sstream>

#include "monitor/summary.hpp"

namespace hddservo::launch {
namespace {

using nlohmann::json;

constexpr int64_t kSecond = 1'000'000'000;

// A process's times in the record are seconds after the launch's start: (t - t0) x 1e-9.
double at_s(int64_t ns, int64_t t0_ns) { return static_cast<double>(ns - t0_ns) * 1e-9; }

Child child(const std::string& name, pid_t pid, int wait_status, int64_t ended_ns, bool stop_sent,
            double cpu_s = 0.0) {
  Child c;
  c.name = name;
  c.pid = pid;
  c.status = wait_status;
  c.exited = true;
  c.ended_ns = ended_ns;
  c.stop_sent = stop_sent;
  c.cpu_s = cpu_s;
  return c;
}

hddservo::event_t event(const std::string& process, const std::string& kind,
                        const std::string& text, int64_t seq = -1, int64_t t_mono_ns = 0) {
  hddservo::event_t e{};
  e.process = process;
  e.kind = kind;
  e.text = text;
  e.seq = seq;
  e.t_mono_ns = t_mono_ns;
  return e;
}

// A launch that started at t0 = 1 s: the plant ran from 1.5 s to 11.5 s and exited 0, the monitor
// exited 0 after it, the controller was stopped (SIGTERM) after the plant, the refgen was SIGKILLed
// at 6 s (by no one the launcher knows), stress-ng ended by itself at 3 s.
RunFacts sample_facts() {
  RunFacts f;
  f.launch_started_ns = 1 * kSecond;
  f.plant_started_ns = 1 * kSecond + kSecond / 2;
  f.plant_done_ns = 11 * kSecond + kSecond / 2;
  f.processes["plant"] = child("plant", 13, W_EXITCODE(0, 0), f.plant_done_ns, false, 9.5);
  f.processes["monitor"] =
      child("monitor", 12, W_EXITCODE(0, 0), 11 * kSecond + 7 * kSecond / 10, false, 2.0);
  f.processes["controller"] =
      child("controller", 11, SIGTERM, 11 * kSecond + 6 * kSecond / 10, true, 5.0);
  f.processes["refgen"] = child("refgen", 14, SIGKILL, 6 * kSecond, false, 0.25);
  f.processes["stress"] = child("stress", 15, W_EXITCODE(0, 0), 3 * kSecond, false, 7.0);
  return f;
}

TEST(RunRecord, ProcessesSectionNamesHowEachEndedAndWhichEndedEarly) {
  const RunFacts f = sample_facts();
  monitor::Summary summary;
  RunFacts with_write_failure = f;
  with_write_failure.events.push_back(
      event("monitor", "write_failed", "run.lcmlog: cannot write (No space left on device)"));
  add_processes_section(summary, with_write_failure, false);
  const int64_t t0 = f.launch_started_ns;
  const json expected = {{"passed", false},
                         {"failures",
                          {"controller: killed by signal Terminated (SIGTERM) at 10.60 s",
                           "refgen: killed by signal Killed (SIGKILL) at 5.00 s",
                           "run.lcmlog: cannot write (No space left on device)"}},
                         {"processes",
                          {{"controller",
                            {{"pid", 11},
                             {"outcome", "killed by signal Terminated"},
                             {"exit_code", nullptr},
                             {"signal", "SIGTERM"},
                             {"ended_at_s", at_s(11 * kSecond + 6 * kSecond / 10, t0)},
                             {"stopped_by_launcher", true},
                             {"ended_early", false}}},
                           {"monitor",
                            {{"pid", 12},
                             {"outcome", "exit status 0"},
                             {"exit_code", 0},
                             {"signal", nullptr},
                             {"ended_at_s", at_s(11 * kSecond + 7 * kSecond / 10, t0)},
                             {"stopped_by_launcher", false},
                             {"ended_early", false}}},
                           {"plant",
                            {{"pid", 13},
                             {"outcome", "exit status 0"},
                             {"exit_code", 0},
                             {"signal", nullptr},
                             {"ended_at_s", at_s(f.plant_done_ns, t0)},
                             {"stopped_by_launcher", false},
                             {"ended_early", false}}},
                           {"refgen",
                            {{"pid", 14},
                             {"outcome", "killed by signal Killed"},
                             {"exit_code", nullptr},
                             {"signal", "SIGKILL"},
                             {"ended_at_s", at_s(6 * kSecond, t0)},
                             {"stopped_by_launcher", false},
                             {"ended_early", true}}},
                           {"stress",
                            {{"pid", 15},
                             {"outcome", "exit status 0"},
                             {"exit_code", 0},
                             {"signal", nullptr},
                             {"ended_at_s", at_s(3 * kSecond, t0)},
                             {"stopped_by_launcher", false},
                             {"ended_early", false}}}}},
                         {"plant_started_at_s", at_s(f.plant_started_ns, t0)},
                         {"ended_early", true}};
  EXPECT_EQ(summary.as_json(), expected) << summary.dump(2);
}

TEST(RunRecord, ARunWhereEveryProcessEndedWellAndNothingWasCutShortStaysPassed) {
  RunFacts f;
  f.launch_started_ns = 0;
  f.plant_started_ns = kSecond;
  f.plant_done_ns = 2 * kSecond;
  f.processes["plant"] = child("plant", 3, W_EXITCODE(0, 0), 2 * kSecond, false);
  f.processes["controller"] = child("controller", 4, W_EXITCODE(0, 0), 3 * kSecond, true);
  monitor::Summary summary;
  add_processes_section(summary, f, false);
  EXPECT_EQ(summary["passed"], true);
  EXPECT_EQ(summary["ended_early"], false);
  EXPECT_EQ(summary["failures"], json::array());
  // The same run cut short by the launcher never passes.
  add_processes_section(summary, f, true);
  EXPECT_EQ(summary["passed"], false);
  EXPECT_EQ(summary["ended_early"], true);
  EXPECT_EQ(summary["failures"], json::array());
}

TEST(RunRecord, APlantStoppedByTheLauncherEndedEarlyEvenWithExitStatusZero) {
  RunFacts f;
  f.processes["plant"] = child("plant", 3, W_EXITCODE(0, 0), 2 * kSecond, true);
  monitor::Summary summary;
  add_processes_section(summary, f, false);
  EXPECT_EQ(summary["processes"]["plant"]["ended_early"], true);
  EXPECT_EQ(summary["passed"], false);
  EXPECT_EQ(summary["plant_started_at_s"], nullptr);
}

const char* kRetract =
    R"({"retracts":1,"cause":"watchdog","latched_seq":100,"last_good_seq":99,"parked":true,"parked_seq":150,"crash_stop_hits":0})";

TEST(RunRecord, TheDrivesSafetyReportReplacesTheMissingOneAndIsJudged) {
  monitor::Summary summary;
  summary.safety = nullptr;
  summary.failures = {monitor::kNoSafetyReport, "seek 1 never settled"};
  add_safety_from_the_plant(summary,
                            {event("plant", "stopped", "{}"), event("plant", "safety", kRetract)});
  const json expected = {{"passed", false},
                         {"safety", json::parse(kRetract)},
                         {"safety_source", "launcher"},
                         {"failures",
                          {"seek 1 never settled",
                           "plant: emergency retract (watchdog) latched at sample 100, no valid "
                           "control since sample 99, parked at sample 150"}}};
  EXPECT_EQ(summary.as_json(), expected) << summary.dump(2);
}

TEST(RunRecord, TheMonitorsSafetyReportStandsAndAReportThatIsNotJsonIsNone) {
  monitor::Summary monitors;
  monitors.safety = json::parse(kRetract);
  const json before = monitors;
  add_safety_from_the_plant(monitors,
                            {event("plant", "safety", R"({"retracts":0,"crash_stop_hits":0})")});
  json expected = before;
  expected["safety_source"] = "monitor";
  EXPECT_EQ(monitors.as_json(), expected);

  // A report that is not JSON is no report: the summary says it has none, from no one.
  monitor::Summary own;
  add_safety_from_the_plant(own, {event("plant", "safety", "not json")});
  EXPECT_EQ(own.as_json(), json({{"passed", true},
                                 {"safety", nullptr},
                                 {"safety_source", nullptr},
                                 {"failures", json::array()}}));
}

TEST(RunRecord, CpuSectionIsEachReapedProcessesTimeOverTheRunsWallTime) {
  RunFacts f = sample_facts();
  f.cpus_allowed = {{"plant", "1"}, {"controller", "0"}};
  f.scheduling = {{"plant", "SCHED_FIFO 80 x1"}};
  monitor::Summary summary;
  add_cpu_section(summary, f);
  // The plant ran 10 s of wall time; stress-ng is load, not part of the run.
  const json expected = {
      {"cpu",
       {{"controller", {{"cpu_s", 5.0}, {"share", 0.5}, {"cpus_allowed", "0"}, {"scheduling", ""}}},
        {"monitor", {{"cpu_s", 2.0}, {"share", 0.2}, {"cpus_allowed", ""}, {"scheduling", ""}}},
        {"plant",
         {{"cpu_s", 9.5},
          {"share", 0.95},
          {"cpus_allowed", "1"},
          {"scheduling", "SCHED_FIFO 80 x1"}}},
        {"refgen", {{"cpu_s", 0.25}, {"share", 0.025}, {"cpus_allowed", ""}, {"scheduling", ""}}}}},
      {"cpu_wall_s", 10.0},
      {"passed", true},
      {"failures", json::array()}};
  EXPECT_EQ(summary.as_json(), expected) << summary.dump(2);
}

// The monitor's own measure of the loop's window ("cpu_in_run": 1.5 s of CPU over 9.8 s) goes
// beside its whole-life share: in_run_share = 1.5 / 9.8 = 0.15306 cores. An event that is not JSON,
// or from a process that was not reaped, adds nothing.
TEST(RunRecord, CpuSectionHasAnObserversInRunShareFromItsCpuInRunEvent) {
  RunFacts f = sample_facts();
  f.events.push_back(event("monitor", "cpu_in_run", R"({"cpu_s": 1.5, "wall_s": 9.8})"));
  f.events.push_back(event("refgen", "cpu_in_run", "not json"));
  f.events.push_back(event("bridge", "cpu_in_run", R"({"cpu_s": 0.5, "wall_s": 9.8})"));
  monitor::Summary summary;
  add_cpu_section(summary, f);
  const json cpu = summary.as_json()["cpu"];
  EXPECT_NEAR(cpu["monitor"]["in_run_cpu_s"].get<double>(), 1.5, 1e-12);
  EXPECT_NEAR(cpu["monitor"]["in_run_wall_s"].get<double>(), 9.8, 1e-12);
  EXPECT_NEAR(cpu["monitor"]["in_run_share"].get<double>(), 1.5 / 9.8, 1e-12);
  EXPECT_NEAR(cpu["monitor"]["share"].get<double>(), 0.2, 1e-12) << "the whole-life share stays";
  EXPECT_FALSE(cpu["refgen"].contains("in_run_share"));
  EXPECT_FALSE(cpu.contains("bridge")) << "no reaped bridge in these facts";
}

TEST(RunRecord, SplitSectionJudgesTheRelaysAllocationsAndListsThePlantEventsThatNeverCrossed) {
  RunFacts f;
  f.split = true;
  f.processes["relay"] = child("relay", 20, SIGKILL, 5 * kSecond, false);
  f.namespaces = {{"plant", "net:[2]"}, {"relay", "net:[2]"}, {"monitor", "net:[1]"}};
  f.plant_interfaces = {"lo"};
  f.host_namespace = "net:[1]";
  f.events = {event("relay", "counts", R"({"allocations":0})"),
              event("relay", "counts", R"({"allocations":3,"forwarded":10})"),
              event("plant", "started", "clock", 0, 100),
              event("plant", "parked", "head on the ramp", 900, 300)};
  f.relayed_plant_events = {{100, "started"}};
  monitor::Summary summary;
  summary.safety_source = "launcher";
  add_split_section(summary, f);
  const json expected = {
      {"passed", false},
      {"failures", {"relay: 3 heap allocations in the real-time loop"}},
      {"safety_source", "launcher"},
      {"split",
       {{"namespaces", {{"monitor", "net:[1]"}, {"plant", "net:[2]"}, {"relay", "net:[2]"}}},
        {"plant_interfaces", {"lo"}},
        {"host_namespace", "net:[1]"},
        {"relay", {{"allocations", 3}, {"forwarded", 10}}},
        {"relay_outcome", "killed by signal Killed"},
        {"plant_events_not_relayed", {"parked (sample 900): head on the ramp"}},
        {"safety_from_the_drive", true}}}};
  EXPECT_EQ(summary.as_json(), expected) << summary.dump(2);
  // Not a split launch: no section, no judgement.
  monitor::Summary plain;
  f.split = false;
  add_split_section(plain, f);
  EXPECT_EQ(plain.as_json(), json({{"passed", true}, {"failures", json::array()}}));
}

TEST(RunRecord, ShieldSectionIsTheShieldsReportWithTheLoopThreadsAndNullWhenNoneWasAsked) {
  RunFacts f;
  ShieldReport r;
  r.cpu = 1;
  r.applied = true;
  r.tasks_moved = 212;
  r.tasks_unmovable = {"ksoftirqd/1 (17): Invalid argument"};
  r.tasks_gone = 2;
  r.irqs_moved = 9;
  r.irqs_unmovable = {"irq 24 virtio0-config: Input/output error"};
  r.restored = true;
  r.restored_at_s =
      7.25;  // given back 7.25 s into the launch (launch/launch_shield.hpp, loop_stopped)
  f.shield = r;
  f.loop_threads = {{"controller", 1}, {"plant", 1}};
  monitor::Summary summary;
  add_shield_section(summary, f);
  const json expected = {{"passed", true},
                         {"failures", json::array()},
                         {"shield",
                          {{"cpu", 1},
                           {"applied", true},
                           {"tasks_moved", 212},
                           {"tasks_unmovable", {"ksoftirqd/1 (17): Invalid argument"}},
                           {"tasks_gone", 2},
                           {"irqs_moved", 9},
                           {"irqs_unmovable", {"irq 24 virtio0-config: Input/output error"}},
                           {"restored", true},
                           {"restored_at_s", 7.25},
                           {"problems", json::array()},
                           {"loop_threads", {{"controller", 1}, {"plant", 1}}}}}};
  EXPECT_EQ(summary.as_json(), expected) << summary.dump(2);
  // Asked for but not applied: the reason, nothing moved, no loop threads; the run's verdict
  // untouched.
  ShieldReport refused;
  refused.cpu = 1;
  refused.problems = {"no cgroup v1 cpuset at /sys/fs/cgroup/cpuset"};
  f.shield = refused;
  f.loop_threads.clear();
  monitor::Summary not_applied;
  add_shield_section(not_applied, f);
  EXPECT_EQ(
      not_applied.as_json(),
      json::parse(R"({"passed":true,"failures":[],"shield":{"cpu":1,"applied":false,"tasks_moved":0,
      "tasks_unmovable":[],"tasks_gone":0,"irqs_moved":0,"irqs_unmovable":[],"restored":false,
      "restored_at_s":null,"problems":["no cgroup v1 cpuset at /sys/fs/cgroup/cpuset"],"loop_threads":{}}})"))
      << not_applied.dump(2);
  // Not asked for (the default, --no-shield, --lockstep, --no-rt): null.
  f.shield.reset();
  monitor::Summary none;
  add_shield_section(none, f);
  EXPECT_EQ(none.as_json(),
            json({{"passed", true}, {"failures", json::array()}, {"shield", nullptr}}));
}

TEST(RunRecord, WithoutTheMonitorsSummaryTheLauncherWritesItsOwnWithTheCoreTheMonitorSent) {
  const json own = summary_or_launchers_own(json(), {}, 5000).as_json();
  EXPECT_EQ(own, json({{"passed", false},
                       {"completed", false},
                       {"ended_early", true},
                       {"samples_expected", 5000},
                       {"failures",
                        {"no summary from the monitor: it ended before writing one (the launcher "
                         "wrote this one)"}}}));
  const json core =
      summary_or_launchers_own(
          json::parse("[1]"),
          {event("monitor", "summary_unwritten", R"({"samples":4999,"passed":true})")}, 5000)
          .as_json();
  EXPECT_EQ(core, json({{"passed", false},
                        {"completed", false},
                        {"ended_early", true},
                        {"samples_expected", 5000},
                        {"samples", 4999},
                        {"failures",
                         {"no summary from the monitor: it ended before writing one (the launcher "
                          "wrote this one)",
                          "summary.json: the monitor could not write it; this summary holds its "
                          "core (the launcher's copy)"}}}));
  const json monitors = {{"passed", true}, {"failures", json::array()}};
  EXPECT_EQ(summary_or_launchers_own(monitors, {}, 5000).as_json(), monitors);
}

TEST(RunRecord, AProcessFaultCarriedOutFailsTheRunAndIsRecordedWithItsTime) {
  // 5 kHz at time scale 1: the kill at 0.5 s after sample 0 is about sample 2500. pid_of finds no
  // controller, so nothing is signalled.
  FaultSchedule schedule(transport::parse_faults({"kill:controller@0.5"}), 2e-4, 1.0);
  EXPECT_EQ(schedule.poll(kSecond / 4, 0, [](const std::string&) { return pid_t{-1}; }),
            kSecond / 2);  // not due yet
  schedule.poll(kSecond / 2, 0, [](const std::string&) { return pid_t{-1}; });
  monitor::Summary summary;
  std::ostringstream out;
  add_faults_section(summary, schedule, RunFacts{}, out);
  const json process = {{"spec", "kill:controller@0.5"},
                        {"kind", "kill"},
                        {"process", "controller"},
                        {"signal", "SIGKILL"},
                        {"at_s", 0.5},
                        {"done", true},
                        {"pid", -1},
                        {"outcome", "not running at the fault's time"},
                        {"done_at_s", 0.5},
                        {"about_sample", 2500}};
  const json expected = {{"passed", false},
                         {"failures",
                          {"fault injected (kill:controller@0.5): SIGKILL to the controller at "
                           "0.500 s (about sample 2500); not running at the "
                           "fault's time"}},
                         {"faults",
                          {{"specs", {"kill:controller@0.5"}},
                           {"process", {process}},
                           {"injected", json::array()},
                           {"observed", json::object()}}}};
  EXPECT_EQ(summary.as_json(), expected) << summary.dump(2);
  EXPECT_EQ(out.str(), "fault " + process.dump() + "\n");
}

TEST(RunRecord, TheVerdictListsEveryFailureAndWriteErrorAndExitsOne) {
  monitor::Summary summary;
  summary.samples = 5000;
  summary.rt = true;
  summary.pes.emplace().total_3sigma = 0.125;
  summary.plant.emplace().output_unit = "track";
  summary.failures = {"refgen: exit status 1"};
  std::ostringstream out;
  bool report_asked = false;
  const int status =
      print_verdict(out, summary, "demo", {"/o/summary.json", "/o/run.lcmlog"}, false,
                    {"/o/summary.json: cannot write"}, [&]() -> std::optional<std::string> {
                      report_asked = true;
                      return "/o/report.html";
                    });
  EXPECT_EQ(status, 1);
  EXPECT_FALSE(report_asked);  // no report of a summary that was not written
  EXPECT_EQ(out.str(),
            "scenario demo: 5000 samples, rt=true, PES 3-sigma 0.125 track\n"
            "summary: /o/summary.json (NOT WRITTEN)\nlog:     /o/run.lcmlog\n"
            "FAILED:\n  - refgen: exit status 1\n  - /o/summary.json: cannot write\n");
  std::ostringstream ok;
  monitor::Summary passed;
  passed.samples = 10;
  passed.rt = false;
  EXPECT_EQ(print_verdict(ok, passed, "demo", {"/o/summary.json", "/o/run.lcmlog"}, true, {},
                          []() -> std::optional<std::string> { return "/o/report.html"; }),
            0);
  EXPECT_EQ(ok.str(),
            "scenario demo: 10 samples, rt=false, PES 3-sigma ? \n"
            "summary: /o/summary.json\nlog:     /o/run.lcmlog\nreport:  /o/report.html\npassed\n");
}

}  // namespace
}  // namespace hddservo::launch
