// `servo sim --plant-skips-from SUMMARY` (scenario/lockstep.hpp LockstepOptions::plant_skips): a
// launch's skipped samples replayed offline. The loop must meet them as it does live: a gap longer
// than the seq window's slack (64) is answered, not refused as far-future; the plant runs the
// controller's plan through what it covers and pauses for the rest; the trace holds the last values
// through a gap; no gaps gives sim. And a summary that cannot be replayed exactly is refused,
// naming the file and the key.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include "scenario/run.hpp"
#include "scenario/scenario.hpp"
#include "tests/common/fifo_release.hpp"

namespace hddservo::scenario {
namespace {

const std::string kRoot = HDD_SOURCE_DIR;

ScenarioSpec short_follow() {
  Overrides o;
  o.duration_s = 0.1;  // 2,640 samples of ieej_follow
  return load_scenario(kRoot + "/config/scenarios/ieej_follow.yaml", o);
}

TEST(PlantSkips, NoSkipsIsServoSimBitForBit) {
  const ScenarioSpec spec = short_follow();
  const std::vector<std::pair<int64_t, int64_t>> none;
  EXPECT_EQ(simulate(spec, &none).summary.as_json()["digest"],
            simulate(spec).summary.as_json()["digest"]);
}

TEST(PlantSkips, AGapLongerThanTheSeqWindowIsAnsweredAndTheTraceHoldsThroughIt) {
  const ScenarioSpec spec = short_follow();
  // 100 samples (3.8 ms, longer than the window's 64-sample slack), then one sample, then 5.
  const std::vector<std::pair<int64_t, int64_t>> skips = {{1000, 100}, {1500, 1}, {2000, 5}};
  const SimResult r = simulate(spec, &skips);
  EXPECT_EQ(r.summary.as_json()["plant_skips_replayed"]["runs"], 3);
  EXPECT_EQ(r.summary.as_json()["plant_skips_replayed"]["samples"], 106);
  // Every published sample was answered in time: a position refused as far-future would leave the
  // plant without the answer to it (a miss on the next tick).
  EXPECT_EQ(r.summary.as_json()["control_misses"], 0) << r.summary.as_json().dump().substr(0, 400);
  EXPECT_TRUE(r.summary.as_json()["passed"].get<bool>()) << r.summary.as_json()["failures"].dump();
  for (int64_t k = 1000; k < 1100; ++k) {
    ASSERT_EQ(r.trace.measured[static_cast<size_t>(k)], r.trace.measured[999]) << k;
    ASSERT_EQ(r.trace.true_position[static_cast<size_t>(k)], r.trace.true_position[999]) << k;
  }
  EXPECT_NE(r.trace.measured[1100], r.trace.measured[999]) << "the run goes on after the gap";
  // The gaps change the run (the plant paused and ran plans), and only after the first of them.
  const SimResult plain = simulate(spec);
  for (int64_t k = 0; k < 1000; ++k)
    ASSERT_EQ(r.trace.measured[static_cast<size_t>(k)],
              plain.trace.measured[static_cast<size_t>(k)])
        << k;
  EXPECT_NE(r.summary.as_json()["digest"], plain.summary.as_json()["digest"]);
}

// A seek whose first sample the plant skipped starts there all the same: the refgen streamed r_k
// ahead of need, and the monitor files a reference's seek fields under its own k whether or not a
// position came (monitor/trace_builder.cpp), so a live run has the seek start at k. The replay must
// too, or the seek's settling and the following PES are counted from k + 1 (a live run that skipped
// the seek-start sample 7920 would replay with the seek at 7921: settling 1.515 against 1.553 ms
// live). The plant's fields hold the last published sample's; the seek fields are r_k's.
TEST(PlantSkips, ASeekWhoseFirstSampleWasSkippedStartsThereAsTheMonitorHasIt) {
  Overrides o;
  o.duration_s = 0.1;  // 2,640 samples: seek 1 (to 1001) starts at 0.05 s, sample 1320
  const ScenarioSpec spec = load_scenario(kRoot + "/config/scenarios/demo_seek_ieej.yaml", o);
  const std::vector<std::pair<int64_t, int64_t>> skips = {{1320, 1}};
  const SimResult r = simulate(spec, &skips);
  ASSERT_FALSE(r.summary.as_json()["seeks"].empty());
  EXPECT_EQ(r.summary.as_json()["seeks"][0]["start_seq"], 1320);
  EXPECT_EQ(r.trace.target[1320], 1001.0);
  EXPECT_EQ(r.trace.seeking[1320], 1);
  EXPECT_EQ(r.trace.seek_id[1320], 1);
  EXPECT_EQ(r.trace.measured[1320], r.trace.measured[1319]) << "the plant's fields hold";
  EXPECT_EQ(r.trace.reference[1320], r.trace.reference[1319])
      << "as does the reference the law used";
  EXPECT_EQ(r.trace.target[1319], 1000.0);
}

// That live run (tests/scenario/live_skips_seek_start_2026-12-16.json: its 154 skipped runs and
// what it measured) replays to its PES 3-sigma and every seek's start, settling and overshoot, bit
// for bit.
TEST(PlantSkips, TheLiveRunWhoseSeekStartWasSkippedReplaysBitForBit) {
  const std::string file = kRoot + "/tests/scenario/live_skips_seek_start_2026-12-16.json";
  Overrides o;
  o.duration_s = 0.4;
  const ScenarioSpec spec = load_scenario(kRoot + "/config/scenarios/demo_seek_ieej.yaml", o);
  const auto skips = read_plant_skips(file, spec);
  const SimResult r = simulate(spec, &skips);
  const nlohmann::json live = nlohmann::json::parse(std::ifstream(file))["live"];
  EXPECT_EQ(r.summary.as_json()["pes"]["total_3sigma"].get<double>(),
            live["pes_total_3sigma"].get<double>());
  EXPECT_EQ(r.summary.as_json()["passed"], live["passed"]);
  ASSERT_EQ(r.summary.as_json()["seeks"].size(), live["seeks"].size());
  for (size_t i = 0; i < live["seeks"].size(); ++i)
    for (const char* key : {"start_seq", "target", "settling_time_s", "overshoot"})
      EXPECT_EQ(r.summary.as_json()["seeks"][i][key], live["seeks"][i][key])
          << "seek " << i + 1 << " " << key;
}

class PlantSkipsFile : public ::testing::Test {
 protected:
  std::string write(const std::string& text) {
    const auto dir = std::filesystem::path(::testing::TempDir()) / "hddservo_plant_skips_test";
    std::filesystem::create_directories(dir);
    const std::string path = (dir / "summary.json").string();
    std::ofstream(path) << text;
    return path;
  }
  std::string error_of(const std::string& text) {
    const std::string path = write(text);
    try {
      (void)read_plant_skips(path, short_follow());
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << what;  // the file first
      return what;
    }
    return "no error";
  }
};

TEST_F(PlantSkipsFile, ReadsTheRunsOfALaunchOfTheSameLength) {
  const auto runs = read_plant_skips(
      write(R"({"samples_expected": 2640, "skipped_runs": [[0, 3], [10, 1], [2630, 10]]})"),
      short_follow());
  ASSERT_EQ(runs.size(), 3u);
  EXPECT_EQ(runs[2], (std::pair<int64_t, int64_t>{2630, 10}));
}

TEST_F(PlantSkipsFile, RefusesWhatCannotBeReplayedExactlyNamingTheKey) {
  EXPECT_NE(error_of("not json").find("expected a summary.json"), std::string::npos);
  EXPECT_NE(error_of(R"({"samples_expected": 2000, "skipped_runs": []})")
                .find("samples_expected: expected 2640"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"samples_expected": 2640})").find("skipped_runs: expected a list"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"samples_expected": 2640, "skipped_runs": [[10, 2], [5, 1]]})")
                .find("skipped_runs[1]: expected"),
            std::string::npos);
  EXPECT_NE(
      error_of(R"({"samples_expected": 2640, "skipped_runs": [[10, 0]]})").find("skipped_runs[0]"),
      std::string::npos);
  EXPECT_NE(error_of(R"({"samples_expected": 2640, "skipped_runs": [[2635, 10]]})")
                .find("inside the 2640 samples"),
            std::string::npos);
  EXPECT_NE(
      error_of(R"({"samples_expected": 2640, "skipped_runs": [[1, "x"]]})").find("skipped_runs[0]"),
      std::string::npos);
  std::string capped = R"({"samples_expected": 2640, "skipped_runs": [)";
  for (int i = 0; i < 10000; ++i) capped += i ? ",[0, 1]" : "[0, 1]";
  EXPECT_NE(error_of(capped + "]}").find("10000 runs, the most a summary lists"),
            std::string::npos);
}

