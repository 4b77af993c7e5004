// A launch at the IEEJ plant's real rate (26.4 kHz) against `servo sim --plant-skips-from` its summary: with
// the plant's own skipped samples replayed offline, the live run is the offline run, PES 3-sigma and every
// seek's settling bit for bit. So whatever a live run loses against sim is its gaps' doing, and a live
// failure can be studied offline. The claim needs a run whose only timing fault is the plant's overruns: no
// control miss, no reference gap, nothing lost by the monitor; a run with any of them is reported and skipped
// (that is the VM, not the claim).
#include <gtest/gtest.h>

#include <string>

#include "run_support.hpp"

namespace hddservo::integration {
namespace {

TEST(PlantSkipsReplay, ALaunchAtTheRealRateIsServoSimWithItsSkipsReplayedBitForBit) {
  const std::string dir = out_dir("plant_skips_replay");
  const std::string scenario = kSrc + "/config/scenarios/demo_seek_ieej.yaml";
  const int launched = run(kSrc + "/tools/netns_run " + kBin + "/hddservo_launch " + scenario + " --out " + dir +
                               "/live --duration 0.4 --quiet --no-report",
                           dir + "/launch.txt");
  const nlohmann::json live = read_json(dir + "/live/summary.json");
  ASSERT_TRUE(live.is_object()) << slurp(dir + "/launch.txt");
  ASSERT_TRUE(launched == 0 || launched == 1) << slurp(dir + "/launch.txt");
  ASSERT_TRUE(live["completed"].get<bool>()) << slurp(dir + "/launch.txt");
  if (live["control_misses"] != 0 || live["monitor_lost_samples"] != 0 || live["gap_runs"]["reference"] != 0)
    GTEST_SKIP() << "this run had more than plant overruns: control misses " << live["control_misses"] << ", monitor lost "
                 << live["monitor_lost_samples"] << ", reference gaps " << live["gap_runs"]["reference"];
  ASSERT_EQ(run(kBin + "/hddservo_sim " + scenario + " --duration 0.4 --no-report --no-csv --plant-skips-from " + dir +
                    "/live/summary.json --out " + dir + "/offline",
                dir + "/sim.txt"),
            live["passed"].get<bool>() ? 0 : 3)
      << slurp(dir + "/sim.txt");
  const nlohmann::json offline = read_json(dir + "/offline/summary.json");
  int64_t skipped = 0;
  for (const auto& r : live["skipped_runs"]) skipped += r[1].get<int64_t>();
  EXPECT_EQ(offline["plant_skips_replayed"]["samples"], skipped);
  EXPECT_EQ(offline["pes"]["total_3sigma"].get<double>(), live["pes"]["total_3sigma"].get<double>())
      << skipped << " samples skipped live";
  ASSERT_EQ(offline["seeks"].size(), live["seeks"].size());
  for (size_t i = 0; i < live["seeks"].size(); ++i) {
    EXPECT_EQ(offline["seeks"][i]["settling_time_s"], live["seeks"][i]["settling_time_s"]) << "seek " << i + 1;
    EXPECT_EQ(offline["seeks"][i]["overshoot"].get<double>(), live["seeks"][i]["overshoot"].get<double>()) << "seek " << i + 1;
  }
  EXPECT_EQ(offline["passed"], live["passed"]) << live["failures"].dump();
}

}  // namespace
}  // namespace hddservo::integration
