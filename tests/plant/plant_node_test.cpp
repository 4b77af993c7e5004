// The plant node's rules (plant/plant_node.hpp), driven with hand-made ticks and controls: the
// first tick starts the model whatever its index, a miss applies the newest control's prediction in
// order and then holds, skipped ticks are counted, and a control is accepted only when it answers
// the last published sample (or an older one whose predictions still reach the next period) from
// the controller, finite and of a valid size. The plant is a double integrator without
// disturbances, so every applied input and position is known exactly.
#include "plant/plant_node.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "plant/disturbance.hpp"

namespace hddservo::plant {
namespace {

PlantEmulator make_emulator() {
  const Config c =
      Config::load_file(std::string(HDD_SOURCE_DIR) + "/config/plants/double_integrator.yaml");
  auto model = make_plant_model(c);
  const PlantInfo info = model->info();
  return PlantEmulator(std::move(model), make_disturbances(std::nullopt, info, 1));
}

ControlAnswer control(int64_t seq, double u, std::initializer_list<double> ahead = {}) {
  ControlAnswer a;
  a.seq = seq;
  a.sender_id = kController;
  a.out.n_u = 1;
  a.out.u[0] = u;
  for (double v : ahead) a.out.u_ahead[a.out.n_ahead++][0] = v;
  return a;
}

struct Fixture {
  PlantEmulator emulator = make_emulator();
  PlantNode node{emulator, {.samples = 100, .initial_position = 1000.0}};
};

TEST(PlantNode, ALateFirstTickStartsTheModelAtTheInitialPositionAndCountsTheSkippedSamples) {
  Fixture f;
  const PlantSample* s = f.node.on_tick(2);  // samples 0 and 1 were missed by a late first wake-up
  ASSERT_NE(s, nullptr);
  EXPECT_DOUBLE_EQ(s->true_position, 1000.0);
  EXPECT_DOUBLE_EQ(s->measured, 1000.0);
  EXPECT_EQ(f.node.counts().skipped, 2);
  EXPECT_EQ(f.node.last_published(), 2);
  // The first control answers sample 2, and is applied on the next tick: no miss.
  EXPECT_EQ(f.node.on_control(control(2, 0.25)), ControlVerdict::accepted);
  EXPECT_DOUBLE_EQ(f.node.on_tick(3)->applied_u, 0.25);
  EXPECT_EQ(f.node.counts().deadline_misses, 0);
}

TEST(PlantNode, MissesApplyTheNewestControlsPredictionsInOrderThenHoldTheLastInput) {
  Fixture f;
  f.node.on_tick(0);
  f.node.on_control(control(0, 0.3, {-0.2, 0.1}));
  EXPECT_DOUBLE_EQ(f.node.on_tick(1)->applied_u, 0.3);
  for (double expected : {-0.2, 0.1}) {  // the controls answering 1 and 2 never come
    const PlantSample* s = f.node.on_tick(f.node.last_published() + 1);
    EXPECT_TRUE(s->control_missed);
    EXPECT_TRUE(s->control_predicted);
    EXPECT_DOUBLE_EQ(s->applied_u, expected);
  }
  const PlantSample* beyond =
      f.node.on_tick(4);  // past the horizon: the last applied input is held
  EXPECT_TRUE(beyond->control_missed);
  EXPECT_FALSE(beyond->control_predicted);
  EXPECT_DOUBLE_EQ(beyond->applied_u, 0.1);
  EXPECT_EQ(f.node.counts().deadline_misses, 3);
  EXPECT_EQ(f.node.counts().predicted, 2);
  EXPECT_EQ(f.node.counts().held, 1);
}

TEST(PlantNode, ALateControlWhosePredictionsStillReachTheNextPeriodIsUsed) {
  Fixture f;
  f.node.on_tick(0);
  f.node.on_control(control(0, 0.1));
  f.node.on_tick(1);
  f.node.on_tick(2);  // the answer to 1 missed this tick; the input was held
  // The answer to 1 arrives now, after 2 was published: its first prediction is the control for 2.
  EXPECT_EQ(f.node.on_control(control(1, 0.5, {0.7, 0.9})), ControlVerdict::accepted);
  const PlantSample* s = f.node.on_tick(3);
  EXPECT_TRUE(s->control_predicted);
  EXPECT_DOUBLE_EQ(s->applied_u, 0.7);
  // Without predictions that reach the next period, a late control is stale: 2 arrives in order
  // after 1, but 3 has been published and the answer to 2 carries nothing for the period after it.
  EXPECT_EQ(f.node.on_control(control(2, 0.5)), ControlVerdict::stale);
}

TEST(PlantNode, RefusesFarFutureControlsAndKeepsAcceptingTheRealOnes) {
  Fixture f;
  f.node.on_tick(0);
  EXPECT_EQ(f.node.on_control(control(1'000'000'000'000, 9.0)), ControlVerdict::future);
  EXPECT_EQ(f.node.on_control(control(1, 9.0)),
            ControlVerdict::future);  // sample 1 is not published yet
  EXPECT_EQ(f.node.on_control(control(0, 0.2)), ControlVerdict::accepted);
  EXPECT_DOUBLE_EQ(f.node.on_tick(1)->applied_u, 0.2);
  for (int64_t k = 1; k < 20; ++k) {
    EXPECT_EQ(f.node.on_control(control(k, 0.01 * static_cast<double>(k))),
              ControlVerdict::accepted);
    EXPECT_DOUBLE_EQ(f.node.on_tick(k + 1)->applied_u, 0.01 * static_cast<double>(k));
  }
  EXPECT_EQ(f.node.counts().future, 2);
  EXPECT_EQ(f.node.counts().deadline_misses, 0);
}

TEST(PlantNode, RefusesStaleDuplicateNonFiniteWrongSenderAndBadSizeControls) {
  Fixture f;
  f.node.on_tick(0);
  f.node.on_control(control(0, 0.1));
  f.node.on_tick(1);
  EXPECT_EQ(f.node.on_control(control(0, 0.4)),
            ControlVerdict::duplicate);  // the seq of the previous control
  ControlAnswer nan = control(1, std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(f.node.on_control(nan), ControlVerdict::not_finite);
  ControlAnswer inf_prediction = control(1, 0.1, {std::numeric_limits<double>::infinity()});
  EXPECT_EQ(f.node.on_control(inf_prediction), ControlVerdict::not_finite);
  ControlAnswer rogue = control(1, 0.1);
  rogue.sender_id = kRefgen;
  EXPECT_EQ(f.node.on_control(rogue), ControlVerdict::wrong_sender);
  for (int n_u : {0, kMaxSubsteps + 1}) {
    ControlAnswer bad = control(1, 0.1);
    bad.out.n_u = n_u;
    EXPECT_EQ(f.node.on_control(bad), ControlVerdict::bad_size) << n_u;
  }
  ControlAnswer bad_ahead = control(1, 0.1);
  bad_ahead.out.n_ahead = kMaxAhead + 1;
  EXPECT_EQ(f.node.on_control(bad_ahead), ControlVerdict::bad_size);
  EXPECT_EQ(f.node.on_control(control(1, 0.3)), ControlVerdict::accepted);
  EXPECT_EQ(f.node.on_control(control(1, 0.6)), ControlVerdict::duplicate);  // the first one stands
  // Nothing refused reached the model: the NaN is not applied as 0, the first valid control is.
  EXPECT_DOUBLE_EQ(f.node.on_tick(2)->applied_u, 0.3);
  const PlantNodeCounts& c = f.node.counts();
  EXPECT_EQ(c.stale, 0);
  EXPECT_EQ(c.duplicates, 2);
  EXPECT_EQ(c.not_finite, 2);
  EXPECT_EQ(c.wrong_sender, 1);
  EXPECT_EQ(c.bad_size, 3);
  EXPECT_EQ(c.refused(), 8);
}

// Arrival order against the previous control from the controller (the fault stage's dup and
// reorder, transport/fault_stage.hpp): the same seq again is a duplicate, a lower one out of order,
// and neither disturbs what is held; refused and future controls (a NaN, a rogue sender, seq 10^9)
// leave the order alone, so the real controls after them are judged as before. A well-formed
// control in order but with another key than the launch's (common/launch_key.hpp) is refused as
// bad_key and never applied; the launch's own is taken.
TEST(PlantNode, AControlWithAnotherLaunchKeyIsRefusedAsBadKey) {
  PlantEmulator emulator = make_emulator();
  PlantNode node{emulator, {.samples = 100, .initial_position = 1000.0, .launch_key = 0x1234}};
  ASSERT_NE(node.on_tick(0), nullptr);
  ControlAnswer rogue = control(0, 0.5);
  rogue.launch_key = 0x4321;
  EXPECT_EQ(node.on_control(rogue), ControlVerdict::bad_key);
  EXPECT_EQ(node.counts().bad_key, 1);
  EXPECT_EQ(node.counts().refused(), 1);
  ControlAnswer real = control(0, 0.25);
  real.launch_key = 0x1234;
  EXPECT_EQ(node.on_control(real), ControlVerdict::accepted);
  EXPECT_EQ(node.held().out.u[0], 0.25);
}

TEST(PlantNode, CountsDuplicateAndOutOfOrderControlsApartFromStaleOnes) {
  Fixture f;
  f.node.on_tick(0);
  EXPECT_EQ(f.node.on_control(control(0, 0.1)), ControlVerdict::accepted);
  f.node.on_tick(1);
  f.node.on_tick(2);  // the answer to 1 is held back (a reorder): 2 was published without it
  EXPECT_EQ(f.node.on_control(control(2, 0.3)), ControlVerdict::accepted);
  EXPECT_EQ(f.node.on_control(control(1, 0.2, {0.2, 0.2})), ControlVerdict::out_of_order);
  EXPECT_EQ(f.node.on_control(control(2, 0.3)), ControlVerdict::duplicate);
  EXPECT_EQ(f.node.on_control(control(1'000'000'002, 0.3)), ControlVerdict::future);
  EXPECT_EQ(f.node.on_control(control(2, std::numeric_limits<double>::quiet_NaN())),
            ControlVerdict::not_finite);
  EXPECT_DOUBLE_EQ(f.node.on_tick(3)->applied_u, 0.3);
  EXPECT_EQ(f.node.on_control(control(3, 0.4)),
            ControlVerdict::accepted);  // the order is still 2 -> 3
  const PlantNodeCounts& c = f.node.counts();
  EXPECT_EQ(c.out_of_order, 1);
  EXPECT_EQ(c.duplicates, 1);
  EXPECT_EQ(c.stale, 0);
  EXPECT_EQ(c.future, 1);
  EXPECT_EQ(c.not_finite, 1);
  EXPECT_EQ(c.refused(), 4);
}

TEST(PlantNode, AnOverrunSkipsSampleIndicesButAdvancesTheModelOnePeriod) {
  Fixture f;
  f.node.on_tick(0);
  f.node.on_control(control(0, 1.0));
  // The plant's own wake-up came three periods late: 1, 2 and 3 are skipped, 4 is published.
  const PlantSample* s = f.node.on_tick(4);
  EXPECT_EQ(f.node.counts().skipped, 3);
  EXPECT_EQ(s->seq, 1);                 // one model step
  EXPECT_DOUBLE_EQ(s->applied_u, 1.0);  // the control answering the last published sample (0)
  EXPECT_EQ(f.node.counts().deadline_misses, 0);
  // The next control must answer 4, the newest published sample.
  EXPECT_EQ(f.node.on_control(control(1, 0.0)), ControlVerdict::stale);
  EXPECT_EQ(f.node.on_control(control(4, 0.5)), ControlVerdict::accepted);
}

// An overrun inside the control-ahead horizon: the periods after the skipped samples 1 and 2 run
// with the predictions the controller sent for them, so the model stays in wall time; the gap's
// period after 3 is past the two predictions and is paused. Compared with an emulator stepped by
// hand.
TEST(PlantNode, AnOverrunInsideTheHorizonRunsTheSkippedPeriodsWithThePredictions) {
  Fixture f;
  f.node.on_tick(0);
  ASSERT_EQ(f.node.on_control(control(0, 1.0, {2.0, 3.0})), ControlVerdict::accepted);
  const PlantSample* s = f.node.on_tick(4);  // 1, 2 and 3 skipped
  ASSERT_NE(s, nullptr);
  EXPECT_EQ(f.node.counts().skipped, 3);
  EXPECT_EQ(f.node.counts().skipped_run, 2);
  EXPECT_EQ(f.node.counts().deadline_misses, 0) << "no control could answer an unpublished sample";
  EXPECT_EQ(s->seq, 3) << "three model periods: after 0, 1 and 2";
  EXPECT_DOUBLE_EQ(s->applied_u, 3.0);
  EXPECT_FALSE(s->control_missed) << "the truth's flag agrees with the node's count";
  PlantEmulator by_hand = make_emulator();
  by_hand.start(1000.0);
  for (double u : {1.0, 2.0, 3.0}) by_hand.step(&u, 1, AppliedInput::control);
  EXPECT_EQ(s->true_position, by_hand.last().true_position);
  // A gap past the horizon: the period after 4 has the answer (0.5), the one after 5 nothing
  // chosen.
  ASSERT_EQ(f.node.on_control(control(4, 0.5)), ControlVerdict::accepted);
  s = f.node.on_tick(7);
  EXPECT_EQ(s->seq, 4);
  EXPECT_DOUBLE_EQ(s->applied_u, 0.5);
  EXPECT_EQ(f.node.counts().skipped, 5);
  EXPECT_EQ(f.node.counts().skipped_run, 2);
  // A late answer and an overrun at once: the tick counts one miss, and the published sample says
  // so (the monitor counts misses from these flags).
  ASSERT_EQ(f.node.on_control(control(7, 0.1, {0.2, 0.3})), ControlVerdict::accepted);
  f.node.on_tick(8);
  s = f.node.on_tick(10);  // the answer to 8 never came; 9 skipped, its period run with 0.3
  EXPECT_EQ(f.node.counts().deadline_misses, 1);
  EXPECT_EQ(f.node.counts().skipped_run, 3);
  EXPECT_DOUBLE_EQ(s->applied_u, 0.3);
  EXPECT_TRUE(s->control_missed) << "the truth's flag agrees with the node's count";
}

// The disk does not pause with the model: through an overrun's pause (and a late first wake-up) the
// run-out moves on, so every published y_k carries sector k's RRO, as in a run without gaps. A
// 10-sector RRO (one harmonic, phase 0.3 rad, so no two sectors k and k + 5 agree) on the double
// integrator; the twin ticks every index. Without the rule, sample 15 after a 5-period pause read
// sector 10's run-out.
TEST(PlantNode, ThroughAPauseTheDiskTurnsOnSoEverySampleCarriesItsSectorsRunOut) {
  auto with_rro = [] {
    const Config c =
        Config::load_file(std::string(HDD_SOURCE_DIR) + "/config/plants/double_integrator.yaml");
    auto model = make_plant_model(c);
    const PlantInfo info = model->info();
    const Config d = Config::parse(
        "rro: { sectors_per_revolution: 10, harmonics: [1], amplitudes: [1.0], phases_rad: [0.3] }",
        "test.yaml");
    return PlantEmulator(std::move(model), make_disturbances(d, info, 1));
  };
  PlantEmulator emulator = with_rro(), twin_emulator = with_rro();
  PlantNode node{emulator, {.samples = 100, .initial_position = 1000.0}};
  PlantNode twin{twin_emulator, {.samples = 100, .initial_position = 1000.0}};
  std::vector<double> run_out(40);  // the twin's, per index
  for (int64_t k = 0; k < 40; ++k) {
    run_out[static_cast<size_t>(k)] = twin.on_tick(k)->output_disturbance;
    twin.on_control(control(k, 0.0));
  }
  EXPECT_NE(run_out[15], run_out[10]);
  const PlantSample* s = node.on_tick(3);  // a late first wake-up: 0..2 never published
  EXPECT_EQ(s->output_disturbance, run_out[3]);
  for (int64_t k = 4; k < 10; ++k) {
    node.on_control(control(k - 1, 0.0));
    EXPECT_EQ(node.on_tick(k)->output_disturbance, run_out[static_cast<size_t>(k)]) << k;
  }
  node.on_control(control(9, 0.0));
  s = node.on_tick(15);  // 10..14 skipped with no plan: the model steps once, then pauses
  EXPECT_EQ(node.counts().skipped_run, 0);
  EXPECT_EQ(s->output_disturbance, run_out[15]);
  node.on_control(control(15, 0.0, {0.0, 0.0}));
  s = node.on_tick(22);  // 16..21 skipped: two periods run with the plan, four paused
  EXPECT_EQ(node.counts().skipped_run, 2);
  EXPECT_EQ(s->output_disturbance, run_out[22]);
  for (int64_t k = 23; k < 40; ++k) {
    node.on_control(control(k - 1, 0.0));
    EXPECT_EQ(node.on_tick(k)->output_disturbance, run_out[static_cast<size_t>(k)]) << k;
  }
}

TEST(PlantNode, TicksAtOrPastTheEndOrNotAfterTheLastAreRefused) {
  Fixture f;
  EXPECT_EQ(f.node.on_tick(-1), nullptr);
  EXPECT_NE(f.node.on_tick(0), nullptr);
  EXPECT_EQ(f.node.on_tick(0), nullptr);
  EXPECT_NE(f.node.on_tick(99), nullptr);  // the last sample
  EXPECT_TRUE(f.node.finished());
  EXPECT_EQ(f.node.on_tick(100), nullptr);
  EXPECT_EQ(f.node.counts().ticks, 2);
}

// A wake-up late enough to jump past the run's last sample (an overrun at the end, as in 2 of 3
// live fssmc_follow runs at 26.4 kHz: "the run ends at sample 52798 of 52800") stands for the last
// sample: it is published, late, and the periods between are skipped as after any overrun.
TEST(PlantNode, AnOverrunPastTheEndStillPublishesTheLastSample) {
  Fixture f;  // 100 samples
  for (int64_t k = 0; k <= 97; ++k) ASSERT_NE(f.node.on_tick(k), nullptr);
  EXPECT_EQ(f.node.sample_for_tick(98), 98) << "a tick inside the run is itself";
  EXPECT_EQ(f.node.sample_for_tick(101), 99);
  const PlantSample* s = f.node.on_tick(f.node.sample_for_tick(101));
  ASSERT_NE(s, nullptr);
  EXPECT_TRUE(f.node.finished());
  EXPECT_EQ(f.node.last_published(), 99);
  EXPECT_EQ(f.node.counts().skipped, 1) << "sample 98 never ticked";
  EXPECT_EQ(f.node.counts().ticks, 99);
  EXPECT_EQ(f.node.sample_for_tick(105), 105)
      << "after the last sample nothing stands for it: refused";
  EXPECT_EQ(f.node.on_tick(105), nullptr);
}

TEST(PlantNode, FewerSubSamplesThanThePlantRateRepeatTheLastOne) {
  const Config c = Config::parse(
      "{model: double_integrator, sample_time_s: 1e-4, control_substeps: 2, kv: 1.0, ky: 1.0}",
      "two_rate.yaml");
  auto model = make_plant_model(c);
  const PlantInfo info = model->info();
  PlantEmulator e(std::move(model), make_disturbances(std::nullopt, info, 1));
  PlantNode node(e, {.samples = 10});
  node.on_tick(0);
  node.on_control(control(0, 0.4));                   // one sub-sample for a 2-rate plant
  EXPECT_DOUBLE_EQ(node.on_tick(1)->applied_u, 0.4);  // the mean of (0.4, 0.4)
  ControlAnswer two = control(1, 0.2);
  two.out.n_u = 2;
  two.out.u[1] = 0.6;
  node.on_control(two);
  EXPECT_DOUBLE_EQ(node.on_tick(2)->applied_u, 0.4);  // the mean of (0.2, 0.6)
}

// The plant_control fuzz target's case (UndefinedBehaviorSanitizer): a control with seq -2^63 would
// make last_published - seq - 1 overflow. Every negative seq is stale (older than any control the
// node can hold), with full predictions too, and the held control still drives the model.
TEST(PlantNode, ControlsWithNegativeSeqsAreStaleWhateverTheirPredictions) {
  Fixture f;
  f.node.on_tick(0);
  EXPECT_EQ(f.node.on_control(control(0, 0.2)), ControlVerdict::accepted);
  f.node.on_tick(1);
  for (int64_t seq : {std::numeric_limits<int64_t>::min(), std::numeric_limits<int64_t>::min() + 1,
                      int64_t{-2}, int64_t{-1}})
    EXPECT_EQ(f.node.on_control(control(seq, 0.4, {0.4, 0.4, 0.4, 0.4, 0.4, 0.4, 0.4, 0.4})),
              ControlVerdict::stale)
        << seq;
  EXPECT_EQ(f.node.counts().stale, 4);
  EXPECT_DOUBLE_EQ(f.node.on_tick(2)->applied_u,
                   0.2);  // the held control of sample 0 (a miss: held)
}

// The boundary of a late control's reach: the answer to s with n predictions covers the periods
// after s + 1 .. s + n, so it is used when the last published sample is s + n (its last prediction
// is the input for the next period) and stale one sample later.
TEST(PlantNode, ALateControlIsUsedWhenItsLastPredictionReachesTheNextPeriodAndStaleOneSampleLater) {
  for (const int n : {1, 3}) {
    for (const int late : {0, 1}) {
      Fixture f;
      f.node.on_tick(0);
      f.node.on_control(control(0, 0.1));
      for (int64_t k = 1; k <= 1 + n + late; ++k)
        f.node.on_tick(k);  // published up to 1 + n + late
      std::initializer_list<double> three{0.2, 0.3, 0.4}, one{0.4};
      const ControlVerdict v = f.node.on_control(control(1, 0.5, n == 1 ? one : three));
      if (late == 0) {
        EXPECT_EQ(v, ControlVerdict::accepted) << n;
        EXPECT_DOUBLE_EQ(f.node.on_tick(2 + n)->applied_u, 0.4) << n;
      } else {
        EXPECT_EQ(v, ControlVerdict::stale) << n;
      }
    }
  }
}

}  // namespace
}  // namespace hddservo::plant
