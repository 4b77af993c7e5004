// The plant's sample clock rules (plant/sample_clock.hpp), with given numbers: T' = 1,000 ns, t_0 =
// 10,000 ns, so t_k = 10,000 + 1,000 k. A plant that wakes late with the answer in time dilates
// time (no index jump, t_0 moves by the stall); an answer that arrived after t_k makes every tick
// before its arrival a controller's miss; both at once count the misses and then the stall; and the
// arrival stamp is bounded by what the plant's receiving side saw. The node's side
// (plant/plant_node.hpp): a control counts for a tick only if it arrived by the tick's time.
#include "plant/sample_clock.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "plant/disturbance.hpp"
#include "plant/plant_node.hpp"

namespace hddservo::plant {
namespace {

constexpr int64_t T = 1000, t0 = 10'000;

TEST(SampleClock, WakingLateWithTheAnswerInTimeDilatesTimeWithoutAnIndexJump) {
  SampleClock clock(T, t0);
  ASSERT_EQ(clock.tick_ns(5), 15'000);
  // The answer to 4 came at 14,500 (before t_5); the plant woke 50 us late, at 65,000.
  EXPECT_EQ(clock.last_due(5, 65'000, 14'500, 99), 5) << "one tick, sample 5: no index jump";
  EXPECT_TRUE(clock.settle(5, 65'200, 14'500));
  // The world waited 65,200 - 15,000 = 50,200 ns: the next tick is a period after y_5 went out.
  EXPECT_EQ(clock.tick_ns(6), 66'200);
  EXPECT_EQ(clock.stalls().count, 1);
  EXPECT_EQ(clock.stalls().total_ns, 50'200);
  EXPECT_EQ(clock.stalls().max_ns, 50'200);
  ASSERT_EQ(clock.stalls().n_longest, 1);
  EXPECT_EQ(clock.stalls().longest[0].seq, 5);
  // A wake-up under a period late is latency, not a stall: t_6 = 66,200, out at 67,100.
  EXPECT_EQ(clock.last_due(6, 67'000, 66'100, 99), 6);
  EXPECT_FALSE(clock.settle(6, 67'100, 66'100));
  EXPECT_EQ(clock.tick_ns(7), 67'200);
}

TEST(SampleClock, AnAnswerAfterTheTickTimeIsTheControllersMissForEveryTickBeforeItCame) {
  SampleClock clock(T, t0);
  // The answer to 4 came at 15,300, after t_5 = 15,000; the plant ran at once after it (a
  // controller above the plant on its CPU held it until then): tick 5 is a miss, and its lateness
  // is not a stall.
  EXPECT_EQ(clock.last_due(5, 15'400, 15'300, 99), 5);
  EXPECT_FALSE(clock.settle(5, 15'450, 15'300));
  EXPECT_EQ(clock.tick_ns(6), 16'000) << "the clock keeps its anchor";
  // A 4.5-period overrun: the answer to 5 came at 20,500; ticks 6..10 (t_10 = 20,000 < 20,500) are
  // misses, all due at the wake-up, none skipped.
  EXPECT_EQ(clock.last_due(6, 20'600, 20'500, 99), 10);
  EXPECT_FALSE(clock.settle(10, 20'700, 20'500));
  // At the boundary: the answer to 10 came at 21,990, after t_11 and 10 ns before t_12, and y_11
  // went out after t_12 (the plant's switch-in and tick, 60 ns): still the controller's lateness,
  // so t_12 stays and is due at once.
  EXPECT_EQ(clock.last_due(11, 21'995, 21'990, 99), 11);
  EXPECT_FALSE(clock.settle(11, 22'050, 21'990));
  EXPECT_EQ(clock.tick_ns(12), 22'000);
  EXPECT_EQ(clock.stalls().count, 0);
  // No answer at all by a wake-up at 25,500: every tick up to it (t_12 .. t_15) is a miss.
  EXPECT_EQ(clock.last_due(12, 25'500, kNoArrival, 99), 15);
  EXPECT_FALSE(clock.settle(15, 25'600, kNoArrival));
  EXPECT_EQ(clock.stalls().count, 0);
}

TEST(SampleClock, ALateAnswerAndAStalledPlantCountTheMissesThenTheStall) {
  SampleClock clock(T, t0);
  // The answer to 4 came at 16,500 (after t_5 and t_6), the plant woke at 65,000: ticks 5 and 6 are
  // the controller's misses; from 16,500 on the wait is the plant's: a stall, t_0 moves so t_7 =
  // out + T.
  EXPECT_EQ(clock.last_due(5, 65'000, 16'500, 99), 6);
  EXPECT_TRUE(clock.settle(6, 65'100, 16'500));
  EXPECT_EQ(clock.stalls().longest[0].seq, 6);
  EXPECT_EQ(clock.stalls().longest[0].wall_ns, 65'100 - 16'000);
  EXPECT_EQ(clock.tick_ns(7), 66'100);
}

// The run of 2026-12-22 (demo seek, plant and controller on CPU 1, the controller above): a stall
// at 5 re-anchors t_5 to y_5's send, 65,200; then the VM froze again 4,800 ns before the controller
// got to y_5, with the plant on the CPU (spinning after its publish), so the controller's answer,
// 100 ns of its own work, went out at 70,100 and the plant took it at 70,300. On the wall the
// answer came after t_6 .. t_9 (four misses, as the run counted); on the dilated timeline nothing
// was late.
PlantWait wait_of(int64_t from, int64_t woke, int64_t cpu, int64_t polled, int64_t slept = 0) {
  PlantWait w;
  w.from_ns = from;
  w.woke_ns = woke;
  w.cpu_ns = cpu;
  w.polled_ns = polled;
  w.slept_ns = slept;
  return w;
}

TEST(SampleClock, AFreezeOfTheSharedCpuAfterAStallIsTheEmulatorsNotTheControllersMisses) {
  SampleClock clock(T, t0);
  EXPECT_EQ(clock.last_due(5, 65'000, 14'500, 99), 5);
  ASSERT_TRUE(clock.settle(5, 65'200, 14'500));
  ASSERT_EQ(clock.tick_ns(6), 66'200);
  // The wait from y_5's send: woke at 70,300; the plant's CPU clock ran 5,000 ns (the 4,800 ns it
  // was frozen on its CPU and 200 of its own work), 100 ns of it in polls.
  const PlantWait w = wait_of(65'200, 70'300, 5'000, 100);
  const int64_t arrival = control_arrival_ns(70'100, 65'250, 70'300);
  ASSERT_EQ(arrival, 70'100);
  EXPECT_EQ(held_ns(w, true), 4'900);
  // The rule without the hold: ticks 6 .. 9 (t_9 = 69,200 < 70,100) would be the controller's
  // misses.
  SampleClock unheld = clock;
  EXPECT_EQ(unheld.last_due(6, 70'300, arrival, 99), 9);
  // The world waited the hold: t_6 = 66,200 + 4,900 = 71,100, after the wake-up; the plant waits
  // for it, and the answer, there since 70,100, is in time: one tick, no miss.
  ASSERT_TRUE(clock.hold_over(6, 70'300, held_ns(w, true)));
  EXPECT_EQ(clock.tick_ns(6), 71'100);
  EXPECT_EQ(clock.last_due(6, 71'100, arrival, 99), 6);
  EXPECT_FALSE(clock.hold_over(6, 71'100, 0)) << "the wait for the re-anchored tick holds nothing";
  EXPECT_FALSE(clock.settle(6, 71'150, arrival));
  EXPECT_EQ(clock.stalls().count, 2);
  EXPECT_EQ(clock.stalls().total_ns, 50'200 + 4'900);
  EXPECT_EQ(clock.stalls().longest[1].seq, 6);
}

TEST(SampleClock, TheControllersOwnOverrunOnTheSharedCpuStaysItsMisses) {
  SampleClock clock(T, t0);
  ASSERT_TRUE(clock.settle(5, 65'200, 14'500));
  // The same wall times, but the plant was off its CPU while the controller worked 4,800 ns: its
  // CPU clock ran 300 ns (200 of work, 100 polling). Held 200 ns: not a stall, and ticks 6 .. 9 are
  // misses.
  const PlantWait w = wait_of(65'200, 70'300, 300, 100);
  EXPECT_EQ(held_ns(w, true), 200);
  EXPECT_FALSE(clock.hold_over(6, 70'300, held_ns(w, true)));
  EXPECT_EQ(clock.tick_ns(6), 66'200);
  EXPECT_EQ(clock.last_due(6, 70'300, 70'100, 99), 9);
  EXPECT_FALSE(clock.settle(9, 70'400, 70'100));
  EXPECT_EQ(clock.stalls().count, 1);
}

TEST(SampleClock, AStoppedPlantWithTheControllerOnAnotherCpuWaitsForTheAnswerItCouldNotHave) {
  SampleClock clock(T, t0);
  // y_4 out at 14,100; both processes stopped from 14,600 to 70,300 (the plant had polled 500 ns,
  // its CPU clock stopped with it). The controller, stopped before it answered, sends at 70,400.
  const PlantWait w = wait_of(14'100, 70'300, 700, 500);
  EXPECT_EQ(held_ns(w, false), 70'300 - 14'100 - 500);
  // Without the hold the plant would tick 5 .. 60 as misses (no answer at the wake-up).
  SampleClock unheld = clock;
  EXPECT_EQ(unheld.last_due(5, 70'300, kNoArrival, 99), 60);
  // With it: t_5 = 15,000 + 55,700 = 70,700, the 400 ns left of the period when the world stopped
  // at 14,600; the answer at 70,400 is in time.
  ASSERT_TRUE(clock.hold_over(5, 70'300, held_ns(w, false)));
  EXPECT_EQ(clock.tick_ns(5), 70'700);
  EXPECT_EQ(clock.last_due(5, 70'700, 70'400, 99), 5);
  EXPECT_EQ(clock.stalls().longest[0].wall_ns, 55'700);
  EXPECT_EQ(clock.stalls().longest[0].seq, 5);
}

TEST(SampleClock, AStoppedControllerAloneIsMissesWhereverItRuns) {
  SampleClock clock(T, t0);
  // The plant polled the whole wait (14,100 .. 20,300, 6,150 ns of polls, its CPU clock with it):
  // held 50 ns, under a period; no answer: t_5 .. t_10 are misses, on either placement.
  const PlantWait w = wait_of(14'100, 20'300, 6'200, 6'150);
  for (bool shared : {true, false}) {
    EXPECT_LT(held_ns(w, shared), T);
    EXPECT_FALSE(clock.hold_over(5, 20'300, held_ns(w, shared)));
  }
  EXPECT_EQ(clock.last_due(5, 20'300, kNoArrival, 99), 10);
}

TEST(SampleClock, ASleepingClocksPlannedSleepIsNotAHold) {
  // Slept 600 ns as planned (until t_k minus the early wake), the rest of the wait outside the
  // polls is held: 3,000 ns.
  const PlantWait w = wait_of(14'100, 18'000, 200, 300, 600);
  EXPECT_EQ(held_ns(w, false), 18'000 - 14'100 - 300 - 600);
  EXPECT_EQ(held_ns(wait_of(0, 100, 50, 80), true), 0) << "never negative";
}

TEST(SampleClock, ALateFirstWakeUpIsAStallNotSkippedSamples) {
  SampleClock clock(T, t0);
  EXPECT_EQ(clock.last_due(0, 15'000, kAlwaysInTime, 99), 0);
  EXPECT_TRUE(clock.settle(0, 15'100, kAlwaysInTime));
  EXPECT_EQ(clock.tick_ns(1), 16'100);
}

TEST(SampleClock, TheMissedTicksStopAtTheRunsLastSample) {
  SampleClock clock(T, t0);
  EXPECT_EQ(clock.last_due(95, 10'000 + 99'500, kNoArrival, 99), 99);
  EXPECT_EQ(clock.last_due(99, 10'000 + 150'000, kNoArrival, 99), 99);
}

TEST(SampleClock, TheArrivalIsBoundedByThePlantsLooksAndTheSendersStamp) {
  // Polling (looked and taken a poll apart): the take-off bounds it, whatever the send stamp says.
  EXPECT_EQ(control_arrival_ns(100, 150, 160), 150);
  // Asleep or stalled between the looks: the controller's send time is the earliest it can have
  // come.
  EXPECT_EQ(control_arrival_ns(100, 50, 900), 100);
  // A send stamp after the take-off (another host's clock) is not believed.
  EXPECT_EQ(control_arrival_ns(2'000, 50, 900), 900);
}

TEST(EmulatorStallRecord, KeepsTheLongestSixteenLongestFirstAndCountsEveryOne) {
  EmulatorStallRecord r;
  int64_t total = 0;
  for (int64_t i = 0; i < 20; ++i) {
    const int64_t wall = ((i * 7) % 20 + 1) * 1000;  // 1,000 .. 20,000 ns in a shuffled order
    r.add({i, wall});
    total += wall;
  }
  EXPECT_EQ(r.count, 20);
  EXPECT_EQ(r.total_ns, total);
  EXPECT_EQ(r.max_ns, 20'000);
  ASSERT_EQ(r.n_longest, EmulatorStallRecord::kLongest);
  for (int i = 0; i < r.n_longest; ++i)
    EXPECT_EQ(r.longest[static_cast<size_t>(i)].wall_ns, (20 - i) * 1000) << i;
  const nlohmann::json j = nlohmann::json::parse(stall_report_json(r));
  EXPECT_EQ(j["emulator_stalls"], 20);
  EXPECT_DOUBLE_EQ(j["emulator_stall_wall_s"].get<double>(), static_cast<double>(total) * 1e-9);
  EXPECT_DOUBLE_EQ(j["emulator_stall_max_s"].get<double>(), 20e-6);
  EXPECT_EQ(j["emulator_stall_longest"].size(), 16u);
}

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

// A control that arrived after t_k is not applied at tick k (a miss: the older control's
// prediction), and covers the first tick whose time it beat with its own prediction.
TEST(PlantNodeArrival, AControlCountsOnlyForTicksWhoseTimeItBeat) {
  PlantEmulator emulator = make_emulator();
  PlantNode node{emulator, {.samples = 100, .initial_position = 1000.0}};
  EXPECT_EQ(node.answer_arrival_ns(), kAlwaysInTime) << "nothing to answer before the first tick";
  ASSERT_NE(node.on_tick(0, 10'000), nullptr);
  EXPECT_EQ(node.answer_arrival_ns(), kNoArrival);
  ASSERT_EQ(node.on_control(control(0, 0.3, {0.4}), 10'500), ControlVerdict::accepted);
  EXPECT_EQ(node.answer_arrival_ns(), 10'500);
  EXPECT_DOUBLE_EQ(node.on_tick(1, 11'000)->applied_u, 0.3);
  EXPECT_EQ(node.counts().deadline_misses, 0);
  // The answer to 1 arrives at 12,100, after t_2 = 12,000.
  ASSERT_EQ(node.on_control(control(1, 0.5, {0.6}), 12'100), ControlVerdict::accepted);
  EXPECT_EQ(node.answer_arrival_ns(), 12'100);
  const PlantSample* s = node.on_tick(2, 12'000);
  EXPECT_TRUE(s->control_missed);
  EXPECT_TRUE(s->control_predicted);
  EXPECT_DOUBLE_EQ(s->applied_u, 0.4) << "the answer to 0's prediction for the period after 1";
  EXPECT_EQ(node.in_force().seq, 0);
  // Tick 3 (t_3 = 13,000): the answer to 1 had come by then; its prediction covers the period
  // after 2.
  s = node.on_tick(3, 13'000);
  EXPECT_TRUE(s->control_predicted);
  EXPECT_DOUBLE_EQ(s->applied_u, 0.6);
  EXPECT_EQ(node.in_force().seq, 1);
  EXPECT_EQ(node.counts().deadline_misses, 2);
  // An answer from before a control already pending is stale, whatever its arrival.
  ASSERT_EQ(node.on_control(control(3, 0.7), 14'500), ControlVerdict::accepted);
  EXPECT_EQ(node.on_control(control(3, 0.8), 13'500), ControlVerdict::duplicate);
  EXPECT_TRUE(node.answered());
  EXPECT_TRUE(node.on_tick(4, 14'000)->control_missed) << "the answer to 3 came after t_4";
  // Tick 5: the answer to 3 is in force now, but it carries nothing for the period after 4: held.
  const PlantSample* held = node.on_tick(5, 15'000);
  EXPECT_FALSE(held->control_predicted);
  EXPECT_DOUBLE_EQ(held->applied_u, 0.6);
  EXPECT_EQ(node.in_force().seq, 3);
}

}  // namespace
}  // namespace hddservo::plant
