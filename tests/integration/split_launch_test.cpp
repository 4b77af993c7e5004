// `servo launch --split` (README, "Split launch"): the plant, the drive, in a network namespace of
// its own that the relay creates, the rest on the launch's, with the relay the only link. These
// check that the split is real (separate namespaces, nothing but a loopback on the drive's), that
// it changes nothing in the loop (lockstep equals `servo sim` bit for bit, every message crosses
// the relay once), that a clocked run reaches its end, that a dead relay cuts the drive off and the
// verdict says what the drive did, and that a split over shm or a relay fault without --split is
// refused before anything starts.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "run_support.hpp"

namespace {

using namespace hddservo::integration;

struct Launch {
  int status = -1;
  nlohmann::json summary;
  std::string dir, output;
};

Launch split_launch(const std::string& name, const std::string& args) {
  Launch l;
  l.dir = out_dir(name);
  l.status =
      run(kSrc + "/tools/netns_run " + kBin + "/hddservo_launch " + kSrc +
              "/config/scenarios/demo.yaml --split --quiet --no-report " + args + " --out " + l.dir,
          l.dir + "/launch.txt");
  l.summary = read_json(l.dir + "/summary.json");
  l.output = slurp(l.dir + "/launch.txt");
  return l;
}

// The namespaces of a split launch, from summary.json's split section (read from /proc while it
// ran).
void expect_split_namespaces(const nlohmann::json& split) {
  ASSERT_TRUE(split.is_object());
  const auto& ns = split["namespaces"];
  const std::string host = split["host_namespace"], drive = ns["plant"];
  EXPECT_EQ(drive.rfind("net:[", 0), 0u) << split.dump(1);
  EXPECT_NE(drive, host) << "the plant is not in a namespace of its own";
  EXPECT_EQ(ns["relay"], drive) << "the relay holds the drive's namespace";
  for (const char* p : {"controller", "refgen", "monitor"}) EXPECT_EQ(ns[p], host) << p;
  EXPECT_EQ(split["plant_interfaces"], nlohmann::json::array({"lo"}))
      << "the drive has nothing but its loopback";
  EXPECT_EQ(split["relay"]["send_failures"], 0);
}

TEST(SplitLaunch, InLockstepEveryMessageCrossesTheRelayOnceAndTheRunEqualsServoSimBitForBit) {
  const Launch l = split_launch("split_lockstep", "--lockstep --duration 1");
  ASSERT_EQ(l.status, 0) << l.output;
  ASSERT_TRUE(l.summary.is_object()) << l.output;
  const Launch sim = [] {
    Launch s;
    s.dir = out_dir("split_lockstep_sim");
    s.status = run(
        kBin + "/hddservo_sim " + kSrc + "/config/scenarios/demo.yaml --duration 1 --out " + s.dir,
        s.dir + "/sim.txt");
    s.summary = read_json(s.dir + "/summary.json");
    return s;
  }();
  ASSERT_EQ(sim.status, 0);
  EXPECT_EQ(l.summary["samples"], sim.summary["samples"]);
  EXPECT_EQ(l.summary["control_misses"], 0);
  EXPECT_EQ(l.summary["digest"], sim.summary["digest"])
      << "measured positions and controls differ from sim";
  EXPECT_EQ(l.summary["pes"], sim.summary["pes"]);
  EXPECT_EQ(l.summary["seeks"], sim.summary["seeks"]);
  const nlohmann::json& split = l.summary["split"];
  expect_split_namespaces(split);
  // 5,000 samples: each position and each control crossed once, and the monitor had them all.
  const int64_t samples = l.summary["samples"];
  EXPECT_EQ(split["relay"]["drive_to_host"]["HDD_POSITION"], samples);
  EXPECT_EQ(split["relay"]["host_to_drive"]["HDD_CONTROL"], samples);
  EXPECT_EQ(l.summary["messages"]["positions"], samples);
  EXPECT_EQ(l.summary["messages"]["controls"], samples);
  EXPECT_EQ(split["relay"]["position_age_ns"]["count"], samples);
  EXPECT_EQ(split["plant_events_not_relayed"], nlohmann::json::array())
      << "the relay carried every plant event";
  EXPECT_EQ(split["relay_outcome"], "exit status 0");
}

// Clocked at the demo's 5 kHz: the run reaches its last sample across the relay (its misses are the
// machine's; README, "Split launch" has the measured ratios), and every position the plant sent and
// every control the controller sent crossed the relay.
TEST(SplitLaunch, ClockedAt5kHzTheRunReachesItsEndAndEveryMessageCrossesTheRelay) {
  const Launch l = split_launch("split_clocked", "--duration 1.5");
  ASSERT_TRUE(l.summary.is_object()) << l.output;
  EXPECT_TRUE(l.summary["completed"].get<bool>()) << l.output;
  expect_split_namespaces(l.summary["split"]);
  const nlohmann::json& relay = l.summary["split"]["relay"];
  // Every position that crossed reached the monitor, and with the ticks sent in the truth only (the
  // older ticks of a run of controller misses) they are every plant cycle.
  const nlohmann::json& messages = l.summary["messages"];
  EXPECT_EQ(relay["drive_to_host"]["HDD_POSITION"], messages["positions"]);
  EXPECT_EQ(messages["positions"].get<int64_t>() + messages["positions_from_truth"].get<int64_t>(),
            l.summary["timing"]["plant"]["cycles"].get<int64_t>());
  EXPECT_EQ(relay["host_to_drive"]["HDD_CONTROL"], l.summary["timing"]["controller"]["cycles"]);
  EXPECT_GT(relay["position_age_ns"]["p50"].get<int64_t>(), 0);
  EXPECT_EQ(relay["allocations"], 0) << "the relay's real-time loop allocated";
  EXPECT_EQ(l.summary["cpu"]["relay"]["scheduling"].get<std::string>().rfind("SCHED_FIFO 82", 0),
            0u)
      << l.summary["cpu"]["relay"].dump();
}

// SIGKILL of the relay at 1 s cuts the drive off: the plant gets no control, its watchdog retracts
// the head to the ramp. The monitor sees none of it; the launcher, watching the drive's bus, does:
// the run fails naming the relay, and the safety section is the plant's own report, from the drive.
TEST(SplitLaunch, AKilledRelayCutsTheDriveOffTheHeadParksAndTheVerdictSaysSoFromTheDrive) {
  const Launch l = split_launch("split_kill_relay", "--duration 3 --fault kill:relay@1.0");
  EXPECT_EQ(l.status, 1) << l.output;
  ASSERT_TRUE(l.summary.is_object()) << l.output;
  EXPECT_FALSE(l.summary["passed"].get<bool>());
  EXPECT_NE(l.summary["failures"].dump().find("the relay stopped during the run: killed by signal"),
            std::string::npos)
      << l.summary["failures"].dump();
  const nlohmann::json& split = l.summary["split"];
  EXPECT_TRUE(split["safety_from_the_drive"].get<bool>()) << split.dump(1);
  std::string not_relayed = split["plant_events_not_relayed"].dump();
  EXPECT_NE(not_relayed.find("\"parked (sample"), std::string::npos) << not_relayed;
  const nlohmann::json& safety = l.summary["safety"];
  ASSERT_TRUE(safety.is_object()) << l.summary.dump(1);
  EXPECT_EQ(safety["retracts"], 1);
  EXPECT_EQ(safety["cause"], "watchdog");
  EXPECT_TRUE(safety["parked"].get<bool>());
  EXPECT_DOUBLE_EQ(safety["max_position"].get<double>(), 100500.0)
      << "parked on the ramp, inside the stops";
  EXPECT_GE(safety["min_position"].get<double>(), -1000.0);
  EXPECT_NE(l.summary["failures"].dump().find("emergency retract (watchdog) latched at sample"),
            std::string::npos);
  EXPECT_EQ(l.summary["failures"].dump().find("the plant sent no safety report"),
            std::string::npos);
}

TEST(SplitLaunch, ASplitOverShmAndARelayFaultWithoutSplitAreRefusedBeforeAnythingStarts) {
  const Launch shm = split_launch("split_over_shm", "--transport shm");
  EXPECT_EQ(shm.status, 2);
  EXPECT_NE(shm.output.find("--split: the link between the drive and the host is LCM udpm; "
                            "expected --transport lcm or none, "
                            "got --transport shm"),
            std::string::npos)
      << shm.output;
  EXPECT_FALSE(shm.summary.is_object());
  const std::string dir = out_dir("relay_fault_unsplit");
  EXPECT_EQ(run(kSrc + "/tools/netns_run " + kBin + "/hddservo_launch " + kSrc +
                    "/config/scenarios/demo.yaml --quiet --fault kill:relay@1 --out " + dir,
                dir + "/launch.txt"),
            2);
  EXPECT_NE(slurp(dir + "/launch.txt").find("the relay runs only in a split launch (--split)"),
            std::string::npos)
      << slurp(dir + "/launch.txt");
  EXPECT_FALSE(read_json(dir + "/summary.json").is_object());
}

}  // namespace
