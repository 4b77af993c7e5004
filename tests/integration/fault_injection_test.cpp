// `servo stress --fault` in real launches (README, "Fault injection"): each fault's
// injected counts (summary.json's faults.injected, from the injector itself) equal what the
// receivers counted by cause (faults.observed: the plant's and the controller's nodes, the
// monitor's messages), exactly; the run's log holds everything the monitor received (a replay of
// run.lcmlog counts the same messages); process faults are named in the verdict. Only quantities
// that do not depend on timing are compared exactly (which samples are faulted is decided per seq
// from the seed); deadline misses and the VM's own skipped samples are never asserted. Launched
// like safety_test.cpp: the demo scenario for 1.5 s, under tools/netns_run, one at a time
// (RUN_SERIAL).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "common/write_gate.hpp"
#include "run_support.hpp"

namespace {

using namespace hddservo::integration;

namespace fs = std::filesystem;
using nlohmann::json;

struct Launch {
  int status = -1;
  json summary;
  std::string dir, output;
};

Launch launch(const std::string& name, const std::vector<std::string>& faults,
              const std::string& extra = "") {
  Launch r;
  r.dir = std::string(HDD_BINARY_DIR) + "/test_out/inject_" + name;
  fs::remove_all(r.dir);
  fs::create_directories(r.dir);
  std::string cmd = kSrc + "/tools/netns_run " + kBin + "/hddservo_launch " + kSrc +
                    "/config/scenarios/demo.yaml --quiet --no-report --duration 1.5 --out " +
                    r.dir + " " + extra;
  for (const auto& f : faults) cmd += " --fault " + f;
  const int rc = std::system((cmd + " >" + r.dir + "/launch.txt 2>&1").c_str());
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.summary = read_json(r.dir + "/summary.json");
  r.output = slurp(r.dir + "/launch.txt");
  return r;
}

// The injector's report in faults.injected: `injector` with `key` equal to `value` (e.g. channel).
json injected(const json& s, const std::string& injector, const std::string& key = "",
              const std::string& value = "") {
  for (const auto& j : s["faults"]["injected"])
    if (j["injector"] == injector && (key.empty() || (j.contains(key) && j[key] == value)))
      return j;
  return nullptr;
}

int64_t n(const json& j, const char* key) { return j.at(key).get<int64_t>(); }

// Nothing the monitor received is missing from run.lcmlog: `servo replay` of the log counts the
// same messages on every channel, by kind (duplicates, out of order, bad values, out of run,
// undecodable).
void expect_log_holds_every_message(const Launch& r) {
  const std::string rdir = r.dir + "/replay";
  const int rc =
      std::system((kBin + "/hddservo_replay " + r.dir + "/run.lcmlog --no-report --out " + rdir +
                   " >" + r.dir + "/replay.txt 2>&1")
                      .c_str());
  (void)rc;  // a failed run replays to a failed verdict: the counts are what is compared
  const json replayed = read_json(rdir + "/summary.json");
  ASSERT_TRUE(replayed.is_object()) << slurp(r.dir + "/replay.txt");
  for (const char* key :
       {"positions", "controls", "references", "truths", "duplicates", "out_of_order", "bad_values",
        "non_finite_positions", "non_finite_truths", "out_of_run", "unknown", "bad_key"})
    EXPECT_EQ(replayed["messages"][key], r.summary["messages"][key]) << key;
}

// The fault stage and the injectors allocate nothing in the loops (alloc_counter, per loop thread).
void expect_loops_allocate_nothing(const json& s) {
  for (const char* p : {"plant", "controller", "refgen"})
    EXPECT_EQ(s["timing"][p]["allocations"], 0) << p;
}

// The head never leaves the stroke (the demo plant's crash stops at -1000 and 101000 tracks).
// Whether the watchdog latched a retract is not asserted: a VM stall of the control path past its 5
// ms does that whatever fault is injected (it is a deadline miss), and the counts above stay exact
// either way.
void expect_head_on_the_stroke(const json& s) {
  ASSERT_TRUE(s["safety"].is_object()) << s.dump();
  EXPECT_GE(s["safety"]["min_position"].get<double>(), -1000.0);
  EXPECT_LE(s["safety"]["max_position"].get<double>(), 101000.0);
}

TEST(FaultInjection, DuplicatesOnEachChannelAreCountedOnceEachByTheirReceivers) {
  const Launch r =
      launch("fault_dup", {"dup:position:0.01", "dup:control:0.01", "dup:reference:0.05"});
  ASSERT_TRUE(r.summary.is_object() && r.summary.contains("faults")) << r.output;
  const json pos = injected(r.summary, "plant", "channel", "position");
  const json ctl = injected(r.summary, "controller", "channel", "control");
  const json ref = injected(r.summary, "refgen", "channel", "reference");
  ASSERT_FALSE(pos.is_null() || ctl.is_null() || ref.is_null()) << r.summary["faults"].dump();
  const json& obs = r.summary["faults"]["observed"];
  // About 1 % of 7,500 samples: a run that faulted nothing would prove nothing.
  EXPECT_GT(n(pos, "duplicated"), 20);
  EXPECT_GT(n(ctl, "duplicated"), 20);
  EXPECT_GT(n(ref, "duplicated_samples"), 0);
  EXPECT_EQ(n(obs["plant"], "duplicates"), n(ctl, "duplicated"));
  EXPECT_EQ(n(obs["plant"], "out_of_order"), 0);
  EXPECT_EQ(n(obs["controller"], "position_old"), n(pos, "duplicated"));
  EXPECT_EQ(n(obs["monitor"]["messages"], "duplicates"),
            n(pos, "duplicated") + n(ctl, "duplicated") + n(ref, "duplicated_samples"));
  // The positions the plant sent (its stage's "messages": every tick but the older ones of a run of
  // controller misses, which go in the truth only), each duplicate once more.
  EXPECT_EQ(n(obs["monitor"]["messages"], "positions"), n(pos, "messages") + n(pos, "duplicated"));
  EXPECT_EQ(n(obs["monitor"]["messages"], "controls"),
            n(obs["controller"], "answered") + n(ctl, "duplicated"));
  EXPECT_EQ(n(pos, "published"), n(pos, "messages") + n(pos, "duplicated"));
  EXPECT_EQ(n(r.summary, "monitor_lost_samples"), 0);
  expect_loops_allocate_nothing(r.summary);
  expect_log_holds_every_message(r);
}

TEST(FaultInjection, ReorderedMessagesAreCountedOutOfOrderByTheirReceivers) {
  const Launch r = launch(
      "fault_reorder", {"reorder:position:0.01", "reorder:control:0.01", "reorder:reference:0.05"});
  ASSERT_TRUE(r.summary.is_object() && r.summary.contains("faults")) << r.output;
  const json pos = injected(r.summary, "plant", "channel", "position");
  const json ctl = injected(r.summary, "controller", "channel", "control");
  const json ref = injected(r.summary, "refgen", "channel", "reference");
  ASSERT_FALSE(pos.is_null() || ctl.is_null() || ref.is_null()) << r.summary["faults"].dump();
  const json& obs = r.summary["faults"]["observed"];
  EXPECT_GT(n(pos, "reordered"), 20);
  EXPECT_GT(n(ctl, "reordered"), 20);
  EXPECT_GT(n(ref, "reordered_samples"), 0);
  // A swapped control arrives after a newer one: out of order at the plant, never a duplicate.
  EXPECT_EQ(n(obs["plant"], "out_of_order"), n(ctl, "reordered"));
  EXPECT_EQ(n(obs["plant"], "duplicates"), 0);
  // A swapped position y_k reaches the controller after y_{k+1}: an old position, refused.
  EXPECT_EQ(n(obs["controller"], "position_old"), n(pos, "reordered"));
  EXPECT_EQ(n(obs["monitor"]["messages"], "out_of_order"),
            n(pos, "reordered") + n(ctl, "reordered") + n(ref, "reordered_samples"));
  EXPECT_EQ(n(obs["monitor"]["messages"], "duplicates"), 0);
  EXPECT_EQ(n(r.summary, "monitor_lost_samples"), 0);
  expect_head_on_the_stroke(r.summary);
  expect_loops_allocate_nothing(r.summary);
  expect_log_holds_every_message(r);
}

// A dropped position never reached the controller, but the plant's truth batch carries what it
// measured (plant_truth_t.measured_position): the monitor takes each one from there and counts it,
// so the record is whole; a dropped control never reached the plant either, so no truth batch has
// it: it is a gap in the controls and the plant's deadline miss.
TEST(FaultInjection, DroppedPositionsComeFromTheTruthBatchesAndEachOneIsCounted) {
  const Launch r =
      launch("fault_drop", {"drop:position:0.01", "drop:control:0.01", "drop:reference:0.05"});
  ASSERT_TRUE(r.summary.is_object() && r.summary.contains("faults")) << r.output;
  const json pos = injected(r.summary, "plant", "channel", "position");
  const json ctl = injected(r.summary, "controller", "channel", "control");
  const json ref = injected(r.summary, "refgen", "channel", "reference");
  ASSERT_FALSE(pos.is_null() || ctl.is_null() || ref.is_null()) << r.summary["faults"].dump();
  const json& obs = r.summary["faults"]["observed"];
  EXPECT_GT(n(pos, "dropped"), 20);
  EXPECT_GT(n(ctl, "dropped"), 20);
  EXPECT_GT(n(ref, "dropped_samples"), 0);
  // Exactly the dropped positions came from the truth batches; the monitor lost none, and its only
  // position gaps are the plant's own skipped samples.
  // (and the ticks sent in the truth only: the older ticks of a run of controller misses).
  EXPECT_EQ(n(r.summary["messages"], "positions_from_truth"),
            n(pos, "dropped") + (n(obs["plant"], "ticks") - n(pos, "messages")));
  EXPECT_EQ(n(r.summary, "monitor_lost_samples"), 0);
  EXPECT_EQ(n(obs["monitor"]["gap_samples"], "position"), n(r.summary, "skipped_samples"));
  EXPECT_EQ(n(obs["monitor"]["gap_samples"], "reference"), n(ref, "dropped_samples"));
  EXPECT_EQ(n(obs["monitor"]["messages"], "positions"), n(pos, "messages") - n(pos, "dropped"));
  EXPECT_EQ(n(obs["monitor"]["messages"], "controls"),
            n(obs["controller"], "answered") - n(ctl, "dropped"));
  EXPECT_EQ(n(r.summary["messages"], "controls_from_truth"), 0)
      << "no dropped control reached the plant";
  EXPECT_TRUE(r.summary["log_complete"].get<bool>()) << r.summary["failures"].dump();
  EXPECT_EQ(r.summary["failures"].dump().find("samples lost"), std::string::npos)
      << r.summary["failures"].dump();
  expect_head_on_the_stroke(r.summary);
  expect_loops_allocate_nothing(r.summary);
  expect_log_holds_every_message(r);
}

TEST(FaultInjection, NanAndFarFutureControlsAreRefusedByThePlantOneForOne) {
  const Launch r =
      launch("fault_nan_future", {"nan-control:every=500", "future-control:every=700"});
  ASSERT_TRUE(r.summary.is_object() && r.summary.contains("faults")) << r.output;
  json inj = nullptr;
  for (const auto& j : r.summary["faults"]["injected"])
    if (j.contains("nan_controls")) inj = j;
  ASSERT_FALSE(inj.is_null()) << r.summary["faults"].dump();
  const json& obs = r.summary["faults"]["observed"];
  // Multiples of 500 in 1 .. 7497: 14, of 700: 10, of both (3500, 7000): 2, NaN wins there; a
  // multiple whose position was superseded after a stall is never answered, so at most these.
  EXPECT_LE(n(inj, "nan_controls"), 14);
  EXPECT_GE(n(inj, "nan_controls"), 10);
  EXPECT_LE(n(inj, "future_controls"), 8);
  EXPECT_GE(n(inj, "future_controls"), 5);
  EXPECT_EQ(n(obs["plant"], "not_finite"), n(inj, "nan_controls"));
  EXPECT_EQ(n(obs["plant"], "future"), n(inj, "future_controls"));
  EXPECT_EQ(n(obs["monitor"]["messages"], "bad_values"), n(inj, "nan_controls"));
  EXPECT_EQ(n(obs["monitor"]["messages"], "out_of_run"), n(inj, "future_controls"));
  expect_head_on_the_stroke(r.summary);
  expect_loops_allocate_nothing(r.summary);
  expect_log_holds_every_message(r);
}

// `@0.6`: the rogue waits for the plant's sample 3,000 (0.6 s at the demo's 5 kHz) and starts at
// the first position it sees from then on, within the run's 7,500 samples (it sent all its
// messages). How soon after 3,000 it sees one is the scheduler's (a loaded machine delays the
// rogue's wake-up), so it is not bounded.
void expect_started_from_0_6_s(const json& rogue) {
  EXPECT_EQ(n(rogue, "from_sample"), 3000);
  EXPECT_GE(n(rogue, "started_at_sample"), 3000) << "never before 0.6 s";
  EXPECT_LT(n(rogue, "started_at_sample"), 7500) << "inside the run";
}

TEST(FaultInjection, ARoguePublisherInTheLaunchIsRefusedByThePlantMessageForMessage) {
  const Launch r = launch("fault_rogue", {"rogue:control:count=99@0.6"});
  ASSERT_TRUE(r.summary.is_object() && r.summary.contains("faults")) << r.output;
  const json rogue = injected(r.summary, "rogue");
  ASSERT_FALSE(rogue.is_null()) << r.summary["faults"].dump() << slurp(r.dir + "/rogue.log");
  EXPECT_EQ(n(rogue, "sent"), 99);
  EXPECT_EQ(n(rogue, "failed"), 0);
  EXPECT_EQ(n(rogue, "wrong_sender"), 33);
  EXPECT_EQ(n(rogue, "bad_size"), 33);
  EXPECT_EQ(n(rogue, "garbage"), 33);
  expect_started_from_0_6_s(rogue);
  const json& obs = r.summary["faults"]["observed"];
  EXPECT_EQ(n(obs["plant"], "wrong_sender"), 33);
  EXPECT_EQ(n(obs["plant"], "bad_size"), 33);
  EXPECT_EQ(n(obs["plant"], "wrong_type"), 33);
  EXPECT_EQ(n(obs["monitor"]["messages"], "unknown"), 33);
  // The rogue runs outside the launch's key (common/launch_key.hpp): the monitor refuses its 66
  // well-formed controls by key, before their seqs past the run could count.
  EXPECT_EQ(n(obs["monitor"]["messages"], "bad_key"), 66);
  EXPECT_EQ(n(obs["monitor"]["messages"], "out_of_run"), 0);
  expect_head_on_the_stroke(r.summary);
  expect_loops_allocate_nothing(r.summary);
  expect_log_holds_every_message(r);
}

// Over LCM (realtime.transport lcm): the rogue publishes into the launch's network namespace, and
// the fault stage sits on the LCM transport the same way.
TEST(FaultInjection, OverLcmTheRogueAndTheFaultStageAreCountedTheSame) {
  const Launch r = launch(
      "fault_lcm", {"rogue:control:count=99@0.6", "dup:control:0.01", "reorder:position:0.01"},
      "--transport lcm");
  ASSERT_TRUE(r.summary.is_object() && r.summary.contains("faults")) << r.output;
  const json rogue = injected(r.summary, "rogue");
  const json pos = injected(r.summary, "plant", "channel", "position");
  const json ctl = injected(r.summary, "controller", "channel", "control");
  ASSERT_FALSE(rogue.is_null() || pos.is_null() || ctl.is_null()) << r.summary["faults"].dump();
  EXPECT_EQ(n(rogue, "sent"), 99);
  const json& obs = r.summary["faults"]["observed"];
  EXPECT_EQ(n(obs["plant"], "wrong_sender"), n(rogue, "wrong_sender"));
  EXPECT_EQ(n(obs["plant"], "bad_size"), n(rogue, "bad_size"));
  EXPECT_EQ(n(obs["plant"], "wrong_type"), n(rogue, "garbage"));
  expect_started_from_0_6_s(rogue);
  EXPECT_GT(n(ctl, "duplicated"), 20);
  EXPECT_GT(n(pos, "reordered"), 20);
  EXPECT_EQ(n(obs["plant"], "duplicates"), n(ctl, "duplicated"));
  EXPECT_EQ(n(obs["controller"], "position_old"), n(pos, "reordered"));
  // The monitor is not compared here: over LCM it is a UDP receiver at low priority, and what a
  // loaded machine makes it lose (monitor_lost_samples) is timing; the log still holds all it
  // received.
  expect_head_on_the_stroke(r.summary);
  expect_loops_allocate_nothing(r.summary);
  expect_log_holds_every_message(r);
}

// Hostile publishers (README, "Fault injection"), 50 messages each from 0.6 s.
// A rogue NaN position for the sample after the newest, ahead of the plant's own: the controller
// refuses each as non-finite, the monitor counts each by cause and keeps it out of the trace, so
// the plant's own position for that sample is taken (no duplicate) and the PES stays a number. A
// NaN that took the sample would give PES 3 sigma null, `criteria[pes_3sigma_max].passed` false,
// and yet `passed` true.
TEST(FaultInjection, RogueNanPositionsAreCountedByCauseAndKeptOutOfTheTrace) {
  const Launch r = launch("fault_rogue_nan_position", {"rogue:position:count=50:kind=nan@0.6"});
  ASSERT_TRUE(r.summary.is_object() && r.summary.contains("faults")) << r.output;
  const json rogue = injected(r.summary, "rogue");
  ASSERT_FALSE(rogue.is_null()) << r.summary["faults"].dump() << slurp(r.dir + "/rogue.log");
  EXPECT_EQ(rogue["kind"], "nan-position");
  EXPECT_EQ(n(rogue, "sent"), 50);
  EXPECT_EQ(n(rogue, "failed"), 0);
  const json& obs = r.summary["faults"]["observed"];
  EXPECT_EQ(n(obs["controller"], "position_not_finite"), 50);
  EXPECT_EQ(n(obs["monitor"]["messages"], "non_finite_positions"), 50);
  EXPECT_EQ(n(obs["monitor"]["messages"], "bad_values"), 50);
  EXPECT_EQ(n(obs["monitor"]["messages"], "duplicates"), 0)
      << "the plant's own position is no duplicate of a NaN";
  // Every tick's sample reaches the monitor once: as a position, or (the older ticks of a run of
  // missed ticks, where only the newest is sent) from the truth batch; the rogues' 50 come on top.
  EXPECT_EQ(n(obs["monitor"]["messages"], "positions") +
                n(obs["monitor"]["messages"], "positions_from_truth"),
            n(obs["plant"], "ticks") + 50);
  for (const auto& c : r.summary["criteria"])
    EXPECT_TRUE(c["measured"].is_number()) << c.dump() << " " << r.summary["failures"].dump();
  EXPECT_TRUE(r.summary["pes"]["total_3sigma"].is_number())
      << r.summary["pes"].dump();  // a NaN is written as null
  expect_head_on_the_stroke(r.summary);
  expect_loops_allocate_nothing(r.summary);
  expect_log_holds_every_message(r);
}

// The 86-byte control declaring n_ahead_values = -1, decoded as it is, kills the monitor (over shm
// in vector::_M_default_append, over LCM by liblcm's ringbuffer assertion): no summary, no safety
// record, and `servo replay` of the log dies too. Each is a message of no type: the plant counts
// wrong_type, the monitor unknown, and the replay the same.
void expect_negative_counts_refused(const Launch& r, bool monitor_exact) {
  ASSERT_TRUE(r.summary.is_object() && r.summary.contains("faults")) << r.output;
  EXPECT_EQ(r.summary["failures"].dump().find("no summary from the monitor"), std::string::npos)
      << r.summary["failures"].dump();
  EXPECT_TRUE(r.summary["safety"].is_object()) << r.summary.dump();
  const json rogue = injected(r.summary, "rogue");
  ASSERT_FALSE(rogue.is_null()) << r.summary["faults"].dump() << slurp(r.dir + "/rogue.log");
  EXPECT_EQ(rogue["kind"], "negative-count");
  EXPECT_EQ(n(rogue, "sent"), 50);
  const json& obs = r.summary["faults"]["observed"];
  EXPECT_EQ(n(obs["plant"], "wrong_type"), 50);
  EXPECT_EQ(n(obs["plant"], "bad_size"), 0);
  if (monitor_exact) {
    EXPECT_EQ(n(obs["monitor"]["messages"], "unknown"), 50);
  }
  expect_head_on_the_stroke(r.summary);
  expect_loops_allocate_nothing(r.summary);
  expect_log_holds_every_message(r);
}
TEST(FaultInjection, ControlsDeclaringANegativePredictionCountAreMessagesOfNoType) {
  expect_negative_counts_refused(
      launch("fault_rogue_negative", {"rogue:control:count=50:kind=negative-count@0.6"}), true);
}
// Over LCM the monitor is a UDP receiver at low priority (what it loses is timing, as in the LCM
// test above): its count is not compared, its survival and the log's agreement with it are.
TEST(FaultInjection, OverLcmControlsDeclaringANegativePredictionCountLeaveTheMonitorRunning) {
  expect_negative_counts_refused(
      launch("fault_rogue_negative_lcm", {"rogue:control:count=50:kind=negative-count@0.6"},
             "--transport lcm"),
      false);
}

// A far-future control with no predictions, from the controller's sender id: the plant decodes into
// the message that held the last honest control (8 predictions), and LCM's decoder keeps an array
// whose count is 0, so decoded into that message it would count as bad_size. Decoded into cleared
// arrays, it is what it is: future.
TEST(FaultInjection, AFarFutureControlWithNoPredictionsIsCountedFuture) {
  const Launch r =
      launch("fault_rogue_future", {"rogue:control:count=50:kind=future-no-ahead@0.6"});
  ASSERT_TRUE(r.summary.is_object() && r.summary.contains("faults")) << r.output;
  const json rogue = injected(r.summary, "rogue");
  ASSERT_FALSE(rogue.is_null()) << r.summary["faults"].dump() << slurp(r.dir + "/rogue.log");
  EXPECT_EQ(rogue["kind"], "future-no-ahead");
  EXPECT_EQ(n(rogue, "sent"), 50);
  const json& obs = r.summary["faults"]["observed"];
  EXPECT_EQ(n(obs["plant"], "future"), 50);
  EXPECT_EQ(n(obs["plant"], "bad_size"), 0);
  EXPECT_EQ(n(obs["monitor"]["messages"], "out_of_run"), 50);
  expect_head_on_the_stroke(r.summary);
  expect_loops_allocate_nothing(r.summary);
  expect_log_holds_every_message(r);
}

// The trace the monitor wrote (trace.csv: seq, t_s, measured, true_position, reference, target,
// ...).
struct TraceRow {
  double measured, truth, target;
};
std::vector<TraceRow> read_trace(const std::string& path) {
  std::vector<TraceRow> rows;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (f.size() < 6) continue;
    rows.push_back({std::stod(f[2]), std::stod(f[3]), std::stod(f[5])});
  }
  return rows;
}

