// An honest summary (monitor/trace_builder.hpp, monitor/summary.hpp): a lost truth batch never
// reads as position 0, gaps are listed by channel and seq, the monitor's own losses are their own
// key (never the plant's skipped_samples), a run that did not reach its last sample or whose plant
// never reported its stop does not pass, a safety report with a retract fails the run, and the
// write gate counts exactly.
#include <gtest/gtest.h>

#include <limits>

#include "common/write_gate.hpp"
#include "monitor/summary.hpp"
#include "monitor/trace_builder.hpp"

namespace hddservo::monitor {
namespace {

// A run of n samples at 1000 tracks: position, truth and control for every sample except those
// listed.
TraceBuilder run(int64_t n, int64_t received, const std::vector<int64_t>& no_truth,
                 const std::vector<int64_t>& no_position, int64_t plant_overruns) {
  TraceBuilder b(1e-4, n);
  auto in = [](const std::vector<int64_t>& v, int64_t k) {
    return std::find(v.begin(), v.end(), k) != v.end();
  };
  for (int64_t k = 0; k < received; ++k) {
    if (!in(no_position, k)) b.on_position(k, 1000.0 + 1e-3 * static_cast<double>(k));
    if (!in(no_truth, k) && !in(no_position, k)) b.on_truth(k, 1000.0, 0.0, 0.0, 0.0, false);
    b.on_control(k, 0.0, 1000.0, 0, false);
    b.on_reference(k, 1000.0, 1000.0, 0.0, false, 0);
  }
  LoopTimingStats plant;
  plant.process = "plant";
  plant.overruns = plant_overruns;
  b.on_timing(plant);
  return b;
}

TEST(HonestSummary, ALostTruthBatchIsAGapNotPositionZero) {
  std::vector<int64_t> batch;
  for (int64_t k = 25; k < 50; ++k) batch.push_back(k);  // one plant_truth_t of 25 samples lost
  const TraceBuilder b = run(100, 100, batch, {}, 0);
  const Trace t = b.finish();
  for (int64_t k = 25; k < 50; ++k)
    EXPECT_NEAR(t.true_position[static_cast<size_t>(k)], 1000.0, 0.1) << k;
  EXPECT_EQ(b.truth_lost(), 25);
  EXPECT_EQ(b.gaps()["truth"], nlohmann::json::parse("[[25, 25]]"));
  EXPECT_EQ(b.gaps()["position"], nlohmann::json::array());
  Summary s;
  add_completeness(s, b, {.plant_stopped = true, .source = "the log x.lcmlog"});
  EXPECT_TRUE(s["completed"].get<bool>());
  EXPECT_FALSE(s["log_complete"].get<bool>());
  EXPECT_FALSE(s["passed"].get<bool>());
  EXPECT_NE(s["failures"][0].get<std::string>().find("25 truth samples lost"), std::string::npos)
      << s.dump();
}

// Position messages lost at the monitor (its queue overflowed) whose samples came in the plant's
// truth batch: the batch's measured position stands in for each (plant_truth_t.measured_position),
// so nothing is lost and the run is whole, and the summary counts them
// (messages.positions_from_truth). A position message that comes after its truth (the intake
// drained the truth queue first) is no duplicate and no longer counted as taken from the truth; a
// NaN in the batch is a bad value and the sample stays lost.
TEST(HonestSummary, APositionLostAtTheMonitorIsTakenFromTheTruthBatchAndCounted) {
  TraceBuilder b(1e-4, 100);
  auto measured = [](int64_t k) { return 1000.0 + 1e-3 * static_cast<double>(k); };
  for (int64_t k = 0; k < 100; ++k) {
    if (k < 30 || k >= 40) b.on_position(k, measured(k));  // 30 .. 39 lost
    b.on_control(k, 0.0, 1000.0, 0, false);
    b.on_reference(k, 1000.0, 1000.0, 0.0, false, 0);
  }
  for (int64_t k = 0; k < 100; ++k) {
    const double y = k == 37 ? std::numeric_limits<double>::quiet_NaN() : measured(k);
    b.on_truth(k, 1000.0, 0.0, 0.0, 0.0, false, y);
  }
  b.on_position(35, measured(35));  // late, after its truth
  LoopTimingStats plant;
  plant.process = "plant";
  b.on_timing(plant);
  EXPECT_EQ(b.counts().positions_from_truth, 8) << "30 .. 39 but the late 35 and the NaN 37";
  EXPECT_EQ(b.counts().duplicates, 0);
  EXPECT_EQ(b.counts().bad_values, 1);
  const Trace t = b.finish();
  for (int64_t k : {30, 35, 36, 38, 39})
    EXPECT_EQ(t.measured[static_cast<size_t>(k)], measured(k)) << k;
  EXPECT_EQ(t.measured[37], measured(36)) << "the lost sample holds the last value";
  EXPECT_EQ(b.gaps()["position"], nlohmann::json::parse("[[37, 1]]"));
  Summary s;
  add_message_counts(s, b);
  EXPECT_EQ(s["messages"]["positions_from_truth"], 8);
  EXPECT_EQ(s["monitor_lost_samples"], 1);
  add_completeness(s, b, {.plant_stopped = true, .source = "the run"});
  EXPECT_FALSE(s["passed"].get<bool>()) << "37 is lost: its truth carried no position";
  EXPECT_NE(s["failures"][0].get<std::string>().find("1 position samples lost"), std::string::npos)
      << s.dump();

  // Controls too (plant_truth_t.answered): one lost at the monitor is taken from the batch, with
  // every field the trace keeps; one whose message comes after its truth is the message's, and no
  // duplicate.
  TraceBuilder c(1e-4, 20);
  for (int64_t k = 0; k < 20; ++k) {
    c.on_position(k, measured(k));
    if (k != 7 && k != 9) c.on_control(k, 0.1 * static_cast<double>(k), 500.0, 1, false);
    c.on_reference(k, 500.0, 500.0, 0.0, false, 0);
  }
  c.on_control_from_truth(7, 0.7, 500.0, 1, true);
  c.on_control_from_truth(9, 0.9, 500.0, 1, false);
  c.on_control_from_truth(8, 123.0, 0.0, 0, false);  // the message came: it stays the record
  c.on_control(9, 0.9, 500.0, 1, false);             // late, after its truth
  c.on_control_from_truth(std::numeric_limits<int64_t>::max(), 1.0, 0.0, 0, false);  // a rogue seq
  const Trace ct = c.finish();
  EXPECT_EQ(c.counts().controls_from_truth, 1);
  EXPECT_EQ(c.counts().duplicates, 0);
  EXPECT_EQ(c.counts().bad_values, 1);
  EXPECT_EQ(ct.u[7], 0.7);
  EXPECT_EQ(ct.saturated[7], 1);
  EXPECT_EQ(ct.mode[7], 1);
  EXPECT_EQ(ct.u[8], 0.8);
  EXPECT_EQ(c.gaps()["control"], nlohmann::json::array());

  // Every lost position in the batch: the run is whole and passes.
  TraceBuilder whole(1e-4, 50);
  for (int64_t k = 0; k < 50; ++k) {
    if (k % 7 != 3) whole.on_position(k, measured(k));
    whole.on_truth(k, 1000.0, 0.0, 0.0, 0.0, false, measured(k));
    whole.on_control(k, 0.0, 1000.0, 0, false);
    whole.on_reference(k, 1000.0, 1000.0, 0.0, false, 0);
  }
  whole.on_timing(plant);
  Summary w;
  add_completeness(w, whole, {.plant_stopped = true, .source = "the run"});
  EXPECT_TRUE(w["passed"].get<bool>()) << w.dump();
  EXPECT_TRUE(w["log_complete"].get<bool>());
  EXPECT_EQ(whole.counts().positions_from_truth, 7);
}

// A run with more gaps than summary.json lists: gaps has the first 1,000 runs, gap_runs counts them
// all.
TEST(HonestSummary, GapRunsCountEveryRunWhereGapsListTheFirstThousand) {
  std::vector<int64_t> every_third;
  for (int64_t k = 1; k < 4500; k += 3) every_third.push_back(k);  // 1,500 one-sample runs
  const TraceBuilder b = run(4500, 4500, {}, every_third, 0);
  Summary s;
  add_message_counts(s, b);
  ASSERT_EQ(s["gaps"]["position"].size(), 1000u);
  EXPECT_EQ(s["gaps"]["position"][999], nlohmann::json::parse("[2998, 1]"));
  EXPECT_EQ(s["gap_runs"]["position"], 1500);
  EXPECT_EQ(s["gap_runs"]["reference"], 0);
}

TEST(HonestSummary, TheMonitorsLossesAreTheirOwnKeyNotThePlantsSkippedSamples) {
  // The plant skipped 2 samples (its timing report says so); the monitor has 6 samples with no
  // position.
  const TraceBuilder b = run(100, 100, {}, {10, 11, 40, 41, 42, 43}, 2);
  Summary s;
  add_message_counts(s, b);
  EXPECT_EQ(s["skipped_samples"], 2);
  EXPECT_EQ(s["monitor_lost_samples"], 4);
  EXPECT_EQ(s["gaps"]["position"], nlohmann::json::parse("[[10, 2], [40, 4]]"));
  EXPECT_EQ(s["gap_runs"]["position"], 2);
  EXPECT_EQ(s["gap_runs"]["truth"], 2) << "no truth without a position either";
  EXPECT_EQ(s["gap_runs"]["control"], 0);
  add_completeness(s, b, {.plant_stopped = true, .source = "the run"});
  EXPECT_FALSE(s["passed"].get<bool>()) << "4 positions lost: the run's record is incomplete";
  EXPECT_EQ(s["samples_seen"], 94);
}

TEST(HonestSummary, ARunCutShortIsNotCompletedAndDoesNotPass) {
  const TraceBuilder b = run(75000, 19891, {}, {}, 0);
  Summary s;
  add_completeness(s, b, {.plant_stopped = false, .source = "the log half.lcmlog"});
  EXPECT_FALSE(s["completed"].get<bool>());
  EXPECT_FALSE(s["passed"].get<bool>());
  EXPECT_EQ(s["samples_expected"], 75000);
  EXPECT_EQ(s["samples_seen"], 19891);
  const std::string f = s["failures"].dump();
  EXPECT_NE(f.find("ends at sample 19890 of 75000"), std::string::npos) << f;
  EXPECT_NE(f.find("did not report a clean stop"), std::string::npos) << f;
  // A whole run passes this check.
  const TraceBuilder whole = run(500, 500, {}, {}, 0);
  Summary w;
  add_completeness(w, whole, {.plant_stopped = true, .source = "the run"});
  EXPECT_TRUE(w["passed"].get<bool>()) << w.dump();
  EXPECT_TRUE(w["completed"].get<bool>());
}

TEST(HonestSummary, ARetractInTheSafetyReportFailsTheRunNamingCauseAndSample) {
  Summary s;
  add_safety(s, nlohmann::json::parse(R"({"retracts": 1, "cause": "watchdog", "latched_seq": 4242,
      "last_good_seq": 4231, "parked": true, "parked_seq": 5300, "crash_stop_hits": 0})"));
  EXPECT_FALSE(s["passed"].get<bool>());
  const std::string f = s["failures"][0];
  EXPECT_NE(f.find("watchdog"), std::string::npos) << f;
  EXPECT_NE(f.find("4242"), std::string::npos) << f;
  EXPECT_EQ(s["safety"]["parked_seq"], 5300);
  Summary quiet;
  add_safety(quiet, nlohmann::json::parse(R"({"retracts": 0, "crash_stop_hits": 0})"));
  EXPECT_TRUE(quiet["passed"].get<bool>());
}

// The plant's report carries its emulator's stalls under "emulator" (plant/sample_clock.hpp): they
// are filed in summary.json's `plant` section, beside the plant's name, and not left under
// `safety`.
TEST(HonestSummary, TheEmulatorsStallsInThePlantsReportAreFiledUnderPlant) {
  Summary s;
  s.plant.emplace().name = "ieej_v1";
  add_safety(s, nlohmann::json::parse(
                    R"({"retracts": 0, "crash_stop_hits": 0, "emulator": {"emulator_stalls": 2,
      "emulator_stall_wall_s": 0.051, "emulator_stall_max_s": 0.05, "emulator_stall_longest": [{"seq": 4000, "wall_s": 0.05},
      {"seq": 12, "wall_s": 0.001}]}})"));
  EXPECT_TRUE(s["passed"].get<bool>());
  EXPECT_EQ(s["plant"]["name"], "ieej_v1");
  EXPECT_EQ(s["plant"]["emulator_stalls"], 2);
  EXPECT_DOUBLE_EQ(s["plant"]["emulator_stall_wall_s"].get<double>(), 0.051);
  EXPECT_DOUBLE_EQ(s["plant"]["emulator_stall_max_s"].get<double>(), 0.05);
  EXPECT_EQ(s["plant"]["emulator_stall_longest"][0]["seq"], 4000);
  EXPECT_FALSE(s["safety"].contains("emulator"));
  EXPECT_EQ(s["safety"]["retracts"], 0);
}

// summary.json's `rate`: a 26.4 kHz loop (T = 1/26400 s, time scale 1) whose plant published 52,800
// samples in 2.05 s of wall time, 0.05 s of it two emulator stalls: effective 52800 / 2.05 =
// 25756.1 Hz, 0.9756 of nominal (2 / 2.05), beside the controller misses and the stalls.
TEST(HonestSummary, TheRateIsThePlantsSamplesOverItsLoopsWallTimeBesideMissesAndStalls) {
  Summary s;
  s.plant.emplace().name = "ieej_v1";
  s.sample_time_s = 1.0 / 26400.0;
  s.time_scale = 1.0;
  s.control_misses = 7;
  add_safety(s, nlohmann::json::parse(
                    R"({"retracts": 0, "crash_stop_hits": 0, "emulator": {"emulator_stalls": 2,
      "emulator_stall_wall_s": 0.05, "emulator_stall_max_s": 0.04, "emulator_stall_longest": [],
      "loop_samples": 52800, "loop_wall_s": 2.05}})"));
  add_rate(s);
  const nlohmann::json r = s["rate"];
  EXPECT_NEAR(r["nominal_hz"].get<double>(), 26400.0, 1e-6);
  EXPECT_NEAR(r["effective_hz"].get<double>(), 52800.0 / 2.05, 1e-6);
  EXPECT_NEAR(r["effective_over_nominal"].get<double>(), 2.0 / 2.05, 1e-12);
  EXPECT_EQ(r["loop_samples"], 52800);
  EXPECT_EQ(r["control_misses"], 7);
  EXPECT_EQ(r["emulator_stalls"], 2);
  EXPECT_DOUBLE_EQ(r["emulator_stall_wall_s"].get<double>(), 0.05);
  // A time scale of 10 stretches the period: nominal 2640 Hz.
  Summary slow = s;
  slow.time_scale = 10.0;
  add_rate(slow);
  EXPECT_NEAR(slow["rate"]["nominal_hz"].get<double>(), 2640.0, 1e-9);
  // No plant report (the plant died): the rate is unknown, not 0.
  Summary none;
  none.sample_time_s = 1e-4;
  none.time_scale = 1.0;
  add_safety(none, nullptr);
  add_rate(none);
  EXPECT_TRUE(none["rate"]["effective_hz"].is_null());
  EXPECT_NEAR(none["rate"]["nominal_hz"].get<double>(), 1e4, 1e-9);
}