// --plant-skips-from names a file the loop reads as a configuration file (read_checked_text): a
// FIFO is refused at once, never opened for a blocking read (in well under the 3 s after which the
// stand-by writer would end such a read), a directory is refused naming what it is, a file past the
// limit by its size.
TEST_F(PlantSkipsFile, AFifoOrADirectoryIsRefusedAtOnceNamingTheFile) {
  const auto dir = std::filesystem::path(::testing::TempDir()) /
                   ("hddservo_skips_kinds_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const ScenarioSpec spec = short_follow();
  auto refusal = [&](const std::string& path) {
    try {
      (void)read_plant_skips(path, spec);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  const std::string fifo = (dir / "summary.json").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const auto [msg, elapsed_s] =
      test_support::read_with_the_fifo_released_after_3_s(fifo, [&] { return refusal(fifo); });
  EXPECT_EQ(msg,
            fifo + ": a FIFO (named pipe), expected a regular JSON file (a launch's summary.json)");
  EXPECT_LT(elapsed_s, 1.0);
  EXPECT_EQ(refusal(dir.string()),
            dir.string() + ": a directory, expected a regular JSON file (a launch's summary.json)");
  const std::string huge = (dir / "huge.json").string();
  std::ofstream(huge) << R"({"samples_expected": 2640, "skipped_runs": []})";
  std::filesystem::resize_file(huge, kMaxSummaryFileBytes + 1);
  EXPECT_EQ(refusal(huge), huge + ": " + std::to_string(kMaxSummaryFileBytes + 1) +
                               " bytes, too large: the limit of a summary.json is " +
                               std::to_string(kMaxSummaryFileBytes) + " bytes");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace hddservo::scenario

namespace hddservo::scenario {
namespace {

// The demo's seek law against the gaps its live runs really had (data/live_skips/: the plant's
// skipped samples of three 26.4 kHz `servo demo --real-rate` seek launches). Through a gap the
// plant runs the law's plan open loop, and the head coasts on its own velocity;
// two_dof_ieej_live.yaml's slower estimator leaves the head less of it (its header). With it every
// seek of all three recordings settles inside the 7 ms bound; with two_dof_ieej.yaml, which the
// live runs had, runs 1 and 3 fail as they did live (seek 6: 12.61 ms, seek 4: 10.45 ms), so the
// recordings still tell the two laws apart.
SimResult demo_seek_through(int run, const std::string& law_file) {
  ScenarioSpec spec = load_scenario(kRoot + "/config/scenarios/demo_seek_ieej.yaml");
  if (!law_file.empty())
    spec.controller_config = Config::load_file(kRoot + "/config/controllers/" + law_file);
  const auto skips = read_plant_skips(
      kRoot + "/data/live_skips/demo_seek_ieej_2026-12-16_run" + std::to_string(run) + ".json",
      spec);
  return simulate(spec, &skips);
}

TEST(LiveGaps, TheDemosSeekLawSettlesEverySeekThroughTheRecordedGapsWhereTheFollowingLawDidNot) {
  for (int run = 1; run <= 3; ++run) {
    const SimResult r = demo_seek_through(run, "");
    EXPECT_TRUE(r.summary.as_json()["passed"].get<bool>())
        << "run " << run << ": " << r.summary.as_json()["failures"].dump();
    for (const auto& s : nlohmann::json(r.summary.as_json()["seeks"]))
      EXPECT_LT(s["settling_time_s"].get<double>(), 0.007) << "run " << run << ": " << s.dump();
  }
  const SimResult run1 = demo_seek_through(1, "two_dof_ieej.yaml");
  const SimResult run3 = demo_seek_through(3, "two_dof_ieej.yaml");
  EXPECT_FALSE(run1.summary.as_json()["passed"].get<bool>());
  EXPECT_FALSE(run3.summary.as_json()["passed"].get<bool>());
  EXPECT_NEAR(run1.summary.as_json()["seeks"][5]["settling_time_s"].get<double>(), 0.01261, 5e-5)
      << "seek 6, as live";
  EXPECT_NEAR(run3.summary.as_json()["seeks"][3]["settling_time_s"].get<double>(), 0.01045, 5e-5)
      << "seek 4, as live";
}

// Runs 4 to 6 of data/live_skips/ had the demo's present seek law live (three `servo demo
// --real-rate` runs, all passed): each replays to the PES 3-sigma and every seek's settling its
// live run measured, bit for bit. So the recordings stay what the law really did, and a change to
// the law or the replay shows here.
TEST(LiveGaps, TheRunsRecordedWithTheDemosSeekLawReplayToWhatTheyMeasuredLive) {
  for (int run = 4; run <= 6; ++run) {
    const std::string file =
        kRoot + "/data/live_skips/demo_seek_ieej_2026-12-16_run" + std::to_string(run) + ".json";
    const nlohmann::json live = nlohmann::json::parse(std::ifstream(file))["live"];
    const SimResult r = demo_seek_through(run, "");
    EXPECT_EQ(r.summary.as_json()["pes"]["total_3sigma"].get<double>(),
              live["pes_total_3sigma"].get<double>())
        << "run " << run;
    EXPECT_EQ(r.summary.as_json()["passed"], live["passed"]) << "run " << run;
    ASSERT_EQ(r.summary.as_json()["seeks"].size(), live["seeks"].size()) << "run " << run;
    for (size_t i = 0; i < live["seeks"].size(); ++i)
      EXPECT_EQ(r.summary.as_json()["seeks"][i]["settling_time_s"],
                live["seeks"][i]["settling_time_s"])
          << "run " << run << " seek " << i + 1;
  }
}

}  // namespace
}  // namespace hddservo::scenario
