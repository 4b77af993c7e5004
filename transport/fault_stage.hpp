#pragma once
// The fault stage of `--fault drop|dup|reorder:CHANNEL:RATE` (transport/fault_spec.hpp): a
// LoopTransport decorator on the publishing side of one hot channel. Each message of that channel
// whose seq (the int64 after the 8-byte fingerprint of every hot message) is at most max_seq draws
// one uniform number u from an Rng seeded with the seed, the channel and the seq (common/rng.hpp),
// so which samples are faulted depends on the seed alone, never on timing, and two channels fault
// unrelated samples:
//   u < p_drop                        dropped (not published)
//   p_drop <= u < p_drop + p_dup      published twice, back to back
//   ... < p_drop + p_dup + p_reorder  held and published right after the next message (a swap)
// The message after a held one is its swap partner and is not faulted itself. max_seq keeps the
// last samples of a run clean, where the receiver may already have stopped (the plant takes no
// control after its last sample), so that every injected fault reaches a receiver that counts it.
//
// Real-time: publish_bytes neither allocates nor locks (the held message is copied into a buffer
// sized at construction). A process without a channel fault has no stage at all: zero cost.
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "transport/fault_spec.hpp"
#include "transport/loop_transport.hpp"

namespace hddservo::transport {

struct ChannelFaultRates {
  double drop = 0.0, duplicate = 0.0, reorder = 0.0;  // probabilities per message
  uint64_t seed = 1;
  int64_t max_seq = std::numeric_limits<int64_t>::max();  // messages past it pass untouched
  int64_t run_samples =
      std::numeric_limits<int64_t>::max();  // a reference run's span is clipped to the run
};

struct ChannelFaultCounts {
  int64_t messages = 0;  // publish calls on the channel
  int64_t eligible = 0;  // ... with seq <= max_seq and not a swap partner
  int64_t dropped = 0, duplicated = 0, reordered = 0;
  int64_t published = 0;  // messages that left (dropped ones not, duplicates twice)
  // The same in samples: a reference_t covers seq .. last_seq (the samples a receiver that joins by
  // sample index, like the monitor, finds missing, twice or out of order), any other message one
  // sample.
  int64_t dropped_samples = 0, duplicated_samples = 0, reordered_samples = 0;
};

// The fault decision of one seq (exposed for the unit test): 0 none, 1 drop, 2 duplicate, 3
// reorder.
int fault_decision(const ChannelFaultRates& rates, HotChannel channel, int64_t seq) noexcept;

class FaultStage final : public LoopTransport {
 public:
  FaultStage(std::unique_ptr<LoopTransport> inner, HotChannel channel,
             const ChannelFaultRates& rates);

  TransportKind kind() const noexcept override { return inner_->kind(); }
  using LoopTransport::subscribe;
  void subscribe(HotChannel channel, RawHandler handler, Wake wake) override {
    inner_->subscribe(channel, std::move(handler), wake);
  }
  void advertise(HotChannel channel) override { inner_->advertise(channel); }
  bool wait_for_subscribers(double timeout_s) override {
    return inner_->wait_for_subscribers(timeout_s);
  }
  bool wait_for_subscriptions(double timeout_s) override {
    return inner_->wait_for_subscriptions(timeout_s);
  }
  bool publish_bytes(HotChannel channel, const uint8_t* data, int size) noexcept override;
  int dispatch(int64_t timeout_ns) noexcept override { return inner_->dispatch(timeout_ns); }
  void report_losses(HotChannel channel, std::function<void()> on_loss) override {
    inner_->report_losses(channel, std::move(on_loss));
  }

  HotChannel channel() const { return channel_; }
  const ChannelFaultRates& rates() const { return rates_; }
  const ChannelFaultCounts& counts() const { return counts_; }

 private:
  bool send(const uint8_t* data, int size) noexcept;
  std::unique_ptr<LoopTransport> inner_;
  HotChannel channel_;
  ChannelFaultRates rates_;
  ChannelFaultCounts counts_;
  std::array<uint8_t, 4096> held_{};  // the largest hot message is 1,272 bytes (loop_transport.hpp)
  int held_size_ = 0;                 // 0: nothing held
  int64_t held_span_ = 0;             // its samples
};

// The injector's report, the text of the process's "fault_counts" event (JSON):
// {"injector": PROCESS, "channel": "position", "drop": p, "dup": p, "reorder": p, "seed": s,
// "max_seq": m,
//  "messages": .., "eligible": .., "dropped": .., "duplicated": .., "reordered": .., "published":
//  .., "dropped_samples": .., "duplicated_samples": .., "reordered_samples": ..}.
std::string fault_counts_json(const std::string& process, const FaultStage& stage);

// Wraps `inner` in a FaultStage when `faults` has a drop, dup or reorder on `channel` (their rates
// combined; the seed is the first one given, else default_seed); else returns `inner` itself.
// `stage` points at the stage (nullptr: none). Start-up only.
std::unique_ptr<LoopTransport> with_channel_faults(std::unique_ptr<LoopTransport> inner,
                                                   const std::vector<FaultSpec>& faults,
                                                   HotChannel channel, uint64_t default_seed,
                                                   int64_t max_seq, int64_t run_samples,
                                                   FaultStage*& stage);

}  // namespace hddservo::transport