// The skipped-samples criterion (Criteria::skipped_samples_fraction_max, default 5 %): a run of
// 1,000 samples whose plant skipped 170 of them (17 %, a second's SIGSTOP of the plant) fails by
// the criterion's name with the count; 50 skipped (5 %) is at the bound and passes; the scenario's
// bound, when set, is the one judged.
TEST(HonestSummary, ARunWhosePlantSkippedMoreThanTheBoundFailsByName) {
  Trace t;
  t.sample_time_s = 1e-4;
  t.resize(1000);
  auto judged = [&](int64_t overruns, const RunInfo& info) {
    LoopTimingStats plant;
    plant.process = "plant";
    plant.overruns = overruns;
    const nlohmann::json s = summarize(t, {}, {plant}, info);
    for (const auto& c : s["criteria"])
      if (c["name"] == "skipped_samples_fraction_max") return std::make_pair(s, c);
    ADD_FAILURE() << "no skipped_samples_fraction_max criterion: " << s["criteria"].dump();
    return std::make_pair(s, nlohmann::json());
  };
  RunInfo info;
  info.mode = "launch";
  EXPECT_EQ(Criteria::kSkippedSamplesFractionMax, 0.05);
  const auto [stopped, criterion] = judged(170, info);
  EXPECT_FALSE(stopped["passed"].get<bool>());
  EXPECT_EQ(criterion["measured"].get<double>(), 0.17);
  EXPECT_EQ(criterion["bound"].get<double>(), 0.05);
  EXPECT_FALSE(criterion["passed"].get<bool>());
  const std::string f = stopped["failures"].dump();
  EXPECT_NE(f.find("skipped_samples_fraction_max: the plant skipped 170 of 1000 samples"),
            std::string::npos)
      << f;
  const auto [at_bound, at_bound_criterion] = judged(50, info);
  EXPECT_TRUE(at_bound["passed"].get<bool>()) << at_bound["failures"].dump();
  EXPECT_TRUE(at_bound_criterion["passed"].get<bool>());
  info.criteria.skipped_samples_fraction_max = 0.2;
  EXPECT_TRUE(judged(170, info).first["passed"].get<bool>());
  // The bound travels with the run's info (a replay judges by the launch's scenario).
  EXPECT_EQ(
      run_info_from_json(run_info_to_json(info, 1e-4, 1000)).criteria.skipped_samples_fraction_max,
      0.2);
}

