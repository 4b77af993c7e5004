// Faults in a real launch (README, "Safety"): SIGKILL and SIGSTOP of the controller make the
// plant's watchdog latch RETRACT and park the head on the ramp within the configured time, the head
// never leaves the stroke, and the run fails naming the cause, with the numbers in summary.json's
// `safety` section; SIGKILL of the refgen gives passed false and completed false; the log of a run
// cut in half replays to a failure that says it is truncated; every process's death is named in
// summary.json's `processes` (signal or exit code, and when), and a dead monitor leaves the plant's
// own safety report in the summary (the launcher's copy); a full disk is named in the verdict.
// Launched like launch_test.cpp (tools/netns_run, serial); each fault is the launcher's own
// `--fault` (README, "Fault injection"), at 1 s after sample 0.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "run_support.hpp"

namespace {

using namespace hddservo::integration;

namespace fs = std::filesystem;
constexpr double kT = 2.0e-4;  // the demo plant's sample time [s]

struct FaultRun {
  int status = -1;
  nlohmann::json summary;
  std::string dir, output;
};

// Launches the demo for `duration_s` with the launcher's `--fault SPEC`.
FaultRun launch_with_fault(const std::string& name, double duration_s, const std::string& fault) {
  FaultRun r;
  r.dir = out_dir(name);
  const std::string cmd = kSrc + "/tools/netns_run " + kBin + "/hddservo_launch " + kSrc +
                          "/config/scenarios/demo.yaml --quiet --no-report --duration " +
                          std::to_string(duration_s) + " --out " + r.dir + " --fault " + fault +
                          " >" + r.dir + "/launch.txt 2>&1";
  const int st = std::system(cmd.c_str());
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  r.summary = read_json(r.dir + "/summary.json");
  r.output = slurp(r.dir + "/launch.txt");
  return r;
}

// The safety section's numbers, checked against the demo plant's defaults (config/plants/
// skeleton_double_integrator.yaml: stroke 1e5 tracks, stops at -1000 and 101000, ramp at 100500,
// watchdog 5 ms = 25 periods).
void expect_retracted_and_parked(const nlohmann::json& s, const std::string& output) {
  ASSERT_TRUE(s.is_object()) << output;
  const auto& safety = s["safety"];
  ASSERT_TRUE(safety.is_object()) << s.dump(2);
  EXPECT_EQ(safety["retracts"], 1) << safety.dump();
  EXPECT_EQ(safety["cause"], "watchdog");
  const int64_t latched = safety["latched_seq"], last_good = safety["last_good_seq"];
  const int64_t watchdog = safety["watchdog_samples"];
  EXPECT_EQ(watchdog, 25);
  // Retracted within the configured time of the last good control: exactly watchdog_samples held
  // periods, plus any indices the plant itself skipped in that time (its own overruns).
  const int64_t plant_skipped = s["timing"]["plant"].value("overruns", int64_t{0});
  EXPECT_GE(latched - last_good - 1, watchdog) << safety.dump();
  EXPECT_LE(static_cast<double>(latched - last_good - 1) * kT,
            5e-3 + static_cast<double>(plant_skipped) * kT + 1e-9)
      << safety.dump();
  EXPECT_TRUE(safety["parked"].get<bool>()) << safety.dump();
  ASSERT_TRUE(safety["time_to_park_s"].is_number()) << safety.dump();
  EXPECT_GT(safety["time_to_park_s"].get<double>(), 0.0);
  EXPECT_LT(safety["time_to_park_s"].get<double>(), 1.0);
  EXPECT_TRUE(safety["tracks_moved_before_latch"].is_number());
  // Never outside the stroke.
  EXPECT_GE(safety["min_position"].get<double>(), -1000.0);
  EXPECT_LE(safety["max_position"].get<double>(), 101000.0);
  EXPECT_DOUBLE_EQ(safety["max_position"].get<double>(), 100500.0) << "parked on the ramp";
  EXPECT_FALSE(s["passed"].get<bool>());
  EXPECT_NE(s["failures"].dump().find("emergency retract (watchdog) latched at sample " +
                                      std::to_string(latched)),
            std::string::npos)
      << s["failures"].dump();
}

TEST(Faults, SigkillOfTheControllerRetractsTheHeadToTheRampAndTheRunFailsNamingTheCause) {
  const FaultRun r = launch_with_fault("fault_kill_controller", 3.0, "kill:controller@1.0");
  EXPECT_NE(r.status, 0) << r.output;
  expect_retracted_and_parked(r.summary, r.output);
  if (!r.summary.is_object()) return;
  EXPECT_FALSE(r.summary["completed"].get<bool>());
  EXPECT_TRUE(r.summary["ended_early"].get<bool>());
  EXPECT_NE(r.summary["failures"].dump().find("the controller stopped during the run"),
            std::string::npos);
}

TEST(Faults, SigstopOfTheControllerRetractsIgnoresItsLateControlsAndNeverLeavesTheStroke) {
  const FaultRun r = launch_with_fault("fault_stop_controller", 3.0, "stop:controller@1.0+1.0");
  EXPECT_NE(r.status, 0) << r.output;
  expect_retracted_and_parked(r.summary, r.output);
  if (!r.summary.is_object()) return;
  EXPECT_GT(r.summary["safety"]["ignored_controls"].get<int64_t>(), 0)
      << "the resumed controller's answers";
  EXPECT_TRUE(r.summary["completed"].get<bool>()) << "the plant ran to the end on the ramp";

  // The same run's log cut in half: replay says so and fails.
  const std::string log = r.dir + "/run.lcmlog", half = r.dir + "/half.lcmlog";
  const auto size = fs::file_size(log);
  {
    std::ifstream in(log, std::ios::binary);
    std::string bytes(size / 2, '\0');
    in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    std::ofstream(half, std::ios::binary)
        .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  const std::string rdir = out_dir("fault_stop_controller_replay_half");
  const int rc = std::system((kBin + "/hddservo_replay " + half + " --no-report --out " + rdir +
                              " >" + rdir + "/replay.txt 2>&1")
                                 .c_str());
  EXPECT_NE(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, 0) << slurp(rdir + "/replay.txt");
  const nlohmann::json s = read_json(rdir + "/summary.json");
  ASSERT_TRUE(s.is_object()) << slurp(rdir + "/replay.txt");
  EXPECT_FALSE(s["passed"].get<bool>());
  EXPECT_FALSE(s["completed"].get<bool>());
  EXPECT_LT(s["samples_seen"].get<int64_t>(), s["samples_expected"].get<int64_t>());
  EXPECT_NE(s["failures"].dump().find("did not reach its last sample"), std::string::npos)
      << s["failures"].dump();
}

TEST(Faults, SigkillOfTheRefgenGivesPassedFalseAndCompletedFalse) {
  const FaultRun r = launch_with_fault("fault_kill_refgen", 3.0, "kill:refgen@1.0");
  EXPECT_NE(r.status, 0) << r.output;
  ASSERT_TRUE(r.summary.is_object()) << r.output;
  EXPECT_FALSE(r.summary["passed"].get<bool>());
  EXPECT_FALSE(r.summary["completed"].get<bool>());
  EXPECT_LT(r.summary["samples_seen"].get<int64_t>(), r.summary["samples_expected"].get<int64_t>());
  EXPECT_NE(r.summary["failures"].dump().find("the refgen stopped during the run"),
            std::string::npos)
      << r.summary["failures"].dump();
}

// SIGKILL of a process is named in summary.json the same way for each (processes.<name>: signal,
// exit code, when), and the run ended early. When: the launcher reaps the process within its 50 ms
// poll of the kill, which it records (faults.process[].done_at_s, counted from sample 0, the
// plant's "started" event + 0.2 s); so ended_at_s - plant_started_at_s - done_at_s is 0.2 s plus
// the plant's start-up (its spawn to its "started" event, with the reap: 0.32 and 0.69 s seen on
// this 2-core VM at a load of 16; 1.5 s allowed) plus the reap (under 0.1 s).
void expect_killed_and_named(const FaultRun& r, const std::string& process) {
  ASSERT_TRUE(r.summary.is_object()) << r.output;
  const nlohmann::json& s = r.summary;
  ASSERT_TRUE(s.contains("processes")) << s.dump().substr(0, 600);
  const nlohmann::json& p = s["processes"][process];
  EXPECT_EQ(p["signal"], "SIGKILL") << p.dump();
  EXPECT_TRUE(p["exit_code"].is_null()) << p.dump();
  EXPECT_TRUE(p["ended_early"].get<bool>()) << p.dump();
  EXPECT_FALSE(p["stopped_by_launcher"].get<bool>()) << p.dump();
  EXPECT_TRUE(s["ended_early"].get<bool>());
  EXPECT_FALSE(s["passed"].get<bool>());
  ASSERT_EQ(s["faults"]["process"].size(), 1u);
  const double after = p["ended_at_s"].get<double>() - s["plant_started_at_s"].get<double>() -
                       s["faults"]["process"][0]["done_at_s"].get<double>();
  EXPECT_GE(after, 0.2) << p.dump();
  EXPECT_LE(after, 0.2 + 1.5 + 0.1) << p.dump();
  EXPECT_NE(s["failures"].dump().find(process + ": killed by signal Killed (SIGKILL) at "),
            std::string::npos)
      << s["failures"].dump();
}

TEST(Faults, SigkillOfThePlantIsNamedInTheSummaryAndTheRunEndedEarly) {
  const FaultRun r = launch_with_fault("fault_kill_plant_named", 1.5, "kill:plant@0.8");
  EXPECT_NE(r.status, 0) << r.output;
  expect_killed_and_named(r, "plant");
}

// The monitor killed mid-run: the summary is the launcher's own, and its safety section is the
// plant's report as the launcher received it. The demo's head starts at exactly 1000 tracks and
// seeks to 1200 at 0.5 s, where it settles within the 0.3-track band before the kill: the head's
// range over the run holds 1000 and reaches 1200 - 0.3; with no retract it strays less than 10
// tracks below its start (0.45 seen) and overshoots less than 2 % of the seek (4 tracks; 0.15 to
// 0.54 seen).
TEST(Faults, AMonitorKilledMidRunLeavesThePlantsOwnSafetyReportInTheSummary) {
  const FaultRun r = launch_with_fault("fault_kill_monitor_safety", 1.5, "kill:monitor@0.8");
  EXPECT_NE(r.status, 0) << r.output;
  ASSERT_TRUE(r.summary.is_object()) << r.output;
  const nlohmann::json& safety = r.summary["safety"];
  ASSERT_TRUE(safety.is_object()) << r.summary.dump(1);
  EXPECT_EQ(r.summary["safety_source"], "launcher");
  EXPECT_EQ(safety["retracts"], 0);
  EXPECT_EQ(safety["crash_stop_hits"], 0);
  EXPECT_LE(safety["min_position"].get<double>(), 1000.0)
      << "the head starts at 1000 tracks: " << safety.dump();
  EXPECT_GT(safety["min_position"].get<double>(), 990.0) << safety.dump();
  EXPECT_GE(safety["max_position"].get<double>(), 1200.0 - 0.3)
      << "it settled on the target: " << safety.dump();
  EXPECT_LE(safety["max_position"].get<double>(), 1204.0) << safety.dump();
  EXPECT_EQ(r.summary["failures"].dump().find("the plant sent no safety report"), std::string::npos)
      << r.summary["failures"].dump();
  EXPECT_NE(r.output.find("safety (the plant's report, via the launcher): retracts 0"),
            std::string::npos)
      << r.output;
  expect_killed_and_named(r, "monitor");
  EXPECT_TRUE(r.summary["processes"]["plant"]["stopped_by_launcher"].get<bool>())
      << "the launcher cut the run short";
  EXPECT_TRUE(r.summary["processes"]["plant"]["ended_early"].get<bool>());
}

}  // namespace
