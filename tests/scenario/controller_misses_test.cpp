// The record of a live run's controller misses and its replay (scenario/controller_misses.hpp,
// LockstepOptions::controller_misses). The replay must meet a hand-built pattern as the nodes'
// rules say (plant/plant_node.hpp, controller/controller_node.hpp): a late answer leaves the plant
// the prediction of the answer before it for the missed tick; an unpublished tick is a gap the law
// is told it never saw; a superseded position is one it saw and did not answer. An empty record is
// `servo sim`. The reader refuses a record of another run, or a malformed or incomplete one,
// naming the file and the field. The recorders turn the plant's and the controller's events into
// that record.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "monitor/summary.hpp"
#include "scenario/controller_misses.hpp"
#include "scenario/lockstep.hpp"
#include "scenario/run.hpp"
#include "scenario/scenario.hpp"

namespace hddservo::scenario {
namespace {

const std::string kRoot = HDD_SOURCE_DIR;

// The skeleton demo (pd_lead, which sends control-ahead predictions, one sub-sample) for 0.1 s.
ScenarioSpec short_demo() {
  Overrides o;
  o.duration_s = 0.1;  // 500 samples at 5 kHz
  return load_scenario(kRoot + "/config/scenarios/demo.yaml", o);
}

// The scenario's law, with what it was asked and what it answered filed by seq.
class RecordingLaw : public controller::ControlLaw {
 public:
  explicit RecordingLaw(std::unique_ptr<controller::ControlLaw> law) : law_(std::move(law)) {}
  std::string name() const override { return law_->name(); }
  void reset(double position) override { law_->reset(position); }
  controller::UpdateStatus update(const controller::ControlInput& in,
                                  controller::ControlOutput& out) noexcept override {
    const controller::UpdateStatus s = law_->update(in, out);
    skipped[in.seq] = in.skipped;
    outputs[in.seq] = out;
    return s;
  }
  std::map<int64_t, int64_t> skipped;  // seq -> the gap the law was told of
  std::map<int64_t, controller::ControlOutput> outputs;

