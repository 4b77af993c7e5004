// The hot bus (transport/hot_bus.hpp): a process's --fault on the channel it publishes puts the
// fault stage in front of its transport, with the process's seed unless the spec gives one and only
// up to the last faulted sample; a fault on another channel leaves the transport as it is.
#include "transport/hot_bus.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <vector>

#include "seq_recorder.hpp"

namespace hddservo::transport {
namespace {

void publish_seqs(LoopTransport& bus, HotChannel channel, int64_t n) {
  for (int64_t k = 0; k < n; ++k) {
    const auto m = seq_message(k);
    bus.publish_bytes(channel, m.data(), static_cast<int>(m.size()));
  }
}

HotBusSpec control_bus(std::vector<std::string> faults) {
  return {.process = "controller",
          .published = HotChannel::control,
          .faults = parse_faults(faults),
          .seed = 42,
          .max_faulted_seq = 9,
          .run_samples = 20};
}

TEST(HotBus, ADropOfEveryMessageOnItsChannelDropsExactlyTheSamplesUpToTheLastFaultedOne) {
  std::vector<int64_t> out;
  const HotBus bus =
      make_hot_bus(std::make_unique<SeqRecorder>(out), control_bus({"drop:control:1.0"}));
  ASSERT_NE(bus.fault_stage(), nullptr);
  publish_seqs(*bus, HotChannel::control, 15);
  EXPECT_EQ(out, (std::vector<int64_t>{10, 11, 12, 13,
                                       14}));  // 0 .. 9 dropped, 10 .. 14 past max_faulted_seq
  const nlohmann::json j = nlohmann::json::parse(bus.fault_counts_json());
  EXPECT_EQ(j.at("injector"), "controller");
  EXPECT_EQ(j.at("channel"), "control");
  EXPECT_EQ(j.at("seed"), 42);  // the process's seed: the spec gives none
  EXPECT_EQ(j.at("max_seq"), 9);
  EXPECT_EQ(j.at("messages"), 15);
  EXPECT_EQ(j.at("dropped"), 10);
  EXPECT_EQ(j.at("published"), 5);
}

TEST(HotBus, ASpecsOwnSeedWinsAndDecidesTheSameSamplesAsTheStageAlone) {
  std::vector<int64_t> out;
  const HotBus bus =
      make_hot_bus(std::make_unique<SeqRecorder>(out), control_bus({"drop:control:0.5:seed=9"}));
  publish_seqs(*bus, HotChannel::control, 10);
  std::vector<int64_t> expected;
  const ChannelFaultRates rates{.drop = 0.5, .seed = 9, .max_seq = 9, .run_samples = 20};
  for (int64_t k = 0; k < 10; ++k)
    if (fault_decision(rates, HotChannel::control, k) != 1) expected.push_back(k);
  EXPECT_EQ(out, expected);
  EXPECT_LT(out.size(), 10u);  // seed 9 drops some of the ten
  EXPECT_EQ(nlohmann::json::parse(bus.fault_counts_json()).at("seed"), 9);
}

TEST(HotBus, AFaultOnAnotherChannelMakesNoStageAndTheTransportIsUsedAsItIs) {
  std::vector<int64_t> out;
  auto inner = std::make_unique<SeqRecorder>(out);
  const LoopTransport* raw = inner.get();
  const HotBus bus =
      make_hot_bus(std::move(inner), control_bus({"drop:position:1.0", "nan-control:every=5"}));
  EXPECT_EQ(bus.fault_stage(), nullptr);
  EXPECT_EQ(&*bus, raw);
  EXPECT_EQ(bus.fault_counts_json(), "");
  publish_seqs(*bus, HotChannel::control, 3);
  EXPECT_EQ(out, (std::vector<int64_t>{0, 1, 2}));
}

}  // namespace
}  // namespace hddservo::transport