// Without the plant's timing report nobody vouches for skipped samples: every missing position is
// the monitor's loss, and the run does not pass.
TEST(HonestSummary, WithoutThePlantsReportEveryMissingPositionIsLost) {
  TraceBuilder b(1e-4, 50);
  for (int64_t k = 0; k < 50; ++k) {
    if (k != 10 && k != 11 && k != 30) b.on_position(k, 1000.0);
    b.on_truth(k, 1000.0, 0.0, 0.0, 0.0, false);
    b.on_control(k, 0.0, 1000.0, 0, false);
    b.on_reference(k, 1000.0, 1000.0, 0.0, false, 0);
  }
  Summary s;
  add_message_counts(s, b);
  EXPECT_TRUE(s["skipped_samples"].is_null());
  EXPECT_EQ(s["monitor_lost_samples"], 3);
  add_completeness(s, b, {.plant_stopped = true, .source = "the run"});
  EXPECT_FALSE(s["log_complete"].get<bool>());
  EXPECT_FALSE(s["passed"].get<bool>());
  EXPECT_NE(s["failures"].dump().find("3 position samples lost"), std::string::npos) << s.dump();
}

TEST(WriteGate, InhibitsAboveTheThresholdAndReenablesAfterTheStatedGoodSamples) {
  WriteGate gate(0.15, 3);
  gate.restart();
  // PES:      good x3 (window start: inhibited until 3 good), good, 0.2 (written: the one-sample
  // latency),
  //           good x2 (still inhibited), good (re-enabled after it), good, -0.16 (written), NaN
  //           (inhibited).
  const double pes[] = {0.0, 0.1, -0.1, 0.05, 0.2, 0.0, 0.0, 0.0, 0.1, -0.16, std::nan("")};
  const bool written[] = {false, false, false, true, true, false, false, false, true, true, false};
  for (size_t k = 0; k < std::size(pes); ++k) EXPECT_EQ(gate.on_sample(pes[k]), written[k]) << k;
  const WriteGateCounts& c = gate.counts();
  EXPECT_EQ(c.samples, 11);
  EXPECT_EQ(c.inhibited, 7);
  EXPECT_EQ(c.over_threshold, 3);
  EXPECT_EQ(c.writes_over_threshold, 2);
  EXPECT_DOUBLE_EQ(c.inhibit_ratio(), 7.0 / 11.0);
}

