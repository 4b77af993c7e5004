// The controller node's rules (controller/controller_node.hpp), driven with a fake clock and in-memory
// messages. The law is a recorder with a known output (u = r - y), so each test can see exactly which
// sample the node answered, with which reference, and how many samples it was told were skipped.
#include "controller/controller_node.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <vector>

namespace hddservo::controller {
namespace {

struct Seen {
  int64_t seq;
  double measured, reference;
  bool reference_missing;
  int64_t skipped;
  int ahead_count;
  int64_t unseen;
};

class RecordingLaw final : public ControlLaw {
 public:
  std::string name() const override { return "recorder"; }
  void reset(double position) override { reset_at = position; }
  UpdateStatus update(const ControlInput& in, ControlOutput& out) noexcept override {
    seen.push_back({in.seq, in.measured, in.reference.position, in.reference_missing, in.skipped, in.ahead_count, in.unseen});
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
  EXPECT_EQ(f.law.seen[1].unseen, 0) << "every position of the gap came: the controller was late";
  EXPECT_EQ(f.node.counts().superseded, 998);
  EXPECT_FALSE(f.node.has_pending());
}

// A gap no position arrived for (the plant overran: law.hpp, ControlInput::unseen), and a gap with both.
TEST(ControllerNode, SamplesOfAGapThatNeverArrivedAreToldApartFromSupersededOnes) {
  Fixture f;
  f.node.on_reference(r(0, 999, 0.0));
  f.node.on_position(y(0, 0.0), 0);
  f.node.answer();
  f.node.on_position(y(4, 0.0), 4 * kPeriod);  // 1, 2, 3 never published
  f.node.answer();
  EXPECT_EQ(f.law.seen[1].skipped, 3);
  EXPECT_EQ(f.law.seen[1].unseen, 3);
  f.node.on_position(y(6, 0.0), 7 * kPeriod);  // 5 never published, 6 superseded by 7
  f.node.on_position(y(7, 0.0), 7 * kPeriod);
  f.node.answer();
  EXPECT_EQ(f.law.seen[2].skipped, 2);
  EXPECT_EQ(f.law.seen[2].unseen, 1);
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
  // 300 periods later a jump of 300 samples is honest (a plant overrun, or a stall of this process).
  EXPECT_EQ(f.node.on_position(y(300, 0.0), 300 * kPeriod), InputVerdict::accepted);
  // ... but at the same moment, no sample beyond 300 + slack exists yet.
  EXPECT_EQ(f.node.on_position(y(300 + 64 + 1, 0.0), 300 * kPeriod), InputVerdict::future);
  EXPECT_EQ(f.node.on_position(y(300 + 64, 0.0), 300 * kPeriod), InputVerdict::accepted);
}

// A stall whose backlog lost messages (the socket buffer overflowed): the backlog is handed over at one
// instant, then the live samples follow a gap of thousands. They are honest and must be answered; a window
// that measured time from the last accepted message refused every one of them (seen in a launch with the
// controller stopped for 1 s: 20,780 positions refused, 26,030 plant misses).
TEST(ControllerNode, AGapAfterAStalledBacklogIsAcceptedAndTheLiveSamplesFollow) {
  Fixture f;
  for (int64_t k = 0; k <= 10; ++k) {
    ASSERT_EQ(f.node.on_position(y(k, 0.0), k * kPeriod), InputVerdict::accepted);
    f.node.answer();
  }
  const int64_t resumed = 900 * kPeriod;  // the controller runs again at t_900
  for (int64_t k = 11; k <= 100; ++k) ASSERT_EQ(f.node.on_position(y(k, 0.0), resumed), InputVerdict::accepted) << k;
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
  EXPECT_EQ(f.node.on_position(y(4, std::numeric_limits<double>::quiet_NaN()), 0), InputVerdict::not_finite);
  EXPECT_EQ(f.node.on_position(y(4, 0.0, kRefgen), 0), InputVerdict::wrong_sender);
  ReferenceRun nan_ref = r(4, 4, 0.0);
  nan_ref.ref.feedforward = std::numeric_limits<double>::infinity();
  EXPECT_EQ(f.node.on_reference(nan_ref), InputVerdict::not_finite);
  EXPECT_EQ(f.node.on_reference(r(4, 4, 1.0, kPlant)), InputVerdict::wrong_sender);
  EXPECT_EQ(f.node.on_reference(r(9, 4, 1.0)), InputVerdict::bad_range);
  EXPECT_EQ(f.node.on_reference(r(1000 + ControllerNode::kReferenceTable, 1000 + ControllerNode::kReferenceTable, 1.0)),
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

}  // namespace
}  // namespace hddservo::controller
