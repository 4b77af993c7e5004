// The fault stage's cost on the publishing path (transport/fault_stage.hpp): a hot message
// published straight to a transport, and through a FaultStage that drops, duplicates and reorders 1
// % each, side by side in one run. `stage_over_direct` is the ratio of the per-message times (the
// decision per seq is one xoshiro256** seeded through splitmix64: a few ns), `stage_ns` and
// `direct_ns` the times. Without a --fault there is no stage at all (with_channel_faults returns
// the transport itself).
#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>

#include "hddservo/control_t.hpp"
#include "transport/fault_stage.hpp"
#include "transport/message_arrays.hpp"

namespace {

using namespace hddservo;

// A transport that only touches the bytes (what a zero-copy loan would cost at least).
class Sink final : public transport::LoopTransport {
 public:
  transport::TransportKind kind() const noexcept override { return transport::TransportKind::shm; }
  using LoopTransport::subscribe;
  void subscribe(transport::HotChannel, transport::RawHandler, transport::Wake) override {}
  void advertise(transport::HotChannel) override {}
  bool wait_for_subscribers(double) override { return true; }
  bool wait_for_subscriptions(double) override { return true; }
  bool publish_bytes(transport::HotChannel, const uint8_t* data, int size) noexcept override {
    sum_ += data[size - 1] + static_cast<uint64_t>(size);
    return true;
  }
  int dispatch(int64_t) noexcept override { return 0; }
  uint64_t sum_ = 0;
};

void publish_through_fault_stage(benchmark::State& state) {
  Sink direct;
  auto owned = std::make_unique<Sink>();
  Sink* behind_stage = owned.get();
  transport::FaultStage stage(std::move(owned), transport::HotChannel::control,
                              {.drop = 0.01, .duplicate = 0.01, .reorder = 0.01, .seed = 7});
  hddservo::control_t msg{};
  transport::reserve_arrays(msg);
  msg.n_u = 1;
  std::array<uint8_t, 4096> buf{};
  constexpr int kBatch = 1000;
  double direct_s = 0.0, stage_s = 0.0;
  int64_t seq = 0;
  for (auto _ : state) {
    auto t = std::chrono::steady_clock::now();
    for (int i = 0; i < kBatch; ++i) {
      msg.seq = seq + i;
      const int n = msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
      direct.publish_bytes(transport::HotChannel::control, buf.data(), n);
    }
    auto t1 = std::chrono::steady_clock::now();
    direct_s += std::chrono::duration<double>(t1 - t).count();
    for (int i = 0; i < kBatch; ++i) {
      msg.seq = seq + i;
      const int n = msg.encode(buf.data(), 0, static_cast<int>(buf.size()));
      stage.publish_bytes(transport::HotChannel::control, buf.data(), n);
    }
    stage_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    seq += kBatch;
  }
  benchmark::DoNotOptimize(direct.sum_ + behind_stage->sum_);
  const double messages = static_cast<double>(state.iterations()) * kBatch;
  state.counters["direct_ns"] = 1e9 * direct_s / messages;
  state.counters["stage_ns"] = 1e9 * stage_s / messages;
  state.counters["stage_over_direct"] = stage_s / direct_s;
  state.counters["faulted_pct"] =
      100.0 *
      static_cast<double>(stage.counts().dropped + stage.counts().duplicated +
                          stage.counts().reordered) /
      static_cast<double>(stage.counts().messages);
}

BENCHMARK(publish_through_fault_stage);

}  // namespace