TEST(WriteGate, TheSummaryRunsTheGateOverTheFollowingWindows) {
  // 200 following samples (no seek) with PES 0 except a 0.3-track spike at sample 100.
  Trace t;
  t.sample_time_s = 1e-4;
  t.resize(200);
  for (size_t k = 0; k < 200; ++k) t.measured[k] = t.true_position[k] = k == 100 ? 0.3 : 0.0;
  RunInfo info;
  info.write_fault_threshold = 0.15;
  info.write_reenable_samples = 5;
  const nlohmann::json g = write_gate_summary(t, {}, info).value();
  // Inhibited: the first 5 (window start) and the 5 good ones after the spike; the spike was
  // written.
  EXPECT_EQ(g["samples"], 200);
  EXPECT_EQ(g["inhibited"], 10);
  EXPECT_EQ(g["over_threshold"], 1);
  EXPECT_EQ(g["writes_over_threshold"], 1);
  EXPECT_DOUBLE_EQ(g["inhibit_ratio"].get<double>(), 10.0 / 200.0);
  info.write_fault_threshold = 0.0;
  EXPECT_FALSE(write_gate_summary(t, {}, info).has_value());
}

// A trace whose PES cannot be judged (a NaN in a following window: 3 sigma is NaN, and NaN > bound
// is false) must not give `criteria[pes_3sigma_max].passed` false with `failures` empty and
// `passed` true. Every criterion whose measured value is null, NaN or absent fails the run with its
// name in `failures`.
TEST(HonestSummary, ACriterionThatCannotBeEvaluatedFailsTheRunByName) {
  Trace t;
  t.sample_time_s = 1e-4;
  t.resize(200);
  for (size_t k = 0; k < t.size(); ++k) {
    t.true_position[k] = t.measured[k] = 1000.0 + (k % 2 == 0 ? 1e-3 : -1e-3);
    t.target[k] = t.reference[k] = 1000.0;
  }
  RunInfo info;
  info.initial_position = 1000.0;
  info.criteria.pes_3sigma_max = 0.1;
  const nlohmann::json clean = summarize(t, seeks_from_trace(t, 1000.0), {}, info);
  ASSERT_TRUE(clean["passed"].get<bool>()) << clean["failures"].dump();
  ASSERT_GT(clean["pes"]["samples"].get<int64_t>(), 100) << "the trace is track following";
  t.measured[150] = std::numeric_limits<double>::quiet_NaN();
  const nlohmann::json s = summarize(t, seeks_from_trace(t, 1000.0), {}, info);
  EXPECT_FALSE(s["passed"].get<bool>());
  const nlohmann::json& c = s["criteria"][0];
  EXPECT_EQ(c["name"], "pes_3sigma_max");
  EXPECT_TRUE(c["measured"].is_null());
  EXPECT_FALSE(c["passed"].get<bool>());
  ASSERT_EQ(s["failures"].size(), 1u) << s["failures"].dump();
  EXPECT_NE(s["failures"][0].get<std::string>().find("pes_3sigma_max"), std::string::npos)
      << s["failures"].dump();
  // A seek that never settles leaves settle_time_max_s with nothing to measure: it fails by name
  // too.
  Trace seek = t;
  seek.measured[150] = 1000.0;
  for (size_t k = 100; k < seek.size(); ++k) {
    seek.target[k] = 1010.0;
    seek.seek_id[k] = 1;
  }
  RunInfo settle = info;
  settle.criteria.pes_3sigma_max.reset();
  settle.criteria.settle_time_max_s = 1e-3;
  const nlohmann::json u = summarize(seek, seeks_from_trace(seek, 1000.0), {}, settle);
  EXPECT_FALSE(u["passed"].get<bool>());
  EXPECT_NE(u["failures"].dump().find("settle_time_max_s cannot be evaluated"), std::string::npos)
      << u["failures"].dump();
}