// A rogue on the position channel (`rogue:position:count=50@0.6`): well-formed positions with the
// plant's sender id and the next seq, 50 tracks off, each put out as soon as the real position
// before it arrives, racing the real one (a spoof that, taken, drives the head to 1241). The rogue
// does not have the launch's key (common/launch_key.hpp), so the controller, the refgen and the
// monitor refuse every one as bad_key; the head stays on its track: the monitor's true position
// never leaves the target by more than a track from the rogue's start to the run's end. A control
// path stalled past the plant's 5 ms watchdog (a loaded machine: timing, not the rogue) latches a
// retract that carries the head off its track to the ramp: then the latch must be the watchdog's
// and the head is judged up to the last sample a valid control covered, which must still hold every
// spoofed sample (the rogue's start plus its 50 spoofs).
TEST(FaultInjection, SpoofedPositionsWithTheRightSenderAndSeqAreRefusedByTheLaunchKey) {
  const Launch r = launch("fault_rogue_position", {"rogue:position:count=50@0.6"});
  ASSERT_TRUE(r.summary.is_object() && r.summary.contains("faults")) << r.output;
  const json rogue = injected(r.summary, "rogue");
  ASSERT_FALSE(rogue.is_null()) << r.summary["faults"].dump() << slurp(r.dir + "/rogue.log");
  EXPECT_EQ(n(rogue, "spoofed_positions"), 50);
  EXPECT_EQ(n(rogue, "failed"), 0);
  const json& obs = r.summary["faults"]["observed"];
  EXPECT_EQ(n(obs["controller"], "position_bad_key"), 50);
  EXPECT_EQ(n(obs["controller"], "position_implausible"), 0)
      << "refused by key before any other check";
  EXPECT_EQ(n(obs["monitor"]["messages"], "bad_key"), 50);
  const std::vector<TraceRow> rows = read_trace(r.dir + "/trace.csv");
  ASSERT_GT(rows.size(), 3500u);
  const json& safety = r.summary["safety"];
  size_t judged_end = rows.size();
  if (n(safety, "retracts") > 0) {
    EXPECT_EQ(safety["cause"], "watchdog") << safety.dump();
    judged_end = std::min(judged_end, static_cast<size_t>(n(safety, "last_good_seq")) + 1);
  }
  const auto started = static_cast<size_t>(n(rogue, "started_at_sample"));
  ASSERT_GT(judged_end, started + 50)
      << "a retract before the spoofs were over leaves them unjudged: " << safety.dump();
  double worst = 0.0;
  for (size_t k = started; k < judged_end; ++k)
    worst = std::max(worst, std::abs(rows[k].truth - rows[k].target));
  EXPECT_LT(worst, 1.0) << "the head left its track";
  expect_head_on_the_stroke(r.summary);
  expect_log_holds_every_message(r);
}

