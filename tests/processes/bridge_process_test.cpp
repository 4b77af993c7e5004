// The bridge process's pieces (processes/bridge_process.hpp): its command line, the forwarding of
// the hot messages through the live view (counted, a decimated few sent), the drain of the intake's
// ring with its overflows in place, its loop counters and its "ready" text.
#include "processes/bridge_process.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "hddservo/position_t.hpp"
#include "recording_transport.hpp"
#include "transport/message_arrays.hpp"

namespace hddservo {
namespace {

using transport::HotChannel;

std::vector<uint8_t> position_bytes(int64_t seq) {
  hddservo::position_t m{};
  m.seq = seq;
  std::vector<uint8_t> b(static_cast<size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

struct Sent {
  std::string channel;
  int64_t seq;
};

TEST(BridgeOptions, SpyEveryOverridesTheRatesDefault) {
  const scenario::ScenarioSpec spec =
      scenario::load_scenario(std::string(HDD_SOURCE_DIR) + "/config/scenarios/demo.yaml");
  CLI::App app;
  BridgeOptions o;
  o.add_to(app);
  const char* argv[] = {"bridge", "run/scenario.yaml", "--no-rt"};
  app.parse(3, argv);
  EXPECT_TRUE(o.no_rt);
  EXPECT_EQ(o.live_view_every(spec),
            transport::default_live_view_every(scenario::wall_period_ns(spec)));
  o.spy_every = 7;
  EXPECT_EQ(o.live_view_every(spec), 7);
}

TEST(BridgeForwarder, EveryMessageIsCountedAndTheLiveViewsFewAreSentOnTheirChannel) {
  std::vector<Sent> sent;
  int fail_at = 4;  // the send of sample 4 fails
  BridgeForwarder f(2, [&](const char* ch, const uint8_t* data, int size) {
    const int64_t seq = transport::wire_seq(data, size);
    sent.push_back({ch, seq});
    return seq == fail_at ? -1 : 0;
  });
  for (int64_t k = 0; k < 6; ++k) {
    const auto b = position_bytes(k);
    f.forward(HotChannel::position, b.data(), static_cast<int>(b.size()));
  }
  ASSERT_EQ(sent.size(), 3u);  // k mod 2 = 0
  EXPECT_EQ(sent[0].channel, "HDD_POSITION");
  EXPECT_EQ(sent[1].seq, 2);
  EXPECT_EQ(sent[2].seq, 4);
  const LoopCounters::Snapshot s = f.loop_counts(5);
  EXPECT_EQ(s.cycles, 6);
  EXPECT_EQ(s.last_seq, 5);
  EXPECT_EQ(s.refused_inputs, 1);  // the failed send
  EXPECT_EQ(s.missing_inputs, 5);  // no gap; the ring's 5
  EXPECT_EQ(s.skipped_inputs, 0);
}

TEST(BridgeForwarder, DrainsTheIntakesRingAndCountsTheGapAcrossAnOverflow) {
  RecordingTransport shm;
  transport::HotChannelIntake intake(shm, size_t{1} << 16, kBridgeIntakePollNs, 0, -1);
  BridgeForwarder f(1, [](const char*, const uint8_t*, int) { return 0; });
  shm.deliver_bytes(HotChannel::position, position_bytes(0));
  shm.deliver_bytes(HotChannel::position, position_bytes(1));
  shm.losses.at(HotChannel::position)();  // the queue lost samples 2..4
  shm.deliver_bytes(HotChannel::position, position_bytes(5));
  EXPECT_EQ(f.drain(intake), 3);
  const LoopCounters::Snapshot s = f.loop_counts(0);
  EXPECT_EQ(s.cycles, 3);
  EXPECT_EQ(s.skipped_inputs, 1);  // one overflow
  EXPECT_EQ(s.missing_inputs, 3);  // 5 - 1 - 1 samples
  EXPECT_EQ(s.last_seq, 5);
  EXPECT_EQ(f.counts().channel(HotChannel::position).published, 3);
}

TEST(BridgeForwarder, TheReadyTextSaysWhatTheLiveViewPublishes) {
  const auto none = [](const char*, const uint8_t*, int) { return 0; };
  EXPECT_EQ(BridgeForwarder(1, none).ready_text(),
            "shm -> LCM udpm for position, control, reference and truth; live view: the full "
            "stream");
  EXPECT_EQ(BridgeForwarder(53, none).ready_text(),
            "shm -> LCM udpm for position, control, reference and truth; live view: the samples k "
            "with k mod 53 = 0");
}

TEST(RequireShmHotChannels, RefusesAScenarioWhoseHotChannelsAreOnLcm) {
  scenario::Overrides lcm;
  lcm.transport = "lcm";
  const std::string demo = std::string(HDD_SOURCE_DIR) + "/config/scenarios/demo.yaml";
  EXPECT_THROW(require_shm_hot_channels(scenario::load_scenario(demo, lcm)), TransportError);
  scenario::Overrides shm;
  shm.transport = "shm";
  EXPECT_NO_THROW(require_shm_hot_channels(scenario::load_scenario(demo, shm)));
}

}  // namespace
}  // namespace hddservo
