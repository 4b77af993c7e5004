// A launch at the IEEJ plant's real rate (26.4 kHz) against `servo sim --plant-skips-from` its
// summary: with the plant's own skipped samples replayed offline, the live run is the offline run,
// PES 3-sigma and every seek's settling bit for bit. So whatever a live run loses against sim is
// its gaps' doing, and a live failure can be studied offline. The claim needs a run whose only
// timing fault is the plant's overruns: no control miss, no reference gap, nothing lost by the
// monitor; a run with any of them is reported and skipped (that is the VM, not the claim).
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "run_support.hpp"

namespace hddservo::integration {
namespace {

TEST(PlantSkipsReplay, ALaunchAtTheRealRateIsServoSimWithItsSkipsReplayedBitForBit) {
  const std::string dir = out_dir("plant_skips_replay");
  const std::string scenario = kSrc + "/config/scenarios/demo_seek_ieej.yaml";
  const int launched = run(kSrc + "/tools/netns_run " + kBin + "/hddservo_launch " + scenario +
                               " --out " + dir + "/live --duration 0.4 --quiet --no-report",
                           dir + "/launch.txt");
  const nlohmann::json live = read_json(dir + "/live/summary.json");
  ASSERT_TRUE(live.is_object()) << slurp(dir + "/launch.txt");
  ASSERT_TRUE(launched == 0 || launched == 1) << slurp(dir + "/launch.txt");
  ASSERT_TRUE(live["completed"].get<bool>()) << slurp(dir + "/launch.txt");
  if (live["control_misses"] != 0 || live["monitor_lost_samples"] != 0 ||
      live["gap_runs"]["reference"] != 0)
    GTEST_SKIP() << "this run had more than plant overruns: control misses "
                 << live["control_misses"] << ", monitor lost " << live["monitor_lost_samples"]
                 << ", reference gaps " << live["gap_runs"]["reference"];
  ASSERT_EQ(run(kBin + "/hddservo_sim " + scenario +
                    " --duration 0.4 --no-report --no-csv --plant-skips-from " + dir +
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
    EXPECT_EQ(offline["seeks"][i]["settling_time_s"], live["seeks"][i]["settling_time_s"])
        << "seek " << i + 1;
    EXPECT_EQ(offline["seeks"][i]["overshoot"].get<double>(),
              live["seeks"][i]["overshoot"].get<double>())
        << "seek " << i + 1;
  }
  EXPECT_EQ(offline["passed"], live["passed"]) << live["failures"].dump();
}

// `servo sim --controller FILE` runs the scenario with that law in place of the one it names: run 3
// of the recorded demo seeks (data/live_skips/), which had two_dof_ieej.yaml, replays with it to
// the PES 3-sigma the live run measured, bit for bit, and fails as that run did; the scenario's own
// law (two_dof_ieej_live.yaml) passes through the same gaps. A law file with a bad key is refused
// naming its file, line and key.
TEST(SimController, AnotherLawFileRunsInPlaceOfTheScenariosOwn) {
  const std::string scenario = kSrc + "/config/scenarios/demo_seek_ieej.yaml";
  const std::string skips = kSrc + "/data/live_skips/demo_seek_ieej_2026-12-16_run3.json";
  const nlohmann::json recorded = read_json(skips);
  ASSERT_TRUE(recorded.is_object());
  const std::string with_old = out_dir("sim_controller_old"),
                    with_own = out_dir("sim_controller_own");
  EXPECT_EQ(
      run(kBin + "/hddservo_sim " + scenario + " --plant-skips-from " + skips + " --controller " +
              kSrc + "/config/controllers/two_dof_ieej.yaml --no-csv --no-report --out " + with_old,
          with_old + "/sim.txt"),
      3)  // the run failed its verdict, as live
      << slurp(with_old + "/sim.txt");
  const nlohmann::json old_law = read_json(with_old + "/summary.json");
  ASSERT_TRUE(old_law.is_object());
  EXPECT_EQ(old_law["pes"]["total_3sigma"].get<double>(),
            recorded["live"]["pes_total_3sigma"].get<double>());
  EXPECT_EQ(old_law["passed"], false);
  EXPECT_EQ(old_law["law"], "two_dof");
  EXPECT_EQ(run(kBin + "/hddservo_sim " + scenario + " --plant-skips-from " + skips +
                    " --no-csv --no-report --out " + with_own,
                with_own + "/sim.txt"),
            0);
  const nlohmann::json own_law = read_json(with_own + "/summary.json");
  ASSERT_TRUE(own_law.is_object());
  EXPECT_EQ(own_law["passed"], true) << own_law["failures"].dump();
  EXPECT_NE(own_law["pes"]["total_3sigma"], old_law["pes"]["total_3sigma"]);

  const std::string bad_dir = out_dir("sim_controller_bad");
  { std::ofstream(bad_dir + "/law.yaml") << "law: two_dof\nlqr: {q_position: -1}\n"; }
  EXPECT_EQ(run(kBin + "/hddservo_sim " + scenario + " --controller " + bad_dir +
                    "/law.yaml --out " + bad_dir,
                bad_dir + "/sim.txt"),
            2);
  EXPECT_NE(slurp(bad_dir + "/sim.txt")
                .find(bad_dir + "/law.yaml:2: lqr.q_position: expected a number > 0, got -1"),
            std::string::npos)
      << slurp(bad_dir + "/sim.txt");
}

// `servo gaps` (tools/gap_study): every recording of the scenario and N shuffles of each, under the
// scenario's law and each --controller. Its recordings column is the laws' verdicts on
// data/live_skips/ (LiveGaps.* in the scenario tests check those runs one by one); every shuffle it
// writes is a pattern the replay accepts (sorted, disjoint runs inside the run: the sim refuses
// anything else, and the tool stops with its error).
TEST(GapStudy, CountsEachLawsVerdictsOnTheRecordingsAndOnReplayableShuffles) {
  const std::string dir = out_dir("gap_study");
  const std::string cmd = kSrc + "/tools/gap_study " + kBuild + " " + kSrc +
                          "/config/scenarios/demo_seek_ieej.yaml --controller " + kSrc +
                          "/config/controllers/two_dof_ieej.yaml --patterns 1 --out " + dir;
  ASSERT_EQ(run(cmd, dir + "/gaps.txt"), 0) << slurp(dir + "/gaps.txt");
  const nlohmann::json g = read_json(dir + "/gaps.json");
  ASSERT_TRUE(g.is_object()) << slurp(dir + "/gaps.txt");
  ASSERT_EQ(g["laws"].size(), 2u);
  for (const auto& law : g["laws"]) {
    ASSERT_EQ(law["runs"].size(), 12u) << "6 recordings and 1 shuffle of each";
    for (const auto& r : law["runs"]) {
      const nlohmann::json pattern = read_json(r["file"].get<std::string>());
      ASSERT_TRUE(pattern.is_object());
      int64_t samples = 0;
      for (const auto& run : pattern["skipped_runs"]) samples += run[1].get<int64_t>();
      EXPECT_EQ(pattern["skipped_samples"], samples) << r["file"];
    }
  }
  auto recordings_passed = [&](size_t law) {
    int n = 0;
    for (size_t i = 0; i < 6; ++i) n += g["laws"][law]["runs"][i]["passed"].get<bool>() ? 1 : 0;
    return n;
  };
  EXPECT_EQ(recordings_passed(0), 6) << "the demo's own seek law";
  EXPECT_EQ(recordings_passed(1), 3) << "two_dof_ieej.yaml: runs 1, 3 and 4 fail";
  EXPECT_NE(slurp(dir + "/gaps.txt").find("| the scenario's own law | 6 of 6 |"), std::string::npos)
      << slurp(dir + "/gaps.txt");

  EXPECT_EQ(run(kSrc + "/tools/gap_study " + kBuild + " " + kSrc +
                    "/config/scenarios/demo.yaml --out " + dir,
                dir + "/bad.txt"),
            2);
  EXPECT_NE(slurp(dir + "/bad.txt").find("holds no recording of scenario 'demo'"),
            std::string::npos)
      << slurp(dir + "/bad.txt");
  EXPECT_EQ(run(kSrc + "/tools/gap_study " + kBuild + " " + kSrc +
                    "/config/scenarios/demo_seek_ieej.yaml --controller /no/such.yaml --out " + dir,
                dir + "/bad.txt"),
            2);
  EXPECT_NE(slurp(dir + "/bad.txt").find("--controller /no/such.yaml: no such file"),
            std::string::npos)
      << slurp(dir + "/bad.txt");
}

}  // namespace
}  // namespace hddservo::integration
