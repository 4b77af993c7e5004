// The controller node's rules (controller/controller_node.hpp), driven with a fake clock and
// in-memory messages. The law is a recorder with a known output (u = r - y), so each test can see
// exactly which sample the node answered, with which reference, and how many samples it was told
// were skipped.
#include "controller/controller_node.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "common/config.hpp"
#include "controller/pd_lead.hpp"
#include "plant/emulator.hpp"
#include "plant/model.hpp"
#include "plant/safety.hpp"

namespace hddservo::controller {
namespace {

struct Seen {
  int64_t seq;
  double measured, reference;
  bool reference_missing;
  int64_t skipped;
  int ahead_count;
};

class RecordingLaw final : public ControlLaw {
 public:
  std::string name() const override { return "recorder"; }
  void reset(double position) override { reset_at = position; }
  UpdateStatus update(const ControlInput& in, ControlOutput& out) noexcept override {
    seen.push_back({in.seq, in.measured, in.reference.position, in.reference_missing, in.skipped,
                    in.ahead_count});
    out.n_u = 1;
    out.u[0] = in.reference.position - in.measured;
    out.n_ahead = 2;
    return UpdateStatus::ok;
  }
  std::vector<Seen> seen;
  double reset_at = -1.0;
};

constexpr int64_t kPeriod = 200'000;  // T' = 200 us (5 kHz)

MeasuredPosition y(int64_t k, double v, int32_t sender = kPlant) {
  MeasuredPosition m;
  m.seq = k;
  m.sender_id = sender;
  m.t_sample_ns = k * kPeriod;
  m.position = v;
  return m;
}

ReferenceRun r(int64_t first, int64_t last, double position, int32_t sender = kRefgen) {
  ReferenceRun m;
  m.seq = first;
  m.last_seq = last;
  m.sender_id = sender;
  m.ref.position = m.ref.target = position;
  return m;
}

struct Fixture {
  RecordingLaw law;
  ControllerNode node{law, {.samples = 1000, .initial_position = 5.0, .period_ns = kPeriod}};
};

TEST(ControllerNode, AnswersWithTheReferenceForTheSampleFromTheTable) {
  Fixture f;
  EXPECT_DOUBLE_EQ(f.law.reset_at, 5.0);
  f.node.on_reference(r(0, 9, 10.0));
  f.node.on_position(y(0, 4.0), 0);
  const ControlAnswer& a = f.node.answer();
  EXPECT_EQ(a.seq, 0);
  EXPECT_EQ(a.sender_id, kController);
  EXPECT_DOUBLE_EQ(a.out.u[0], 6.0);
  EXPECT_DOUBLE_EQ(a.error, 6.0);
  EXPECT_EQ(f.law.seen[0].ahead_count, kMaxAhead);  // r_1 .. r_8 are in the table
  EXPECT_EQ(a.out.n_ahead, 2);
}

TEST(ControllerNode, AMissingReferenceHoldsTheLastOneAndIsCounted) {
  Fixture f;
  f.node.on_position(y(0, 4.0), 0);  // nothing streamed yet: the initial position is held
  f.node.answer();
  EXPECT_TRUE(f.law.seen[0].reference_missing);
  EXPECT_DOUBLE_EQ(f.law.seen[0].reference, 5.0);
  f.node.on_reference(r(1, 1, 7.0));
  f.node.on_position(y(1, 4.0), kPeriod);
  f.node.answer();
  f.node.on_position(y(2, 4.0), 2 * kPeriod);  // r_2 never came: r_1 is held
  const int32_t missing_in_message = f.node.answer().missing_refs;
  EXPECT_FALSE(f.law.seen[1].reference_missing);
  EXPECT_TRUE(f.law.seen[2].reference_missing);
  EXPECT_DOUBLE_EQ(f.law.seen[2].reference, 7.0);
  EXPECT_EQ(f.node.counts().missing_references, 2);
  EXPECT_EQ(missing_in_message, 2);
}

TEST(ControllerNode, AfterAStallItAnswersTheNewestSampleAndCountsTheSupersededOnes) {
  Fixture f;
  f.node.on_reference(r(0, 999, 0.0));
  f.node.on_position(y(0, 0.0), 0);
  f.node.answer();
  // A 1 s stall: the backlog of 5000 positions is handed over at once, then one answer.
  const int64_t now = 5001 * kPeriod;
  for (int64_t k = 1; k <= 5000 && k < 1000; ++k) f.node.on_position(y(k, 0.0), now);
  const ControlAnswer& a = f.node.answer();
  EXPECT_EQ(a.seq, 999);
  EXPECT_EQ(f.law.seen.size(), 2u);
  EXPECT_EQ(f.law.seen[1].skipped, 998);
  EXPECT_EQ(f.node.counts().superseded, 998);
  EXPECT_FALSE(f.node.has_pending());
}

// A gap no position arrived for (the plant on a shared CPU ran the overdue ticks at once and
// published the newest), and a gap with both: each is told as skipped samples alike, since over
// either the plant ran every period (law.hpp, ControlInput::skipped).
TEST(ControllerNode, AGapIsToldAsSkippedSamplesWhetherItsPositionsNeverArrivedOrWereSuperseded) {
  Fixture f;
  f.node.on_reference(r(0, 999, 0.0));
  f.node.on_position(y(0, 0.0), 0);
  f.node.answer();
  f.node.on_position(y(4, 0.0), 4 * kPeriod);  // 1, 2, 3 never published
  f.node.answer();
  EXPECT_EQ(f.law.seen[1].skipped, 3);
  f.node.on_position(y(6, 0.0), 7 * kPeriod);  // 5 never published, 6 superseded by 7
  f.node.on_position(y(7, 0.0), 7 * kPeriod);
  f.node.answer();
  EXPECT_EQ(f.law.seen[2].skipped, 2);
  EXPECT_EQ(f.node.counts().superseded, 1);
}

// The head's estimate (controller_node.hpp, (R)) through a miss of 12 and of 20 samples, longer
// than the plan, none of whose positions arrived: the plant ran every period of the gap, u_0, the
// two predictions, then the last held, each clamped to the amplifier's +-U (plant_node.hpp). A law
// with a known plan (u = 0.3 A, predictions 0.45 and 0.7 A, the last beyond U) and a rigid body
// run on those inputs in the test: the position after the gap matches the estimate's prediction,
// so the estimate is that body's state and the centre of the reach one period on is p + v T, to
// 1e-9 relative. An estimate that stopped after the plan is 10 to 18 held periods behind.
class PlanLaw final : public ControlLaw {
 public:
  std::string name() const override { return "plan"; }
  void reset(double) override {}
  UpdateStatus update(const ControlInput&, ControlOutput& out) noexcept override {
    out.n_u = 1;
    out.u[0] = 0.3;
    out.n_ahead = 2;
    out.u_ahead[0][0] = 0.45;
    out.u_ahead[1][0] = 0.7;
    return UpdateStatus::ok;
  }
};

TEST(ControllerNode, TheHeadsEstimateRunsEveryPeriodOfAMissLongerThanThePlanWithTheHeldInput) {
  constexpr double kK = 3.7449e9, kU = 0.5, kT = 2e-4;  // [track/(s^2 A)], [A], [s]
  for (const int64_t gap : {12, 20}) {
    SCOPED_TRACE("gap " + std::to_string(gap));
    PlanLaw law;
    ControllerNodeConfig config{.samples = 1000, .initial_position = 100.0, .period_ns = kPeriod};
    config.reach_acceleration = kK;
    config.reach_input_limit = kU;
    config.sample_time_s = kT;
    ControllerNode node(law, config);
    node.on_reference(r(0, 999, 100.0));
    // The body at rest at 100 tracks: u_0 over period 0, then the plan, then its last input held.
    double p = 100.0, v = 0.0;
    auto run = [&](double u) {
      const double a = kK * std::clamp(u, -kU, kU);
      p += v * kT + 0.5 * a * kT * kT;
      v += a * kT;
    };
    ASSERT_EQ(node.on_position(y(0, p), 0), InputVerdict::accepted);
    (void)node.answer();
    run(0.3);
    for (int64_t j = 0; j < gap; ++j) run(j == 0 ? 0.45 : 0.7);
    const int64_t k = gap + 1;
    ASSERT_EQ(node.on_position(y(k, p), k * kPeriod), InputVerdict::accepted);
    (void)node.answer();
    double centre = 0.0, half_width = 0.0;
    ASSERT_TRUE(node.reach(k + 1, centre, half_width));
    EXPECT_NEAR(centre, p + v * kT, 1e-9 * (p + v * kT));
    EXPECT_GT(v * kT, 1.0) << "the held input moved the head";
  }
}

TEST(ControllerNode, RefusesFarFuturePositionsSoTheRealOnesKeepBeingAnswered) {
  Fixture f;
  f.node.on_reference(r(0, 999, 0.0));
  f.node.on_position(y(0, 0.0), 0);
  f.node.answer();
  EXPECT_EQ(f.node.on_position(y(1'000'000'000'000, 0.0), kPeriod), InputVerdict::out_of_run);
  // Inside the run, but further ahead than the time passed allows (1 period + slack): a rogue.
  EXPECT_EQ(f.node.on_position(y(500, 0.0), kPeriod), InputVerdict::future);
  for (int64_t k = 1; k < 50; ++k) {
    EXPECT_EQ(f.node.on_position(y(k, 0.0), k * kPeriod), InputVerdict::accepted) << k;
    EXPECT_EQ(f.node.answer().seq, k);
  }
  EXPECT_EQ(f.node.counts().position_future, 1);
  EXPECT_EQ(f.node.counts().position_out_of_run, 1);
}

TEST(ControllerNode, TheWindowFollowsTheTimeThatPassed) {
  Fixture f;
  f.node.on_position(y(0, 0.0), 0);
  f.node.answer();
  // 300 periods later a jump of 300 samples is honest (a plant overrun, or a stall of this
  // process).
  EXPECT_EQ(f.node.on_position(y(300, 0.0), 300 * kPeriod), InputVerdict::accepted);
  // ... but at the same moment, no sample beyond 300 + slack exists yet.
  EXPECT_EQ(f.node.on_position(y(300 + 64 + 1, 0.0), 300 * kPeriod), InputVerdict::future);
  EXPECT_EQ(f.node.on_position(y(300 + 64, 0.0), 300 * kPeriod), InputVerdict::accepted);
}

// A stall whose backlog lost messages (the socket buffer overflowed): the backlog is handed over at
// one instant, then the live samples follow a gap of thousands. They are honest and must be
// answered; a window that measured time from the last accepted message refused every one of them
// (seen in a launch with the controller stopped for 1 s: 20,780 positions refused, 26,030 plant
// misses).
TEST(ControllerNode, AGapAfterAStalledBacklogIsAcceptedAndTheLiveSamplesFollow) {
  Fixture f;
  for (int64_t k = 0; k <= 10; ++k) {
    ASSERT_EQ(f.node.on_position(y(k, 0.0), k * kPeriod), InputVerdict::accepted);
    f.node.answer();
  }
  const int64_t resumed = 900 * kPeriod;  // the controller runs again at t_900
  for (int64_t k = 11; k <= 100; ++k)
    ASSERT_EQ(f.node.on_position(y(k, 0.0), resumed), InputVerdict::accepted) << k;
  for (int64_t k = 895; k < 999; ++k) {  // 101 .. 894 were dropped; the live ones come on time
    const int64_t arrival = std::max(resumed, k * kPeriod);
    EXPECT_EQ(f.node.on_position(y(k, 0.0), arrival), InputVerdict::accepted) << k;
    f.node.answer();
  }
  EXPECT_EQ(f.node.last_answered(), 998);
  EXPECT_EQ(f.node.counts().position_future, 0);
}

TEST(ControllerNode, RefusesStaleNonFiniteAndWrongSenderInputs) {
  Fixture f;
  f.node.on_position(y(3, 0.0), 0);
  f.node.answer();
  EXPECT_EQ(f.node.on_position(y(3, 0.0), 0), InputVerdict::old);  // a duplicate
  EXPECT_EQ(f.node.on_position(y(2, 0.0), 0), InputVerdict::old);
  EXPECT_EQ(f.node.on_position(y(-1, 0.0), 0), InputVerdict::out_of_run);
  EXPECT_EQ(f.node.on_position(y(4, std::numeric_limits<double>::quiet_NaN()), 0),
            InputVerdict::not_finite);
  EXPECT_EQ(f.node.on_position(y(4, 0.0, kRefgen), 0), InputVerdict::wrong_sender);
  ReferenceRun nan_ref = r(4, 4, 0.0);
  nan_ref.ref.feedforward = std::numeric_limits<double>::infinity();
  EXPECT_EQ(f.node.on_reference(nan_ref), InputVerdict::not_finite);
  EXPECT_EQ(f.node.on_reference(r(4, 4, 1.0, kPlant)), InputVerdict::wrong_sender);
  EXPECT_EQ(f.node.on_reference(r(9, 4, 1.0)), InputVerdict::bad_range);
  EXPECT_EQ(f.node.on_reference(r(1000 + ControllerNode::kReferenceTable,
                                  1000 + ControllerNode::kReferenceTable, 1.0)),
            InputVerdict::out_of_run);
  EXPECT_FALSE(f.node.has_pending());
  const ControllerNodeCounts& c = f.node.counts();
  EXPECT_EQ(c.refused_positions(), 5);
  EXPECT_EQ(c.refused_references(), 4);
  // None of them reached the law, and a valid position after them is answered.
  EXPECT_EQ(f.node.on_position(y(4, 1.0), 0), InputVerdict::accepted);
  EXPECT_EQ(f.node.answer().seq, 4);
  EXPECT_EQ(f.law.seen.size(), 2u);
}

TEST(ControllerNode, CountsAnswersSentAfterTheirDeadline) {
  Fixture f;
  f.node.on_position(y(0, 0.0), 0);
  f.node.answer();
  f.node.sent(kPeriod);  // exactly at t_1: in time
  f.node.on_position(y(1, 0.0), kPeriod);
  f.node.answer();
  f.node.sent(2 * kPeriod + 1);  // 1 ns after t_2
  EXPECT_EQ(f.node.counts().late, 1);
}

TEST(ControllerNode, PredictionsAreDroppedWhenControlAheadIsOff) {
  RecordingLaw law;
  ControllerNode node(law, {.samples = 10, .send_predictions = false});
  node.on_position(y(0, 0.0), 0);
  EXPECT_EQ(node.answer().out.n_ahead, 0);
}

// A position or a reference with another key than the launch's (common/launch_key.hpp) is refused
// as bad_key, whatever its sender and seq; the answer carries the launch's key.
TEST(ControllerNode, InputsWithAnotherLaunchKeyAreRefusedAndTheAnswerCarriesTheLaunchs) {
  RecordingLaw law;
  ControllerNode node{
      law, {.samples = 1000, .initial_position = 5.0, .period_ns = kPeriod, .launch_key = 0xabc}};
  ReferenceRun ref = r(0, 9, 10.0);
  EXPECT_EQ(node.on_reference(ref), InputVerdict::bad_key);
  ref.launch_key = 0xabc;
  EXPECT_EQ(node.on_reference(ref), InputVerdict::accepted);
  MeasuredPosition spoof = y(0, 54.0);
  EXPECT_EQ(node.on_position(spoof, 0), InputVerdict::bad_key);
  MeasuredPosition real = y(0, 4.0);
  real.launch_key = 0xabc;
  EXPECT_EQ(node.on_position(real, 0), InputVerdict::accepted);
  const ControlAnswer& a = node.answer();
  EXPECT_DOUBLE_EQ(a.out.u[0], 6.0);
  EXPECT_EQ(a.launch_key, 0xabcu);
  EXPECT_EQ(node.counts().position_bad_key, 1);
  EXPECT_EQ(node.counts().reference_bad_key, 1);
  EXPECT_EQ(node.counts().refused_positions(), 1);
  EXPECT_EQ(node.counts().refused_references(), 1);
}

// Plausibility (controller_node.hpp, (R)): the skeleton plant (5 kHz, K = kv ky = 3.7449e9
// track/(s^2 A), amplifier limit 0.5 A) closed by pd_lead through the node. A 1,000-track seek at
// full current is accepted sample by sample (no real position is ever implausible); settled at
// 1,500 the head's reach one period on is 1,500 +- (½ K U T^2 + m) = 37.45 + 2 tracks, computed
// here from the plant's parameters; a spoofed position with the plant's sender and the next seq, 50
// tracks off, arriving before the real one, is refused and counted as implausible, the real one is
// answered, and the head stays on its track.
TEST(ControllerNode, APositionBeyondTheHeadsReachIsRefusedAndTheRealOneAnswered) {
  const std::string root = HDD_SOURCE_DIR;
  auto plant = plant::make_plant_model(
      Config::load_file(root + "/config/plants/skeleton_double_integrator.yaml"));
  LawContext ctx(plant->design_model());
  PdLeadLaw law(
      load_pd_lead(Config::load_file(root + "/config/controllers/pd_lead_skeleton.yaml"), ctx));
  constexpr double kK = 951.2 * 3.937e6, kU = 0.5, kT = 2e-4, kMargin = 2.0;
  ControllerNodeConfig config{.samples = 10000, .initial_position = 500.0, .period_ns = kPeriod};
  config.reach_acceleration = measured_acceleration_constant(ctx.model);
  config.reach_input_limit = plant->info().input_limit;
  config.sample_time_s = plant->info().sample_time_s;
  ASSERT_NEAR(config.reach_acceleration, kK, 1e-6 * kK);
  ASSERT_EQ(config.reach_input_limit, kU);
  ASSERT_EQ(config.reach_margin, kMargin);
  ControllerNode node(law, config);
  node.on_reference(r(0, 9, 500.0));
  node.on_reference(r(10, 9999, 1500.0));
  plant->reset(500.0);
  const double d[1] = {0.0};
  double largest_u = 0.0;
  auto run = [&](int64_t k) {
    const ControlAnswer& a = node.answer();
    EXPECT_EQ(a.seq, k);
    largest_u = std::max(largest_u, std::abs(a.out.u[0]));
    const double u[1] = {std::clamp(a.out.u[0], -kU, kU)};
    plant->advance(u, d, 1);
  };
  int64_t k = 0;
  for (; k < 400; ++k) {
    ASSERT_EQ(node.on_position(y(k, plant->position()), k * kPeriod), InputVerdict::accepted)
        << "k = " << k;
    run(k);
  }
  EXPECT_GT(largest_u, kU) << "the seek saturated the amplifier";
  EXPECT_EQ(node.counts().position_implausible, 0);
  ASSERT_NEAR(plant->position(), 1500.0, 0.01) << "settled";
  double centre = 0.0, half_width = 0.0;
  ASSERT_TRUE(node.reach(k, centre, half_width));
  EXPECT_NEAR(centre, plant->position(), 0.01);
  // K is measured on the plant's response (plant_design.hpp), 5e-8 off kv ky: 2e-6 track here.
  EXPECT_NEAR(half_width, 0.5 * kK * kU * kT * kT + kMargin, 1e-5);
  EXPECT_EQ(node.on_position(y(k, plant->position() + 50.0), k * kPeriod),
            InputVerdict::implausible);
  EXPECT_EQ(node.on_position(y(k, centre + half_width + 0.01), k * kPeriod),
            InputVerdict::implausible);
  EXPECT_EQ(node.counts().position_implausible, 2);
  EXPECT_FALSE(node.has_pending());
  ASSERT_EQ(node.on_position(y(k, plant->position()), k * kPeriod), InputVerdict::accepted);
  for (; k < 450; ++k) {
    if (k > 400) {
      ASSERT_EQ(node.on_position(y(k, plant->position()), k * kPeriod), InputVerdict::accepted);
    }
    run(k);
  }
  EXPECT_NEAR(plant->position(), 1500.0, 0.01) << "the head stayed on its track";
  EXPECT_EQ(node.counts().refused_positions(), 2);
}

// The plant's emergency retract (controller_node.hpp, (Rr)) on the skeleton plant (watchdog 5 ms =
// 25 samples, v_r = 5e5 track/s, u_r = 0.125 A, ramp at 100,500): settled on track 1,500 under
// pd_lead, the controller stalls for W + 5 samples (the plant holds its input W periods, then
// latches the retract) and comes back answering every sample while the retract, ignoring its
// controls, carries the head 99,000 tracks to the ramp and parks it. Every real position of the
// retract is accepted (none implausible); the reach is then widened by at least v_r T + 4 K (U +
// u_r) T^2 (computed here from the plant file), and a position just outside it on either side is
// refused, one just inside accepted. Before the stall the reach is (R)'s own, ½ K U T^2 + m.
TEST(ControllerNode,
     RealPositionsOfThePlantsRetractAreAcceptedAndAJumpBeyondTheWidenedReachIsRefused) {
  const std::string root = HDD_SOURCE_DIR;
  const Config plant_file =
      Config::load_file(root + "/config/plants/skeleton_double_integrator.yaml");
  auto model = plant::make_plant_model(plant_file);
  const plant::SafetyConfig safety = plant::read_safety_config(plant_file, model->info());
  LawContext ctx(model->design_model());
  PdLeadLaw law(
      load_pd_lead(Config::load_file(root + "/config/controllers/pd_lead_skeleton.yaml"), ctx));
  plant::PlantEmulator emulator(std::move(model), plant::DisturbanceSet{}, safety);
  constexpr double kT = 2e-4, kMargin = 2.0;
  ControllerNodeConfig config{.samples = 100000, .initial_position = 1500.0, .period_ns = kPeriod};
  config.reach_acceleration = measured_acceleration_constant(ctx.model);
  config.reach_input_limit = emulator.info().input_limit;
  config.sample_time_s = emulator.info().sample_time_s;
  config.watchdog_samples = safety.watchdog_samples;
  config.retract_velocity = safety.retract_velocity;
  config.retract_input_limit = safety.retract_input_limit;
  ASSERT_EQ(config.watchdog_samples, 25);
  ASSERT_EQ(config.retract_velocity, 5e5);
  ASSERT_EQ(config.retract_input_limit, 0.125);
  const double K = config.reach_acceleration, U = config.reach_input_limit,
               ur = config.retract_input_limit;
  ControllerNode node(law, config);
  node.on_reference(r(0, 99999, 1500.0));
  emulator.start(1500.0);
  int64_t k = 0;
  auto answer_and_step = [&] {
    const ControlAnswer& a = node.answer();
    EXPECT_EQ(a.seq, k);
    emulator.step(a.out.u, a.out.n_u, plant::AppliedInput::control);
  };
  for (; k < 200; ++k) {
    ASSERT_EQ(node.on_position(y(k, emulator.last().measured), k * kPeriod), InputVerdict::accepted)
        << k;
    answer_and_step();
  }
  double centre = 0.0, half_width = 0.0;
  ASSERT_TRUE(node.reach(k, centre, half_width));
  EXPECT_FALSE(node.retract_possible());
  EXPECT_NEAR(half_width, 0.5 * K * U * kT * kT + kMargin, 1e-9);
  // The stall: W periods held, then the retract latched.
  for (int64_t s = 0; s < config.watchdog_samples + 5; ++s, ++k) {
    if (s < config.watchdog_samples)
      emulator.step(nullptr, 0, plant::AppliedInput::held);
    else
      emulator.step_retract();
  }
  int64_t parked_at = -1;
  for (; parked_at < 0 || k < parked_at + 200; ++k) {
    ASSERT_LT(k, 5000) << "the retract never parked the head";
    EXPECT_EQ(node.on_position(y(k, emulator.last().measured), k * kPeriod), InputVerdict::accepted)
        << "k = " << k << ", head at " << emulator.last().true_position;
    (void)node.answer();  // its controls are ignored: the plant retracts
    emulator.step_retract();
    if (emulator.parked() && parked_at < 0) parked_at = k;
  }
  EXPECT_EQ(node.counts().position_implausible, 0);
  EXPECT_NEAR(emulator.last().true_position, safety.park_position, 1e-6);
  EXPECT_TRUE(node.retract_possible()) << "the controls are still ignored";
  ASSERT_TRUE(node.reach(k, centre, half_width));
  const double plain = 0.5 * K * U * kT * kT + kMargin;
  EXPECT_GE(half_width - plain, safety.retract_velocity * kT + 4.0 * K * (U + ur) * kT * kT - 1e-9);
  EXPECT_EQ(node.on_position(y(k, centre + half_width + 0.01), k * kPeriod),
            InputVerdict::implausible);
  EXPECT_EQ(node.on_position(y(k, centre - half_width - 0.01), k * kPeriod),
            InputVerdict::implausible);
  EXPECT_EQ(node.counts().position_implausible, 2);
  EXPECT_EQ(node.on_position(y(k, centre + half_width - 0.01), k * kPeriod),
            InputVerdict::accepted);
}

}  // namespace
}  // namespace hddservo::controller
