// The scenario criteria of summary.json (monitor/summary.hpp: summarize): each criterion judged on
// its limit, one step inside and one step outside it, and the verdict table (`criteria[]`) and the
// failure texts (`failures[]`) agreeing in every case. The traces are built so that each measured
// value is exact in binary floating point (sample time 2^-10 s, PES values +-2^-5), so "exactly on
// the limit" is exact. Also: what the run was configured with comes back (RunInfo through the log's
// run_info event, the bounds and the write gate's threshold in summary.json), never a default.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include "common/format.hpp"
#include "monitor/summary.hpp"

namespace hddservo::monitor {
namespace {

constexpr double kT = 1.0 / 1024.0;  // [s], exact in binary

// A trace of n samples, every field at rest at `position`.
Trace rest_trace(int64_t n, double position) {
  Trace t;
  t.sample_time_s = kT;
  t.resize(static_cast<size_t>(n));
  for (size_t k = 0; k < t.size(); ++k) {
    t.measured[k] = t.true_position[k] = t.reference[k] = t.target[k] = position;
  }
  return t;
}

const nlohmann::json* criterion(const nlohmann::json& summary, const std::string& name) {
  for (const auto& c : summary["criteria"])
    if (c["name"] == name) return &c;
  return nullptr;
}

int failures_containing(const nlohmann::json& summary, const std::string& text) {
  int n = 0;
  for (const auto& f : summary["failures"])
    if (f.get<std::string>().find(text) != std::string::npos) ++n;
  return n;
}

// Two seeks: seek 1 (0 -> 100, start 0) leaves the band last at sample 49, so it settles in 50 T;
// seek 2 (100 -> 200, start 300) leaves it last at 329: 30 T. The slowest, 50 T, is what the
// criterion judges.
struct TwoSeeks {
  Trace trace = rest_trace(600, 0.0);
  std::vector<SeekRecord> seeks{{1, 0, 0.0, 100.0}, {2, 300, 100.0, 200.0}};
  TwoSeeks() {
    for (size_t k = 0; k < trace.size(); ++k) {
      const bool second = k >= 300;
      trace.target[k] = second ? 200.0 : 100.0;
      const bool outside = second ? k < 330 : k < 50;
      trace.true_position[k] = trace.measured[k] =
          outside ? trace.target[k] - 10.0 : trace.target[k];
    }
  }
};

RunInfo settle_info(double settle_time_max_s) {
  RunInfo info;
  info.settle_band = 0.5;
  info.settle_window_s =
      0.25;  // 256 samples: each seek's window ends at the next seek or 256 samples on
  info.criteria.settle_time_max_s = settle_time_max_s;
  return info;
}

TEST(SummaryCriteria, SettleTimeOnItsLimitPassesAndOneSampleUnderFailsWithTheSlowestSeekNamed) {
  const TwoSeeks run;
  const double slowest = 50.0 * kT;
  for (const double bound : {49.0 * kT, std::nextafter(slowest, 0.0), slowest,
                             std::nextafter(slowest, 1.0), 51.0 * kT}) {
    const nlohmann::json s = summarize(run.trace, run.seeks, {}, settle_info(bound));
    const bool should_pass = slowest <= bound;
    const nlohmann::json* c = criterion(s, "settle_time_max_s");
    ASSERT_NE(c, nullptr) << s.dump();
    EXPECT_EQ((*c)["bound"].get<double>(), bound) << "the configured bound, read back";
    EXPECT_EQ((*c)["measured"].get<double>(), slowest) << bound;
    EXPECT_EQ((*c)["passed"].get<bool>(), should_pass) << bound;
    EXPECT_EQ(s["passed"].get<bool>(), should_pass) << bound << ": " << s["failures"].dump();
    // The failure text agrees with the verdict: seek 1 named (50 T = 48.8281 ms), seek 2 (30 T)
    // never.
    EXPECT_EQ(failures_containing(s, "seek 1 settled in " + format_number(slowest * 1e3) + " ms"),
              should_pass ? 0 : 1)
        << bound << ": " << s["failures"].dump();
    EXPECT_EQ(failures_containing(s, "seek 2"), 0) << s["failures"].dump();
    EXPECT_EQ(s["seeks"][0]["settling_time_s"].get<double>(), slowest);
    EXPECT_EQ(s["seeks"][1]["settling_time_s"].get<double>(), 30.0 * kT);
  }
  // Between the two seeks' times: only seek 1 fails, and the bound it is held to is the configured
  // one.
  const nlohmann::json s = summarize(run.trace, run.seeks, {}, settle_info(40.0 * kT));
  EXPECT_FALSE((*criterion(s, "settle_time_max_s"))["passed"].get<bool>());
  ASSERT_EQ(s["failures"].size(), 1u) << s["failures"].dump();
  EXPECT_NE(s["failures"][0].get<std::string>().find(
                "more than the " + format_number(40.0 * kT * 1e3) + " ms allowed"),
            std::string::npos)
      << s["failures"].dump();
  // Without the criterion: no entry, no failure, however slow the seeks.
  RunInfo none = settle_info(0.0);
  none.criteria.settle_time_max_s.reset();
  const nlohmann::json n = summarize(run.trace, run.seeks, {}, none);
  EXPECT_EQ(criterion(n, "settle_time_max_s"), nullptr);
  EXPECT_TRUE(n["passed"].get<bool>()) << n["failures"].dump();
}

// Track following without seeks (one window: the whole trace): PES e_k = +a, -a alternating 100
// times each, then one 0, a = 2^-5. Mean 0 exactly; sample variance 200 a^2 / (201 - 1) = a^2, so 3
// sigma = 3 a = 0.09375 exactly.
TEST(SummaryCriteria, PesThreeSigmaOnItsLimitPassesAndOneUlpUnderFails) {
  constexpr double a = 1.0 / 32.0;
  Trace t = rest_trace(201, 1000.0);
  for (size_t k = 0; k < 200; ++k) t.measured[k] = 1000.0 + (k % 2 == 0 ? a : -a);
  const double three_sigma = 3.0 * a;
  for (const double bound : {0.999 * three_sigma, std::nextafter(three_sigma, 0.0), three_sigma,
                             std::nextafter(three_sigma, 1.0), 1.001 * three_sigma}) {
    RunInfo info;
    info.criteria.pes_3sigma_max = bound;
    const nlohmann::json s = summarize(t, {}, {}, info);
    const bool should_pass = three_sigma <= bound;
    EXPECT_EQ(s["pes"]["samples"], 201);
    EXPECT_EQ(s["pes"]["total_3sigma"].get<double>(), three_sigma);
    EXPECT_NEAR(s["pes"]["rms"].get<double>(), a * std::sqrt(200.0 / 201.0), 1e-15);
    const nlohmann::json* c = criterion(s, "pes_3sigma_max");
    ASSERT_NE(c, nullptr);
    EXPECT_EQ((*c)["bound"].get<double>(), bound);
    EXPECT_EQ((*c)["measured"].get<double>(), three_sigma);
    EXPECT_EQ((*c)["passed"].get<bool>(), should_pass) << bound;
    EXPECT_EQ(s["passed"].get<bool>(), should_pass) << bound << ": " << s["failures"].dump();
    EXPECT_EQ(failures_containing(
                  s, "PES 3-sigma " + format_number(three_sigma) + " track exceeds the bound"),
              should_pass ? 0 : 1)
        << bound << ": " << s["failures"].dump();
  }
  RunInfo info;
  info.criteria.pes_3sigma_max = 0.999 * three_sigma;
  const nlohmann::json s = summarize(t, {}, {}, info);
  EXPECT_NE(
      s["failures"][0].get<std::string>().find("the bound " + format_number(0.999 * three_sigma)),
      std::string::npos)
      << s["failures"].dump();
}

// The number that follows `lead` in the first failure text holding it (NaN if none).
double number_after(const nlohmann::json& summary, const std::string& lead) {
  for (const auto& f : summary["failures"]) {
    const std::string text = f.get<std::string>();
    const size_t at = text.find(lead);
    if (at != std::string::npos) return std::strtod(text.c_str() + at + lead.size(), nullptr);
  }
  return std::nan("");
}

// A bound in a failure text is the configured one, to the last bit: 0.1 + 1e-17 (= 0.1 + 1 ulp, 17
// significant digits) reads back as itself, not as 0.1, so a run just past a bound never reads
// "exceeds the bound" of a value it is under. PES 3 sigma (bound just under the measured 0.09375),
// settle time (the slowest seek 50 T against a bound 1 ulp under it, printed in ms) and the skipped
// fraction (in %).
TEST(SummaryCriteria, EveryBoundInAFailureReadsBackAsTheConfiguredValue) {
  const double needs_17_digits = 0.1 + 1e-17;
  ASSERT_NE(needs_17_digits, 0.1);
  ASSERT_NE(std::strtod(format_number(needs_17_digits).c_str(), nullptr), needs_17_digits)
      << "six digits do not tell";
  {
    constexpr double a = 1.0 / 32.0;
    Trace t = rest_trace(201, 1000.0);
    for (size_t k = 0; k < 200; ++k) t.measured[k] = 1000.0 + (k % 2 == 0 ? a : -a);
    for (const double bound :
         {std::nextafter(3.0 * a, 0.0), needs_17_digits * (3.0 * a / 0.1) * 0.5}) {
      RunInfo info;
      info.criteria.pes_3sigma_max = bound;
      const nlohmann::json s = summarize(t, {}, {}, info);
      ASSERT_FALSE(s["passed"].get<bool>());
      EXPECT_EQ(number_after(s, "exceeds the bound "), bound) << s["failures"].dump();
    }
  }
  {
    const TwoSeeks run;
    const double bound = std::nextafter(50.0 * kT, 0.0);
    const nlohmann::json s = summarize(run.trace, run.seeks, {}, settle_info(bound));
    ASSERT_FALSE(s["passed"].get<bool>());
    EXPECT_EQ(number_after(s, "ms, more than the "), bound * 1e3) << s["failures"].dump();
    EXPECT_NE(bound * 1e3, 50.0 * kT * 1e3);
  }
  {
    Trace t;
    t.sample_time_s = 1e-4;
    t.resize(1000);
    LoopTimingStats plant;
    plant.process = "plant";
    plant.overruns = 170;
    RunInfo info;
    info.criteria.skipped_samples_fraction_max = needs_17_digits;
    const nlohmann::json s = summarize(t, {}, {plant}, info);
    ASSERT_FALSE(s["passed"].get<bool>());
    EXPECT_EQ(number_after(s, "%), more than "), 100.0 * needs_17_digits) << s["failures"].dump();
  }
}

LoopTimingStats process(const std::string& name, int64_t misses, int64_t allocations = 0) {
  LoopTimingStats s;
  s.process = name;
  s.realtime = true;
  s.deadline_misses = misses;
  s.allocations = allocations;
  return s;
}

// The worst process is judged (plant 3, controller 4 .. 6 misses, limit 5), and named in the
// failure.
TEST(SummaryCriteria, DeadlineMissesOnTheLimitPassAndOneMoreFailsNamingTheProcess) {
  const Trace t = rest_trace(10, 0.0);
  for (const int64_t misses : {4, 5, 6}) {
    RunInfo info;
    info.criteria.deadline_misses_max = 5;
    const nlohmann::json s =
        summarize(t, {}, {process("plant", 3), process("controller", misses)}, info);
    const bool should_pass = misses <= 5;
    const nlohmann::json* c = criterion(s, "deadline_misses_max");
    ASSERT_NE(c, nullptr);
    EXPECT_EQ((*c)["bound"], 5);
    EXPECT_EQ((*c)["measured"], misses);
    EXPECT_EQ((*c)["passed"].get<bool>(), should_pass) << misses;
    EXPECT_EQ(s["passed"].get<bool>(), should_pass) << misses << ": " << s["failures"].dump();
    EXPECT_EQ(failures_containing(
                  s, "controller: " + std::to_string(misses) + " deadline misses, more than 5"),
              should_pass ? 0 : 1)
        << s["failures"].dump();
    EXPECT_EQ(failures_containing(s, "plant:"), 0) << s["failures"].dump();
    EXPECT_EQ(s["timing"]["controller"]["deadline_misses"], misses);
  }
  // The limit 0: one miss fails, none passes.
  RunInfo zero;
  zero.criteria.deadline_misses_max = 0;
  EXPECT_TRUE(summarize(t, {}, {process("plant", 0)}, zero)["passed"].get<bool>());
  const nlohmann::json one = summarize(t, {}, {process("plant", 1)}, zero);
  EXPECT_FALSE(one["passed"].get<bool>());
  EXPECT_FALSE((*criterion(one, "deadline_misses_max"))["passed"].get<bool>());
  // Without the criterion: misses are reported, never judged.
  const nlohmann::json free = summarize(t, {}, {process("plant", 1000)}, RunInfo{});
  EXPECT_EQ(criterion(free, "deadline_misses_max"), nullptr);
  EXPECT_TRUE(free["passed"].get<bool>()) << free["failures"].dump();
}

// Always judged: 0 heap allocations in the real-time loops passes, 1 fails, summed over the
// processes.
TEST(SummaryCriteria, AllocationsZeroPassAndOneFailsWithTheProcessNamed) {
  const Trace t = rest_trace(10, 0.0);
  const nlohmann::json clean =
      summarize(t, {}, {process("plant", 0, 0), process("controller", 0, 0)}, RunInfo{});
  EXPECT_TRUE((*criterion(clean, "rt_loop_allocations"))["passed"].get<bool>());
  EXPECT_EQ((*criterion(clean, "rt_loop_allocations"))["measured"], 0);
  EXPECT_TRUE(clean["passed"].get<bool>());
  const nlohmann::json one =
      summarize(t, {}, {process("plant", 0, 0), process("controller", 0, 1)}, RunInfo{});
  EXPECT_FALSE((*criterion(one, "rt_loop_allocations"))["passed"].get<bool>());
  EXPECT_EQ((*criterion(one, "rt_loop_allocations"))["measured"], 1);
  EXPECT_FALSE(one["passed"].get<bool>());
  EXPECT_EQ(failures_containing(one, "controller: 1 heap allocations in the real-time loop"), 1)
      << one["failures"].dump();
  const nlohmann::json both =
      summarize(t, {}, {process("plant", 0, 2), process("controller", 0, 3)}, RunInfo{});
  EXPECT_EQ((*criterion(both, "rt_loop_allocations"))["measured"], 5);
  EXPECT_EQ(both["failures"].size(), 2u);
  // A plugin law's allocations are the plugin's: the controller's failure names the law; a built-in
  // law and another process are named as before.
  RunInfo plugin;
  plugin.law = "plugin:libmine.so";
  const nlohmann::json named =
      summarize(t, {}, {process("plant", 0, 2), process("controller", 0, 3)}, plugin);
  EXPECT_EQ(
      failures_containing(
          named, "controller: 3 heap allocations in the real-time loop (law plugin:libmine.so)"),
      1)
      << named["failures"].dump();
  EXPECT_EQ(failures_containing(named, "plant: 2 heap allocations in the real-time loop"), 1);
  EXPECT_EQ(failures_containing(named, "plant: 2 heap allocations in the real-time loop (law"), 0);
}

// Every field of RunInfo, none at its default, comes back from the run_info event a replay reads.
TEST(SummaryCriteria, RunInfoComesBackFromItsJsonFieldForField) {
  RunInfo r;
  r.scenario = "s.yaml";
  r.mode = "launch";
  r.plant = "ieej";
  r.law = "two_dof";
  r.output_unit = "um";
  r.input_unit = "V";
  r.settle_band = 0.037;
  r.settle_window_s = 0.031;
  r.initial_position = -1234.5;
  r.time_scale = 0.25;
  r.criteria.settle_time_max_s = 0.0071;
  r.criteria.pes_3sigma_max = 0.43;
  r.criteria.deadline_misses_max = 17;
  r.sectors_per_revolution = 420;
  r.track_pitch = 0.254;
  r.write_fault_threshold = 0.061;
  r.write_reenable_samples = 9;
  const nlohmann::json j = run_info_to_json(r, 3.3e-5, 12345);
  EXPECT_EQ(j["sample_time_s"].get<double>(), 3.3e-5);
  EXPECT_EQ(j["expected_samples"], 12345);
  const RunInfo b = run_info_from_json(nlohmann::json::parse(j.dump()));
  EXPECT_EQ(b.scenario, r.scenario);
  EXPECT_EQ(b.mode, r.mode);
  EXPECT_EQ(b.plant, r.plant);
  EXPECT_EQ(b.law, r.law);
  EXPECT_EQ(b.output_unit, r.output_unit);
  EXPECT_EQ(b.input_unit, r.input_unit);
  EXPECT_EQ(b.settle_band, r.settle_band);
  EXPECT_EQ(b.settle_window_s, r.settle_window_s);
  EXPECT_EQ(b.initial_position, r.initial_position);
  EXPECT_EQ(b.time_scale, r.time_scale);
  EXPECT_EQ(b.criteria.settle_time_max_s, r.criteria.settle_time_max_s);
  EXPECT_EQ(b.criteria.pes_3sigma_max, r.criteria.pes_3sigma_max);
  EXPECT_EQ(b.criteria.deadline_misses_max, r.criteria.deadline_misses_max);
  EXPECT_EQ(b.sectors_per_revolution, r.sectors_per_revolution);
  EXPECT_EQ(b.track_pitch, r.track_pitch);
  EXPECT_EQ(b.write_fault_threshold, r.write_fault_threshold);
  EXPECT_EQ(b.write_reenable_samples, r.write_reenable_samples);
  // Criteria not set stay unset.
  const RunInfo bare = run_info_from_json(run_info_to_json(RunInfo{}, 1e-4, 1));
  EXPECT_FALSE(bare.criteria.settle_time_max_s.has_value());
  EXPECT_FALSE(bare.criteria.pes_3sigma_max.has_value());
  EXPECT_FALSE(bare.criteria.deadline_misses_max.has_value());
}

// The write gate as configured (threshold 2^-4, re-enable after 3 good samples), read back in
// summary.json, with |PES| exactly on the threshold a good sample and one ulp over it an off-track
// one:
//   PES  0 0 0 | t t | t+ | 0 0 0 | 0
//   k    0 1 2 | 3 4 | 5  | 6 7 8 | 9      written: 3, 4, 5 (over, while enabled), 9; inhibited
//   0-2, 6-8.
TEST(SummaryCriteria, TheWriteGateUsesTheConfiguredThresholdAndJudgesItsLimitAsOnTrack) {
  constexpr double th = 1.0 / 16.0;
  Trace t = rest_trace(10, 500.0);
  t.measured[3] = 500.0 + th;
  t.measured[4] = 500.0 - th;
  t.measured[5] = std::nextafter(500.0 + th, 1e9);
  RunInfo info;
  info.write_fault_threshold = th;
  info.write_reenable_samples = 3;
  const nlohmann::json s = summarize(t, {}, {}, info);
  const nlohmann::json& g = s["write_gate"];
  EXPECT_EQ(g["threshold"].get<double>(), th);
  EXPECT_EQ(g["reenable_samples"], 3);
  EXPECT_EQ(g["samples"], 10);
  EXPECT_EQ(g["over_threshold"], 1) << g.dump();
  EXPECT_EQ(g["writes_over_threshold"], 1) << g.dump();
  EXPECT_EQ(g["inhibited"], 6) << g.dump();
  EXPECT_DOUBLE_EQ(g["inhibit_ratio"].get<double>(), 0.6);
  // No threshold: no gate.
  EXPECT_TRUE(summarize(t, {}, {}, RunInfo{})["write_gate"].is_null());
}

// The safety report's two verdicts on their limits: 0 retracts and 0 crash-stop hits pass, 1 of
// either fails with its text (cause, the samples, parked or not; the number of hits).
TEST(SummaryCriteria, OneRetractOrOneCrashStopHitFailsAndNoneDoesNot) {
  auto with = [](const std::string& report) {
    Summary s;
    add_safety(s, nlohmann::json::parse(report));
    return s;
  };
  const nlohmann::json none = with(R"({"retracts": 0, "crash_stop_hits": 0})");
  EXPECT_TRUE(none["passed"].get<bool>());
  EXPECT_TRUE(none["failures"].empty());
  const nlohmann::json hit = with(R"({"retracts": 0, "crash_stop_hits": 1})");
  EXPECT_FALSE(hit["passed"].get<bool>());
  ASSERT_EQ(hit["failures"].size(), 1u);
  EXPECT_EQ(hit["failures"][0], "plant: the head struck a crash stop 1 times");
  const nlohmann::json retract =
      with(R"({"retracts": 1, "cause": "watchdog", "latched_seq": 77, "last_good_seq": 70,
      "parked": false, "parked_seq": null, "crash_stop_hits": 0})");
  EXPECT_FALSE(retract["passed"].get<bool>());
  ASSERT_EQ(retract["failures"].size(), 1u);
  EXPECT_EQ(retract["failures"][0],
            "plant: emergency retract (watchdog) latched at sample 77, no valid control since "
            "sample 70, not parked");
}

// Seeks as the reference stream shows them: each starts where the previous one was going (its
// target), the first at the run's initial position.
TEST(SummaryCriteria, EachSeekStartsFromThePreviousSeeksTarget) {
  Trace t = rest_trace(100, 5.0);
  for (size_t k = 10; k < 100; ++k) {
    t.seek_id[k] = k < 50 ? 1 : 2;
    t.target[k] = k < 50 ? 100.0 : 40.0;
  }
  const std::vector<SeekRecord> seeks = seeks_from_trace(t, 5.0);
  ASSERT_EQ(seeks.size(), 2u);
  EXPECT_EQ(seeks[0].id, 1);
  EXPECT_EQ(seeks[0].start_seq, 10);
  EXPECT_EQ(seeks[0].from, 5.0);
  EXPECT_EQ(seeks[0].target, 100.0);
  EXPECT_EQ(seeks[1].id, 2);
  EXPECT_EQ(seeks[1].start_seq, 50);
  EXPECT_EQ(seeks[1].from, 100.0);
  EXPECT_EQ(seeks[1].target, 40.0);
}

// Track following starts where a seek settled, judged within the settle window: a seek that leaves
// the band last at sample 14 (window 20 samples) follows from 15 to the end (85 samples of PES);
// one still outside it at sample 29 has not settled within its window and gives no following
// samples at all.
TEST(SummaryCriteria, OnlyASeekSettledWithinItsWindowStartsTrackFollowing) {
  for (const int64_t last_outside : {14, 29}) {
    Trace t = rest_trace(100, 100.0);
    for (int64_t k = 0; k <= last_outside; ++k)
      t.true_position[static_cast<size_t>(k)] = t.measured[static_cast<size_t>(k)] = 90.0;
    RunInfo info;
    info.settle_band = 0.5;
    info.settle_window_s = 20.0 * kT;
    const std::vector<SeekRecord> seeks{{1, 0, 0.0, 100.0}};
    const std::vector<double> pes = following_pes(t, seeks, info);
    const size_t expected = last_outside < 20 ? static_cast<size_t>(100 - last_outside - 1) : 0u;
    EXPECT_EQ(pes.size(), expected) << last_outside;
    EXPECT_EQ(summarize(t, seeks, {}, info)["pes"]["samples"], expected) << last_outside;
  }
}

// The benchmark's PES metrics start on a whole servo sector at or after the settling sample:
// settled at sample 13 with 8 sectors per revolution, the first sample is 16 (not 8, before the
// head settled).
TEST(SummaryCriteria, TheBenchmarkWindowStartsOnTheFirstSectorBoundaryAfterSettling) {
  Trace t = rest_trace(300, 100.0);
  for (size_t k = 0; k < 13; ++k) t.true_position[k] = t.measured[k] = 90.0;
  RunInfo info;
  info.settle_band = 0.5;
  info.settle_window_s = 0.25;
  info.sectors_per_revolution = 8;
  const nlohmann::json s = summarize(t, {{1, 0, 0.0, 100.0}}, {}, info);
  ASSERT_TRUE(s["pes"].contains("benchmark")) << s["pes"].dump();
  EXPECT_EQ(s["pes"]["benchmark"]["first_sample"], 16);
  EXPECT_EQ(s["pes"]["benchmark"]["end_sample"], 300);
}

}  // namespace
}  // namespace hddservo::monitor