// NaN positions never enter the trace: a rogue NaN for sample k that comes before the plant's own
// position would take the sample, and the real one be dropped as a duplicate (PES 3 sigma null). It
// is counted by cause (non_finite_positions, within bad_values) and the sample stays open.
TEST(HonestSummary, ANonFinitePositionIsCountedAndKeptOutOfTheTrace) {
  TraceBuilder b(1e-4, 10);
  const double nan = std::numeric_limits<double>::quiet_NaN(),
               inf = std::numeric_limits<double>::infinity();
  b.on_position(3, nan);
  b.on_position(4, -inf);
  for (int64_t k = 0; k < 10; ++k) b.on_position(k, 1000.0 + static_cast<double>(k));
  b.on_truth(5, nan, 0.0, 0.0, 0.0, false);
  b.on_truth(5, 1000.0, 0.0, 0.0, 0.0, false);
  const Trace t = b.finish();
  EXPECT_EQ(t.measured[3], 1003.0);
  EXPECT_EQ(t.measured[4], 1004.0);
  EXPECT_EQ(t.true_position[5], 1000.0);
  EXPECT_EQ(b.counts().duplicates, 0);
  EXPECT_EQ(b.counts().non_finite_positions, 2);
  EXPECT_EQ(b.counts().non_finite_truths, 1);
  EXPECT_EQ(b.counts().bad_values, 3);
  EXPECT_EQ(b.counts().positions, 12);
  Summary s;
  add_message_counts(s, b);
  EXPECT_EQ(s["messages"]["non_finite_positions"], 2);
  EXPECT_EQ(s["messages"]["non_finite_truths"], 1);
}

}  // namespace
}  // namespace hddservo::monitor
