// The observation bridge's counts (transport/observation_bridge.hpp): a seq gap across a queue
// overflow is the samples lost on position and control, one message on the other channels; a gap
// without an overflow is not a loss of the bridge's; the stopped text lists each channel. The live
// view's decimation.
#include "transport/observation_bridge.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>
#include <vector>

#include "hddservo/control_t.hpp"
#include "hddservo/plant_truth_t.hpp"
#include "hddservo/position_t.hpp"
#include "hddservo/reference_t.hpp"

namespace hddservo::transport {
namespace {

TEST(BridgeCounts, AGapAcrossAnOverflowIsTheSamplesLostOnPositionsAndOneMessageOnReferences) {
  BridgeCounts c;
  for (int64_t k = 0; k < 5; ++k) c.taken(HotChannel::position, k);
  c.published(HotChannel::position);
  c.overflowed(HotChannel::position);
  c.taken(HotChannel::position, 10);  // 5 .. 9 lost
  c.taken(HotChannel::position, 13);  // no overflow before it: not counted lost
  c.taken(HotChannel::reference, 0);
  c.overflowed(HotChannel::reference);
  c.taken(HotChannel::reference, 64);  // one reference run lost
  c.overflowed(HotChannel::control);
  c.taken(HotChannel::control, 0);  // nothing before it: no gap to tell
  c.send_failed();
  EXPECT_EQ(c.channel(HotChannel::position).lost, 5);
  EXPECT_EQ(c.channel(HotChannel::position).taken, 7);
  EXPECT_EQ(c.channel(HotChannel::position).published, 1);
  EXPECT_EQ(c.channel(HotChannel::position).last_seq, 13);
  EXPECT_EQ(c.channel(HotChannel::reference).lost, 1);
  EXPECT_EQ(c.channel(HotChannel::control).lost, 0);
  const BridgeCounts::Totals t = c.totals();
  EXPECT_EQ(t.taken, 10);
  EXPECT_EQ(t.published, 1);
  EXPECT_EQ(t.lost, 6);
  EXPECT_EQ(t.overflows, 3);
  EXPECT_EQ(c.describe(),
            "HDD_POSITION 7 taken, 1 published / 5 lost, HDD_CONTROL 1 taken, 0 published / 0 "
            "lost, HDD_REFERENCE 2 taken, "
            "0 published / 1 lost, HDD_TRUTH 0 taken, 0 published / 0 lost, LCM send failures 1");
}

// Encoded bytes of a message, as the bridge gets them from shared memory.
template <typename Msg>
std::vector<uint8_t> encoded(const Msg& m) {
  std::vector<uint8_t> bytes(static_cast<size_t>(m.getEncodedSize()));
  m.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  return bytes;
}

// The live view publishes the messages holding a sample k with k mod every = 0, checked against a
// count made sample by sample: positions and controls 0 .. 999 at every = 53 are the 19 of k = 0,
// 53, .., 954; a truth batch [seq, seq + n - 1] goes when any of its samples is such a k (batches
// of 25 and a short last one of 7); every reference run goes; every = 1 publishes all.
TEST(LiveView, PublishesTheMessagesOfEveryNthSampleAndEveryReference) {
  for (const int64_t every : {int64_t{1}, int64_t{7}, int64_t{25}, int64_t{53}}) {
    const LiveView view(every);
    EXPECT_EQ(view.every(), every);
    std::vector<int64_t> positions, controls;
    for (int64_t k = 0; k < 1000; ++k) {
      hddservo::position_t y{};
      y.seq = k;
      hddservo::control_t u{};
      u.seq = k;
      const auto yb = encoded(y), ub = encoded(u);
      if (view.publishes(HotChannel::position, yb.data(), static_cast<int>(yb.size())))
        positions.push_back(k);
      if (view.publishes(HotChannel::control, ub.data(), static_cast<int>(ub.size())))
        controls.push_back(k);
    }
    std::vector<int64_t> expected;
    for (int64_t k = 0; k < 1000; k += every) expected.push_back(k);
    EXPECT_EQ(positions, expected) << "every " << every;
    EXPECT_EQ(controls, expected) << "every " << every;

    int truth_published = 0, truth_expected = 0;
    for (int64_t seq = 0; seq < 1000; seq += 25) {
      hddservo::plant_truth_t t{};
      t.seq = seq;
      t.n = static_cast<int16_t>(seq == 975 ? 7 : 25);
      bool holds = false;
      for (int64_t k = seq; k < seq + t.n; ++k) holds = holds || k % every == 0;
      truth_expected += holds ? 1 : 0;
      const auto tb = encoded(t);
      const bool published =
          view.publishes(HotChannel::truth, tb.data(), static_cast<int>(tb.size()));
      EXPECT_EQ(published, holds) << "every " << every << ", batch at " << seq << " of " << t.n;
      truth_published += published ? 1 : 0;
    }
    EXPECT_EQ(truth_published, truth_expected);
    for (int64_t seq : {int64_t{1}, int64_t{52}, int64_t{54}}) {
      hddservo::reference_t r{};
      r.seq = seq;
      r.last_seq = seq;
      const auto rb = encoded(r);
      EXPECT_TRUE(view.publishes(HotChannel::reference, rb.data(), static_cast<int>(rb.size())))
          << "every " << every;
    }
  }
  // A forged seq near the top of int64 is judged without overflow: INT64_MAX mod 7 = 0.
  hddservo::position_t y{};
  y.seq = std::numeric_limits<int64_t>::max();
  const auto yb = encoded(y);
  EXPECT_TRUE(LiveView(7).publishes(HotChannel::position, yb.data(), static_cast<int>(yb.size())));
  EXPECT_FALSE(
      LiveView(53).publishes(HotChannel::position, yb.data(), static_cast<int>(yb.size())));
  EXPECT_THROW(LiveView(0), std::invalid_argument);
}

// The default keeps each decimated channel at or below 500 Hz: every = ceil(f_wall / 500 Hz).
TEST(LiveView, DefaultDecimationKeepsTheViewAtOrBelow500Hz) {
  EXPECT_EQ(default_live_view_every(37'879), 53);    // 26.4 kHz (T = 37.879 us): 26400 / 500 = 52.8
  EXPECT_EQ(default_live_view_every(100'000), 20);   // 10 kHz
  EXPECT_EQ(default_live_view_every(200'000), 10);   // 5 kHz
  EXPECT_EQ(default_live_view_every(1'000'000), 2);  // 1 kHz
  EXPECT_EQ(default_live_view_every(2'000'000), 1);  // 500 Hz: the full stream
  EXPECT_EQ(default_live_view_every(10'000'000), 1);
  for (const int64_t period :
       {int64_t{37'879}, int64_t{45'000}, int64_t{100'000}, int64_t{333'333}}) {
    const int64_t every = default_live_view_every(period);
    const double f_wall = 1e9 / static_cast<double>(period);
    EXPECT_LE(f_wall / static_cast<double>(every), kLiveViewHz) << period;
    EXPECT_GT(f_wall / static_cast<double>(every - 1), kLiveViewHz)
        << period << ": not the smallest";
  }
}

}  // namespace
}  // namespace hddservo::transport