 private:
  std::unique_ptr<controller::ControlLaw> law_;
};

struct Replayed {
  Trace trace;
  std::map<int64_t, int64_t> skipped;
  std::map<int64_t, controller::ControlOutput> outputs;
};

Replayed replay(const ScenarioSpec& spec, const ControllerMissRecord* record) {
  ScenarioParts parts = build_parts(spec);
  RecordingLaw law(std::move(parts.law));
  Replayed r;
  r.trace = run_lockstep(*parts.plant, law, *parts.planner, spec.initial_position, spec.seeks,
                         spec.samples(),
                         {.lead_samples = spec.realtime.lead_samples,
                          .controller_misses = record,
                          .watchdog_samples = plant_node_config(spec).watchdog_samples});
  r.skipped = law.skipped;
  r.outputs = law.outputs;
  return r;
}

ControllerMissRecord record_for(const ScenarioSpec& spec) {
  ControllerMissRecord r;
  r.scenario = spec.name;
  r.seed = spec.seed;
  r.samples = spec.samples();
  r.source = "hand-built";
  return r;
}

TEST(ControllerMissReplay, AnEmptyRecordIsServoSimBitForBit) {
  const ScenarioSpec spec = short_demo();
  const ControllerMissRecord none = record_for(spec);
  const SimResult with = simulate(spec, &none), plain = simulate(spec);
  EXPECT_EQ(with.summary.as_json()["digest"], plain.summary.as_json()["digest"]);
  EXPECT_EQ(with.summary.as_json()["controller_misses_replayed"]["late_answers"], 0);
  EXPECT_FALSE(plain.summary.as_json().contains("controller_misses_replayed"));
}

// The answer to 100 came after t_101 (taken after the plant published 100, in force from 102, as on
// a shared CPU): tick 101 applies answer 99's prediction for the period after 100 (u_ahead[0]);
// tick 102 applies the answer to 101, which came in time; nothing before 101 changes.
TEST(ControllerMissReplay, ALateAnswerLeavesThePlantThePredictionOfTheAnswerBefore) {
  const ScenarioSpec spec = short_demo();
  ControllerMissRecord late = record_for(spec);
  late.controls.push_back({.seq = 100, .delivered_after = 100, .in_force_at = 102});
  const Replayed plain = replay(spec, nullptr), r = replay(spec, &late);
  for (size_t k = 0; k <= 100; ++k) ASSERT_EQ(r.trace.measured[k], plain.trace.measured[k]) << k;
  const controller::ControlOutput& a99 = r.outputs.at(99);
  ASSERT_GE(a99.n_ahead, 1);
  ASSERT_EQ(a99.n_u, 1);
  EXPECT_EQ(r.trace.applied_u[101], a99.u_ahead[0][0]);
  EXPECT_NE(r.trace.applied_u[101], r.outputs.at(100).u[0]) << "the answer to 100 came late";
  EXPECT_EQ(r.trace.control_missed[101], 1);
  EXPECT_EQ(r.trace.applied_u[102], r.outputs.at(101).u[0]);
  EXPECT_EQ(r.trace.control_missed[102], 0);
  // The controller answered every sample, 101 with no gap.
  EXPECT_EQ(r.skipped.at(101), 0);
  EXPECT_NE(r.trace.measured[102], plain.trace.measured[102]);
  EXPECT_EQ(r.trace.u[100], r.outputs.at(100).u[0]);
}

// The answer to 200 came 3 periods late on a shared CPU: the plant ran ticks 201..203 at once on
// answer 199's plan (u_ahead[0..2]) and published only 203; the controller is told of a gap of two
// samples it never saw, and the trace has no control for 201 and 202 (u = 0, as the monitor's).
TEST(ControllerMissReplay, UnpublishedTicksAreAGapTheLawNeverSaw) {
  const ScenarioSpec spec = short_demo();
  ControllerMissRecord late = record_for(spec);
  late.controls.push_back({.seq = 200, .delivered_after = 200, .in_force_at = 204});
  late.unpublished.emplace_back(201, 2);
  const Replayed r = replay(spec, &late);
  const controller::ControlOutput& a199 = r.outputs.at(199);
  ASSERT_GE(a199.n_ahead, 3);
  for (int h = 0; h < 3; ++h) {
    EXPECT_EQ(r.trace.applied_u[static_cast<size_t>(201 + h)], a199.u_ahead[h][0]) << h;
    EXPECT_EQ(r.trace.control_missed[static_cast<size_t>(201 + h)], 1) << h;
  }
  EXPECT_EQ(r.outputs.count(201), 0u);
  EXPECT_EQ(r.outputs.count(202), 0u);
  EXPECT_EQ(r.trace.u[201], 0.0);
  EXPECT_EQ(r.trace.u[202], 0.0);
  EXPECT_EQ(r.skipped.at(203), 2);
  EXPECT_EQ(r.trace.applied_u[204], r.outputs.at(203).u[0]);
  EXPECT_EQ(r.trace.control_missed[204], 0);
}

// On the split placement the plant publishes every tick; a controller late with 301 finds 302 and
// 303 waiting and answers 303 only (superseded 1): the law is told of a gap of one sample it saw,
// and tick 303, with no answer to 302, runs on answer 301's prediction for it.
TEST(ControllerMissReplay, ASupersededPositionIsOneTheLawSawAndDidNotAnswer) {
  const ScenarioSpec spec = short_demo();
  ControllerMissRecord backlog = record_for(spec);
  backlog.superseded.push_back({.seq = 303, .superseded = 1});
  const Replayed r = replay(spec, &backlog);
  EXPECT_EQ(r.outputs.count(302), 0u);
  EXPECT_EQ(r.skipped.at(303), 1);
  EXPECT_EQ(r.trace.applied_u[303], r.outputs.at(301).u_ahead[0][0]);
  EXPECT_EQ(r.trace.control_missed[303], 1);
  EXPECT_EQ(r.trace.u[302], 0.0);
}

// A record the run cannot have made is refused as the replay meets it.
TEST(ControllerMissReplay, ARecordThatDoesNotFitTheRunIsRefused) {
  const ScenarioSpec spec = short_demo();
  ControllerMissRecord r = record_for(spec);
  r.controls.push_back({.seq = 201, .delivered_after = 201, .in_force_at = 203});
  r.unpublished.emplace_back(201, 1);  // never published, so never answered
  EXPECT_THROW(replay(spec, &r), std::runtime_error);
  ControllerMissRecord stale = record_for(spec);
  // Taken 20 periods late, past pd_lead's 8 predictions: the plant refuses it as stale.
  stale.controls.push_back({.seq = 100, .delivered_after = 120, .in_force_at = 121});
  try {
    (void)replay(spec, &stale);
    ADD_FAILURE() << "expected a refusal";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("judged the answer to 100 stale, the live plant accepted"),
              std::string::npos)
        << e.what();
  }
}

// The recorders: a late answer, its unpublished ticks and a refused control, from the plant's
// events; the controller's superseded positions from its counts.
TEST(ControllerMissRecorders, KeepOnlyTheExceptions) {
  const ScenarioSpec spec = short_demo();
  PlantMissRecorder plant(16);
  for (int64_t k = 0; k < 10; ++k) {
    plant.after_tick(k, k - 1, true);
    plant.on_control(k, k, plant::ControlVerdict::accepted);
  }
  // Ticks 10 and 11 missed (answer 9 not yet in force), published only 11.
  plant.after_tick(10, 8, false);
  plant.after_tick(11, 8, true);
  plant.on_control(11, 11, plant::ControlVerdict::accepted);
  plant.after_tick(12, 11, true);  // 9 and 11 in force at 12
  plant.on_control(5, 12, plant::ControlVerdict::out_of_order);
  plant.on_control(12, 12, plant::ControlVerdict::accepted);  // still waiting at the end
  ASSERT_EQ(plant.lost(), 0);
  const ControllerMissRecord r = plant.finish(spec);
  ASSERT_EQ(r.controls.size(), 3u);
  EXPECT_EQ(r.controls[0].seq, 5);
  EXPECT_EQ(r.controls[0].verdict, plant::ControlVerdict::out_of_order);
  EXPECT_EQ(r.controls[1].seq, 9);
  EXPECT_EQ(r.controls[1].in_force_at, 12);
  EXPECT_EQ(r.controls[1].delivered_after, 9);
  EXPECT_EQ(r.controls[2].seq, 12);
  EXPECT_EQ(r.controls[2].in_force_at, -1);
  ASSERT_EQ(r.unpublished.size(), 1u);
  EXPECT_EQ(r.unpublished[0], std::make_pair(int64_t{10}, int64_t{1}));

  ControllerMissRecorder controller(1);
  controller.on_answer(1, 0);
  controller.on_answer(4, 2);
  controller.on_answer(5, 2);
  controller.on_answer(8, 3);  // full: counted
  ASSERT_EQ(controller.answers().size(), 1u);
  EXPECT_EQ(controller.answers()[0].seq, 4);
  EXPECT_EQ(controller.answers()[0].superseded, 2);
  EXPECT_EQ(controller.lost(), 1);
}

// The two halves as the processes write them, beside a summary.json.
struct RecordDir {
  std::filesystem::path dir;
  explicit RecordDir(const std::string& name)
      : dir(std::filesystem::path(::testing::TempDir()) / ("hddservo_misses_" + name)) {
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
  }
  std::string summary() const { return (dir / "summary.json").string(); }
  std::string plant() const { return (dir / kPlantMissesFile).string(); }
  std::string controller() const { return (dir / kControllerMissesFile).string(); }
  void write(const std::string& path, const std::string& text) const {
    std::ofstream(path) << text;
  }
};

std::string refusal(const std::string& summary, const ScenarioSpec& spec) {
  try {
    (void)read_controller_misses(summary, spec);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "accepted";
}

TEST(ControllerMissRecord, WrittenHalvesReadBackForTheirRun) {
  const ScenarioSpec spec = short_demo();
  const RecordDir d("roundtrip");
  d.write(d.summary(), "{\"scenario\": \"demo\"}");
  ControllerMissRecord r = record_for(spec);
  r.unpublished = {{201, 2}, {300, 1}};
  r.controls = {{.seq = 100, .delivered_after = 100, .in_force_at = 102},
                {.seq = 150, .delivered_after = 152, .verdict = plant::ControlVerdict::stale}};
  write_plant_misses(d.plant(), r, 0, true);
  write_controller_misses(d.controller(), spec, {{303, 1}}, 0);
  const ControllerMissRecord back = read_controller_misses(d.summary(), spec);
  EXPECT_EQ(back.unpublished, r.unpublished);
  ASSERT_EQ(back.controls.size(), 2u);
  EXPECT_EQ(back.controls[0].in_force_at, 102);
  EXPECT_EQ(back.controls[1].verdict, plant::ControlVerdict::stale);
  EXPECT_EQ(back.controls[1].delivered_after, 152);
  ASSERT_EQ(back.superseded.size(), 1u);
  EXPECT_EQ(back.superseded[0].superseded, 1);
  EXPECT_EQ(back.source, d.summary());
}

TEST(ControllerMissRecord, ARecordOfAnotherRunOrAnIncompleteOneIsRefusedNamingTheFileAndField) {
  const ScenarioSpec spec = short_demo();
  const RecordDir d("refused");
  d.write(d.summary(), "{\"scenario\": \"demo\"}");
  const ControllerMissRecord r = record_for(spec);
  write_controller_misses(d.controller(), spec, {}, 0);
  EXPECT_EQ(refusal(d.summary(), spec),
            d.plant() +
                ": missing: expected the plant's record of the controller's misses beside " +
                d.summary() + " (written by a launch)");
  write_plant_misses(d.plant(), r, 0, true);
  EXPECT_EQ(refusal(d.summary(), spec), "accepted");

  Overrides longer;
  longer.duration_s = 0.2;
  const ScenarioSpec other_duration = load_scenario(kRoot + "/config/scenarios/demo.yaml", longer);
  EXPECT_EQ(refusal(d.summary(), other_duration),
            d.plant() + ": samples: expected 1000 (the scenario's duration in samples), got 500");
  Overrides seeded;
  seeded.duration_s = 0.1;
  seeded.seed = 8;
  const ScenarioSpec other_seed = load_scenario(kRoot + "/config/scenarios/demo.yaml", seeded);
  EXPECT_EQ(
      refusal(d.summary(), other_seed),
      d.plant() + ": seed: expected 8 (the scenario's seed), got " + std::to_string(spec.seed));
  Overrides follow;
  follow.duration_s = 0.1;
  const ScenarioSpec other_scenario =
      load_scenario(kRoot + "/config/scenarios/ieej_follow.yaml", follow);
  EXPECT_EQ(
      refusal(d.summary(), other_scenario),
      d.summary() + ": scenario: expected \"ieej_follow\" (the scenario replayed), got \"demo\"");

  write_plant_misses(d.plant(), r, 3, true);  // three entries lost to a full buffer
  EXPECT_EQ(refusal(d.summary(), spec),
            d.plant() +
                ": complete: the record is incomplete (lost_entries 3, ran_to_end true): the run's "
                "misses cannot be replayed exactly");
  write_plant_misses(d.plant(), r, 0, false);  // stopped before its last sample
  EXPECT_NE(refusal(d.summary(), spec).find("ran_to_end false"), std::string::npos);
  write_plant_misses(d.plant(), r, 0, true);
  write_controller_misses(d.controller(), spec, {}, 1);
  EXPECT_NE(
      refusal(d.summary(), spec).find(d.controller() + ": complete: the record is incomplete"),
      std::string::npos);
}

TEST(ControllerMissRecord, AMalformedHalfIsRefusedNamingTheEntry) {
  const ScenarioSpec spec = short_demo();
  const std::string head =
      R"({"record": "controller_misses", "part": "plant", "version": 1, "scenario": "demo", "seed": )" +
      std::to_string(spec.seed) + R"(, "samples": 500, "complete": true, "lost_entries": 0, )";
  const std::string controller =
      R"({"record": "controller_misses", "part": "controller", "version": 1, "scenario": "demo", )"
      R"("seed": )" +
      std::to_string(spec.seed) + R"(, "samples": 500, "complete": true, "superseded": []})";
  const auto parse = [&](const std::string& plant_body) -> std::string {
    try {
      (void)parse_controller_misses(head + plant_body, "P", controller, "C", spec);
    } catch (const std::exception& e) {
      return e.what();
    }
    return "accepted";
  };
  EXPECT_EQ(parse(R"("unpublished": [], "controls": []})"), "accepted");
  EXPECT_EQ(parse(R"("unpublished": [[10, 2], [11, 1]], "controls": []})"),
            "P: unpublished[1]: expected a run of at least one tick inside the run's 500 samples, "
            "after the previous run and apart from it, got [11, 1]");
  EXPECT_EQ(parse(R"("unpublished": [[499, 2]], "controls": []})"),
            "P: unpublished[0]: expected a run of at least one tick inside the run's 500 samples, "
            "after the previous run and apart from it, got [499, 2]");
  EXPECT_EQ(parse(R"("unpublished": [[1, "x"]], "controls": []})"),
            R"(P: unpublished[0]: expected integers in [first tick, length], got [1,"x"])");
  EXPECT_EQ(parse(R"("unpublished": [], "controls": [[10, 9, 12, "accepted"]]})"),
            "P: controls[0]: delivered_after: expected a tick from the answered sample 10 on, not "
            "before the previous entry's, inside the run, got 9");
  EXPECT_EQ(
      parse(R"("unpublished": [], "controls": [[10, 10, 12, "late"]]})"),
      R"(P: controls[0]: verdict: expected one of the plant's (accepted, stale, future, ...), got "late")");
  EXPECT_EQ(
      parse(
          R"("unpublished": [], "controls": [[10, 10, 12, "accepted"], [10, 11, 13, "accepted"]]})"),
      "P: controls[1]: expected a seq after the previous entry's (10) and inside the run (< "
      "500), got 10");
  EXPECT_EQ(parse(R"("unpublished": [], "controls": [[10, 12, 11, "accepted"]]})"),
            "P: controls[0]: in_force_at: expected -1 (never) or, for an accepted control, a tick "
            "after delivered_after inside the run, got 11");
  EXPECT_EQ(parse(R"("controls": []})"),
            "P: unpublished: expected a list of [first tick, length], got none");
  try {
    (void)parse_controller_misses("[1]", "P", controller, "C", spec);
    ADD_FAILURE() << "expected a refusal";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(),
                 "P: expected a JSON object (a launch's record of its controller misses)");
  }
}

}  // namespace
}  // namespace hddservo::scenario