TEST(FaultInjection, AStuckSensorRepeatsOneValueAndAGlitchIsOnePesSampleOffByNTracks) {
  const Launch r = launch("fault_sensor", {"stuck-sensor@0.9+0.01", "glitch@1.2:tracks=5"});
  ASSERT_TRUE(r.summary.is_object() && r.summary.contains("faults")) << r.output;
  json inj = nullptr;
  for (const auto& j : r.summary["faults"]["injected"])
    if (j.contains("sensor")) inj = j;
  ASSERT_FALSE(inj.is_null()) << r.summary["faults"].dump();
  const int64_t k0 = n(inj, "stuck_from"), kg = n(inj, "glitched_seq");
  EXPECT_EQ(k0, 4500);
  EXPECT_GE(kg, 6000);
  EXPECT_LT(kg, 6010) << "the first published sample at or after 1.2 s";
  EXPECT_EQ(n(inj, "glitched"), 1);
  const std::vector<TraceRow> t = read_trace(r.dir + "/trace.csv");
  ASSERT_GT(t.size(), static_cast<size_t>(kg + 10));
  // The samples the plant published in the stuck window (those with no position are its own skips).
  std::vector<int8_t> missing(t.size(), 0);
  for (const auto& run : r.summary["gaps"]["position"])
    for (int64_t k = run[0].get<int64_t>(); k < run[0].get<int64_t>() + run[1].get<int64_t>(); ++k)
      if (k < static_cast<int64_t>(missing.size())) missing[static_cast<size_t>(k)] = 1;
  int64_t stuck_seen = 0;
  const double frozen = inj["frozen_value"].get<double>();
  for (int64_t k = k0; k < k0 + 50; ++k)
    if (!missing[static_cast<size_t>(k)]) {
      EXPECT_EQ(t[static_cast<size_t>(k)].measured, frozen) << k;  // bit for bit
      ++stuck_seen;
    }
  EXPECT_EQ(stuck_seen, n(inj, "stuck_samples"));
  // The first sample published after the window is a live measurement again. (A sample the plant
  // skipped has no message: its trace row holds the last one, so it is left out here and below; a
  // skipped sample 4550, say, has a row with the frozen value and a truth 8.9 tracks on.)
  int64_t after = k0 + 50;
  while (after < static_cast<int64_t>(t.size()) && missing[static_cast<size_t>(after)]) ++after;
  ASSERT_LT(after, static_cast<int64_t>(t.size()));
  EXPECT_NE(t[static_cast<size_t>(after)].measured, frozen) << after;
  // Everywhere else the measurement is the truth plus the demo's sensor noise (sigma 0.015 track:
  // 0.1 is 6.7 sigma); at the glitch it is 5 tracks off, so the PES of that one sample is off by 5.
  for (size_t k = 0; k < t.size(); ++k) {
    if (static_cast<int64_t>(k) >= k0 && static_cast<int64_t>(k) < k0 + 50) continue;
    if (missing[k]) continue;
    const double e = t[k].measured - t[k].truth;
    if (static_cast<int64_t>(k) == kg)
      EXPECT_NEAR(e, 5.0, 0.1);
    else
      EXPECT_LT(std::abs(e), 0.1) << k;
  }
  // The write gate (common/write_gate.hpp, the demo plant's 0.15-track threshold, 5 good samples to
  // re-enable) over the PES of the following around the glitch: inhibited for at least 5 samples
  // after.
  hddservo::WriteGate gate(0.15, 5);
  gate.restart();
  std::vector<bool> written;
  for (int64_t k = kg - 200; k <= kg + 10; ++k)
    written.push_back(
        gate.on_sample(t[static_cast<size_t>(k)].measured - t[static_cast<size_t>(k)].target));
  for (int64_t k = kg + 1; k <= kg + 5; ++k)
    EXPECT_FALSE(written[static_cast<size_t>(k - kg + 200)]) << k;
  EXPECT_GE(gate.counts().over_threshold, 1);
  expect_head_on_the_stroke(r.summary);
  expect_loops_allocate_nothing(r.summary);
  expect_log_holds_every_message(r);
}

