// The plant process's loop pieces (processes/plant_process.hpp) over a recording transport, on the
// demo scenario's plant: the due ticks published (the newest to the controller, all to the truth),
// the controls stamped and handed to the node, the clocked wait, the loop counters, the connection.
#include "processes/plant_process.hpp"

#include <gtest/gtest.h>

#include "recording_transport.hpp"

namespace hddservo {
namespace {

using transport::HotChannel;

const std::string kDemo = std::string(HDD_SOURCE_DIR) + "/config/scenarios/demo.yaml";

struct PlantParts {
  scenario::ScenarioSpec spec = scenario::load_scenario(kDemo);
  std::unique_ptr<plant::PlantEmulator> emulator = scenario::build_plant(spec);
  plant::PlantNodeConfig config = scenario::plant_node_config(spec);
  plant::PlantNode node{*emulator, config};
  RecordingTransport bus;
  TickPublisher out{bus, config.launch_key};
  plant::SensorFault sensor{plant::SensorFaultConfig{}};
  TimingReporter reporter{"plant", kPlant, 40'000, false};
  scenario::PlantMissRecorder misses;
};

TEST(PlantTicks, MissedTicksGoToTheTruthOnlyAndTheNewestToTheControllerAtItsTickTime) {
  PlantParts p;
  const int64_t period = 40'000, t0 = 1'000'000'000;
  plant::SampleClock clock(period, t0);
  PlantTicks ticks{p.node, clock, p.out, p.sensor, p.reporter, p.misses, false};
  plant::PlantWait since_sent{};
  // Woken 2.5 periods after t_0 with no control: samples 0, 1 and 2 are due at once.
  ticks.run(0, 2, t0 + 5 * period / 2, plant::kNoArrival, since_sent);
  EXPECT_EQ(p.node.last_published(), 2);
  const auto positions = p.bus.sent<hddservo::position_t>(HotChannel::position);
  ASSERT_EQ(positions.size(), 1u);  // y_0 and y_1 are past: only y_2 wakes the controller
  EXPECT_EQ(positions[0].seq, 2);
  EXPECT_EQ(positions[0].t_sample_ns, clock.tick_ns(2));
  EXPECT_EQ(positions[0].misses, p.node.counts().deadline_misses);
  EXPECT_GT(since_sent.from_ns, 0);  // the wait for sample 3 begins as y_2 goes out
  p.out.flush();
  const auto truth = p.bus.sent<hddservo::plant_truth_t>(HotChannel::truth);
  ASSERT_EQ(truth.size(), 1u);
  EXPECT_EQ(truth[0].seq, 0);
  EXPECT_EQ(truth[0].n, 3);  // every tick that ran
}

TEST(PlantTicks, ALockstepTickCarriesTheWakeUpAsItsSampleTime) {
  PlantParts p;
  plant::SampleClock clock(0, 0);
  PlantTicks ticks{p.node, clock, p.out, p.sensor, p.reporter, p.misses, true};
  plant::PlantWait since_sent{};
  ticks.run(0, 0, 777'000, plant::kAlwaysInTime, since_sent);
  const auto positions = p.bus.sent<hddservo::position_t>(HotChannel::position);
  ASSERT_EQ(positions.size(), 1u);
  EXPECT_EQ(positions[0].seq, 0);
  EXPECT_EQ(positions[0].t_sample_ns, 777'000);
  EXPECT_EQ(since_sent.from_ns, 0);  // lockstep has no wait to begin
}

TEST(PlantLoopCounts, ACycleIsAPublishedSampleAndAMissingInputADeadlineMiss) {
  PlantParts p;
  plant::SampleClock clock(40'000, 1'000'000'000);
  PlantTicks ticks{p.node, clock, p.out, p.sensor, p.reporter, p.misses, false};
  plant::PlantWait since_sent{};
  ticks.run(0, 3, clock.tick_ns(3), plant::kNoArrival, since_sent);
  const plant::PlantNodeCounts& c = p.node.counts();
  ASSERT_GT(c.deadline_misses, 0);
  const LoopCounters::Snapshot s = plant_loop_counts(p.node);
  EXPECT_EQ(s.cycles, 4);
  EXPECT_EQ(s.last_seq, 3);
  EXPECT_EQ(s.deadline_misses, c.deadline_misses);
  EXPECT_EQ(s.missing_inputs, c.deadline_misses);
  EXPECT_EQ(s.overruns, c.skipped);
  EXPECT_EQ(s.refused_inputs, c.refused());
}

hddservo::control_t control_answering(uint64_t key, int64_t seq) {
  ControlAnswer a;
  a.seq = seq;
  a.sender_id = kController;
  a.t_sent_ns = monotonic_ns();
  a.launch_key = key;
  hddservo::control_t m{};
  transport::reserve_arrays(m);
  transport::to_message(a, m);
  return m;
}

TEST(PlantControls, AControlGoesToTheNodeAndBytesOfAnotherTypeAreCountedAsWrongType) {
  PlantParts p;
  std::atomic<int64_t> wrong_type{0};
  PlantControls controls(p.bus, p.node, true, wrong_type, p.misses);
  ASSERT_NE(p.node.on_tick(0), nullptr);
  EXPECT_FALSE(p.node.answered());
  p.bus.deliver(HotChannel::control, control_answering(p.config.launch_key, 0));
  EXPECT_TRUE(p.node.answered());
  EXPECT_EQ(p.node.counts().accepted, 1);
  p.bus.deliver_bytes(HotChannel::control, {1, 2, 3});
  EXPECT_EQ(wrong_type.load(), 1);
}

TEST(PlantControls, ADrainRemembersWhenItStarted) {
  PlantParts p;
  std::atomic<int64_t> wrong_type{0};
  PlantControls controls(p.bus, p.node, false, wrong_type, p.misses);
  const int64_t before = monotonic_ns();
  controls.ring.take();
  EXPECT_EQ(p.bus.dispatches, 1);
  EXPECT_GE(controls.ring.looked_ns, before);
  EXPECT_LE(controls.ring.looked_ns, monotonic_ns());
}

TEST(WaitForSample, WakesAtTheSampleTimeHavingTakenTheControlsOnTheWay) {
  PlantParts p;
  std::atomic<int64_t> wrong_type{0};
  PlantControls controls(p.bus, p.node, false, wrong_type, p.misses);
  const int64_t period = 2'000'000;  // 2 ms, not real time: only the order of times is asserted
  plant::SampleClock clock(period, monotonic_ns() + 3'000'000);
  plant::PlantWait since_sent = begin_wait(monotonic_ns());
  const int64_t woke = wait_for_sample(clock, 0, 500'000, false, true, controls.ring, since_sent);
  EXPECT_GE(woke, clock.tick_ns(0));
  EXPECT_EQ(since_sent.woke_ns, woke);
  EXPECT_GE(p.bus.dispatches, 1);            // at least the take on waking
  EXPECT_GE(controls.ring.looked_ns, woke);  // the last drain started after the wake-up
}

TEST(ConnectPlantChannels, OffersPositionAndTruthAndRefusesAMissingController) {
  RecordingTransport bus;
  connect_plant_channels(bus);
  EXPECT_EQ(bus.advertised, (std::vector<HotChannel>{HotChannel::position, HotChannel::truth}));
  RecordingTransport alone;
  alone.peers_connected = false;
  EXPECT_THROW(connect_plant_channels(alone), TransportError);
}

}  // namespace
}  // namespace hddservo
