// The reference generator's node (refgen/refgen_node.hpp) with a step planner, whose profile is
// known exactly: the first window, refills at lead/2, held targets as runs, seek admission with its
// reasons, seeks that start from a non-zero track, and what happens after a stall or with rogue
// positions.
#include "refgen/refgen_node.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "refgen/planners.hpp"

namespace hddservo::refgen {
namespace {

constexpr int64_t kPeriod = 200'000;

PlantInfo stroke(double last_track) {
  PlantInfo p;
  p.name = "test_plant";
  p.last_track = last_track;
  p.sample_time_s = 2e-4;
  return p;
}

MeasuredPosition y(int64_t k, int32_t sender = kPlant) {
  MeasuredPosition m;
  m.seq = k;
  m.sender_id = sender;
  return m;
}

struct Fixture {
  StepPlanner planner;
  RefgenNode node{planner,
                  stroke(1000.0),
                  {.samples = 10000, .initial_position = 300.0, .lead = 16, .period_ns = kPeriod}};
  std::vector<ReferenceRun> sent;
  void start() {
    node.start_streaming([&](const ReferenceRun& r) { sent.push_back(r); });
  }
  bool position(int64_t k, int64_t now, int32_t sender = kPlant) {
    return node.on_position(y(k, sender), now, [&](const ReferenceRun& r) { sent.push_back(r); });
  }
  // The reference the stream gives sample q (the last run covering it).
  const ReferenceRun* covering(int64_t q) const {
    for (auto it = sent.rbegin(); it != sent.rend(); ++it)
      if (it->seq <= q && q <= it->last_seq) return &*it;
    return nullptr;
  }
};

TEST(RefgenNode, AHeldTargetGoesOutAsOneRunCoveringTheFirstWindow) {
  Fixture f;
  f.start();
  ASSERT_EQ(f.sent.size(), 1u);
  EXPECT_EQ(f.sent[0].seq, 0);
  EXPECT_EQ(f.sent[0].last_seq, 16);
  EXPECT_EQ(f.sent[0].sender_id, kRefgen);
  EXPECT_DOUBLE_EQ(f.sent[0].ref.position, 300.0);  // the initial position is held
  EXPECT_EQ(f.node.next_unstreamed(), 17);
}

TEST(RefgenNode, RefillsWhenLessThanHalfTheLeadIsLeft) {
  Fixture f;
  f.start();
  for (int64_t k = 0; k <= 8; ++k)
    f.position(k, k * kPeriod);  // 17 > k + 8: more than half is left
  EXPECT_EQ(f.sent.size(), 1u);
  f.position(9, 9 * kPeriod);  // 17 <= 9 + 8: refill to 9 + 16
  EXPECT_EQ(f.node.next_unstreamed(), 26);
  ASSERT_EQ(f.sent.size(), 2u);
  EXPECT_EQ(f.sent[1].seq, 17);
  EXPECT_EQ(f.sent[1].last_seq, 25);
}

TEST(RefgenNode, ASeekFromANonZeroTrackStartsAtItsSampleFromTheLastTarget) {
  Fixture f;
  const SeekDecision d =
      f.node.on_seek({.id = 7, .sender_id = kLauncher, .start_seq = 20, .target = 700.0});
  ASSERT_TRUE(d.accepted) << d.text;
  EXPECT_EQ(d.start_seq, 20);
  EXPECT_DOUBLE_EQ(d.from, 300.0);
  f.start();
  for (int64_t k = 0; k <= 40; ++k) f.position(k, k * kPeriod);
  EXPECT_DOUBLE_EQ(f.covering(19)->ref.position, 300.0);
  EXPECT_DOUBLE_EQ(f.covering(20)->ref.target, 700.0);
  EXPECT_EQ(f.covering(20)->ref.seek_id, 7);
  EXPECT_DOUBLE_EQ(f.covering(40)->ref.position, 700.0);
  // A second seek starts from the first one's target.
  const SeekDecision d2 =
      f.node.on_seek({.id = 8, .sender_id = kLauncher, .start_seq = -1, .target = 0.0});
  ASSERT_TRUE(d2.accepted);
  EXPECT_DOUBLE_EQ(d2.from, 700.0);
  EXPECT_EQ(d2.start_seq, f.node.next_unstreamed());
}

TEST(RefgenNode, ASeekAskedForASampleAlreadyStreamedStartsAtTheFirstUnstreamedOne) {
  Fixture f;
  f.start();
  const SeekDecision d =
      f.node.on_seek({.id = 1, .sender_id = kLauncher, .start_seq = 3, .target = 500.0});
  ASSERT_TRUE(d.accepted);
  EXPECT_EQ(d.start_seq, 17);
  EXPECT_NE(d.text.find("later than asked"), std::string::npos) << d.text;
}

TEST(RefgenNode, RefusesTargetsOutsideTheStrokeAtItsBoundariesAndNaN) {
  Fixture f;
  for (double ok : {0.0, 1000.0, 999.5})
    EXPECT_TRUE(f.node.on_seek({.id = 1, .target = ok}).accepted) << ok;
  for (double bad : {-1e-9, -1.0, 1000.0 + 1e-9, 1001.0, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity()}) {
    const SeekDecision d = f.node.on_seek({.id = 2, .target = bad});
    EXPECT_FALSE(d.accepted) << bad;
    EXPECT_NE(d.text.find("seek 2 refused: "), std::string::npos) << d.text;
  }
  EXPECT_NE(f.node.on_seek({.id = 3, .target = 1001.0})
                .text.find("outside the stroke [0, 1000] of plant test_plant"),
            std::string::npos);
  EXPECT_EQ(f.node.counts().seeks_refused.load(), 7);
}

TEST(RefgenNode, AfterAStallStreamingResumesAtTheNewestSample) {
  Fixture f;
  f.start();
  f.position(0, 0);
  const size_t before = f.sent.size();
  f.position(5000, 5000 * kPeriod);  // 1 s without positions
  EXPECT_EQ(f.node.counts().resumed_after_stall.load(), 5000 - 17);
  ASSERT_GT(f.sent.size(), before);
  EXPECT_EQ(f.sent[before].seq, 5000);
  EXPECT_EQ(f.node.next_unstreamed(), 5000 + 16 + 1);
}

TEST(RefgenNode, RogueAndFarFuturePositionsStreamNothing) {
  Fixture f;
  f.start();
  f.position(0, 0);
  const size_t before = f.sent.size();
  EXPECT_FALSE(f.position(1'000'000'000'000, kPeriod));
  EXPECT_FALSE(f.position(3000, kPeriod));
  EXPECT_FALSE(f.position(1, kPeriod, kController));
  EXPECT_FALSE(f.position(0, kPeriod));  // old
  EXPECT_EQ(f.sent.size(), before);
  EXPECT_EQ(f.node.counts().future.load(), 2);
  EXPECT_EQ(f.node.counts().wrong_sender.load(), 1);
  EXPECT_EQ(f.node.counts().old.load(), 1);
  EXPECT_TRUE(f.position(1, kPeriod));
}

}  // namespace
}  // namespace hddservo::refgen