// kill / stop of each process: the verdict names the process, the signal and the time, passed is
// false.
struct ProcessFault {
  const char* spec;
  const char* process;
  bool kill;
  bool completes;  // the plant still reaches the run's last sample
};
void PrintTo(const ProcessFault& p, std::ostream* os) { *os << p.spec; }
class ProcessFaults : public testing::TestWithParam<ProcessFault> {};

TEST_P(ProcessFaults, TheVerdictSaysWhichProcessWhenAndThatTheRunFailed) {
  const ProcessFault p = GetParam();
  const Launch r =
      launch(std::string("fault_") + (p.kill ? "kill_" : "stop_") + p.process, {p.spec});
  EXPECT_NE(r.status, 0) << r.output;
  ASSERT_TRUE(r.summary.is_object() && r.summary.contains("faults")) << r.output;
  const json& s = r.summary;
  EXPECT_FALSE(s["passed"].get<bool>());
  ASSERT_EQ(s["faults"]["process"].size(), 1u) << s["faults"].dump();
  const json& f = s["faults"]["process"][0];
  EXPECT_EQ(f["process"], p.process);
  EXPECT_EQ(f["signal"], p.kill ? "SIGKILL" : "SIGSTOP");
  EXPECT_TRUE(f["done"].get<bool>());
  EXPECT_GT(n(f, "pid"), 0);
  const double at = f["at_s"].get<double>(), done = f["done_at_s"].get<double>();
  EXPECT_GE(done, at);
  EXPECT_LT(done, at + 0.1) << "the launcher polls at least every 50 ms";
  // What ran is part of the verdict of a run cut short too: every process's CPU time and
  // scheduling.
  ASSERT_TRUE(s.contains("cpu") && s["cpu"].contains("plant"))
      << "no cpu section: " << s.dump().substr(0, 400);
  EXPECT_GT(s["cpu"]["plant"]["cpu_s"].get<double>(), 0.0);
  EXPECT_EQ(s["cpu"]["plant"]["scheduling"].get<std::string>().rfind("SCHED_FIFO 80 x1", 0), 0u)
      << s["cpu"]["plant"].dump();
  if (p.kill) {
    EXPECT_EQ(f["outcome"], "killed by signal Killed");
  } else {
    EXPECT_TRUE(f["resumed"].get<bool>());
    EXPECT_NEAR(f["resumed_at_s"].get<double>() - done, f["duration_s"].get<double>(), 0.1);
  }
  EXPECT_NE(s["failures"].dump().find(std::string("fault injected (") + p.spec + "): " +
                                      (p.kill ? "SIGKILL" : "SIGSTOP") + " to the " + p.process),
            std::string::npos)
      << s["failures"].dump();
  EXPECT_EQ(s["completed"].get<bool>(), p.completes) << s.dump();
  // What the stop did, seen by the others (0.3 s stopped): the plant's world waited (one emulator
  // stall of the stop's length, no sample skipped, plant/sample_clock.hpp); the controller ran out
  // of references (the refgen's lead is far shorter); the bridge's shm queues (256 messages, 51 ms
  // of positions) overflowed (it counts the overflows in skipped_inputs); so did the monitor's, but
  // its truth queue (256 batches of 25 samples, 1.3 s) did not: every position and every control
  // the plant had came from there, counted, and the monitor lost nothing.
  const std::string who = p.process;
  if (!p.kill && who == "plant") {
    EXPECT_EQ(n(s, "skipped_samples"), 0);
    EXPECT_GE(n(s["plant"], "emulator_stalls"), 1) << s["plant"].dump();
    EXPECT_NEAR(s["plant"]["emulator_stall_max_s"].get<double>(),
                f["resumed_at_s"].get<double>() - done, 0.02);
  } else if (!p.kill && who == "refgen") {
    EXPECT_GT(n(s["faults"]["observed"]["controller"], "missing_references"), 0);
  } else if (!p.kill && who == "monitor") {  // its position and control queues overflowed
    EXPECT_GT(n(s["monitor_intake"], "queue_overflows"), 0);
    EXPECT_GT(n(s["messages"], "positions_from_truth"), 1000);
    EXPECT_GT(n(s["messages"], "controls_from_truth"), 1000);
    EXPECT_EQ(n(s["messages"], "positions") + n(s["messages"], "positions_from_truth"),
              n(s["faults"]["observed"]["plant"], "ticks"));
    EXPECT_EQ(n(s, "monitor_lost_samples"), 0);
    EXPECT_TRUE(s["log_complete"].get<bool>());
  } else if (!p.kill && who == "bridge") {
    EXPECT_GT(n(s["timing"]["bridge"], "skipped_inputs"), 0)
        << "its queues overflowed: " << s["timing"]["bridge"].dump();
  }
  if (who == "controller") {  // the plant's watchdog retracts the head
    ASSERT_TRUE(s["safety"].is_object());
    EXPECT_EQ(s["safety"]["retracts"], 1);
    EXPECT_EQ(s["safety"]["cause"], "watchdog");
  }
  if (!(who == "monitor" && p.kill)) expect_log_holds_every_message(r);
  if (std::string(p.process) == "monitor" && p.kill) {
    EXPECT_NE(s["failures"].dump().find("no summary from the monitor"), std::string::npos);
  }
}

INSTANTIATE_TEST_SUITE_P(
    EveryProcess, ProcessFaults,
    testing::Values(ProcessFault{"kill:plant@0.8", "plant", true, false},
                    ProcessFault{"kill:controller@0.8", "controller", true, false},
                    ProcessFault{"kill:monitor@0.8", "monitor", true, false},
                    ProcessFault{"kill:bridge@0.8", "bridge", true, false},
                    ProcessFault{"stop:refgen@0.8+0.3", "refgen", false, true},
                    ProcessFault{"stop:bridge@0.8+0.3", "bridge", false, true},
                    ProcessFault{"stop:monitor@0.8+0.3", "monitor", false, true},
                    ProcessFault{"stop:plant@0.8+0.3", "plant", false, true}),
    [](const testing::TestParamInfo<ProcessFault>& i) {
      return std::string(i.param.kill ? "Kill" : "Stop") + char(std::toupper(i.param.process[0])) +
             (i.param.process + 1);
    });

// A malformed spec is refused before anything starts: exit 2, a message naming it, no output
// folder.
TEST(FaultInjection, AMalformedSpecIsRefusedBeforeAnythingStarts) {
  const std::string dir = std::string(HDD_BINARY_DIR) + "/test_out/fault_malformed";
  fs::remove_all(dir);
  const std::string log = std::string(HDD_BINARY_DIR) + "/test_out/fault_malformed.txt";
  const int rc =
      std::system((kBin + "/hddservo_launch " + kSrc + "/config/scenarios/demo.yaml --out " + dir +
                   " --fault kill:plant@0.5 --fault drop:control:1.5 >" + log + " 2>&1")
                      .c_str());
  EXPECT_EQ(WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, 2);
  EXPECT_NE(slurp(log).find("--fault 'drop:control:1.5': expected a rate in (0, 1], got 1.5"),
            std::string::npos)
      << slurp(log);
  EXPECT_FALSE(fs::exists(dir));
}

}  // namespace
