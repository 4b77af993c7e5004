#pragma once
// The bridge process's wiring pieces (processes/bridge_main.cpp stays a page): its command line and
// its forwarding, each hot message taken from shared memory counted (transport::BridgeCounts) and,
// when the live view publishes it (transport::LiveView), sent on the observation bus; its loop
// counters and events from those counts.
#include <CLI/CLI.hpp>

#include <cstdint>
#include <functional>
#include <string>

#include "processes/hot_channels.hpp"
#include "transport/hot_channel_intake.hpp"
#include "transport/observation_bridge.hpp"
#include "transport/timing_reporter.hpp"

namespace hddservo {

// [ns]: the intake thread empties the shared-memory queues this often.
inline constexpr int64_t kBridgeIntakePollNs = 1'000'000;
// [ns]: the bridge's own thread empties the intake's ring (and forwards the control bus) this
// often. It is not in the loop and the ring holds seconds, so it wakes a tenth as often as the
// intake: on a 2-CPU VM each wake-up costs tens of microseconds.
inline constexpr int64_t kBridgeDrainPeriodNs = 10'000'000;

struct BridgeOptions {
  ProcessOptions process;  // the launch's resolved scenario and --log-level
  bool no_rt = false;
  int64_t spy_every = 0;  // 0: the rate's default (transport::default_live_view_every)

  void add_to(CLI::App& app);
  // The live view's decimation for `spec`: --spy-every, else the default for its wall period.
  int64_t live_view_every(const scenario::ScenarioSpec& spec) const;
};

// Throws TransportError unless the scenario's hot channels are on shared memory (over LCM they are
// on the bus already: nothing to bridge).
void require_shm_hot_channels(const scenario::ScenarioSpec& spec);

class BridgeForwarder {
 public:
  // Sends `size` bytes on the LCM channel `channel` of the observation bus; returns 0 when sent.
  using Send = std::function<int(const char* channel, const uint8_t* data, int size)>;
  BridgeForwarder(int64_t view_every, Send send) : view_(view_every), send_(std::move(send)) {}

  // One message of `channel` from shared memory (HotChannelIntake::drain's on_message).
  void forward(transport::HotChannel channel, const uint8_t* data, int size);
  // The channel's queue overflowed before the next message (drain's on_overflow).
  void overflowed(transport::HotChannel channel) noexcept { counts_.overflowed(channel); }
  // Makes `intake` copy into its ring only the messages the live view publishes (of the rest it
  // keeps the seq, which drain counts as taken). Before intake.start().
  void copy_only_published(transport::HotChannelIntake& intake) const;
  // Forwards every message in the intake's ring, counts the ones kept by seq only, and counts its
  // overflows where they happened in the stream; returns how many messages.
  int drain(transport::HotChannelIntake& intake);

  // The bridge's loop counters (loop_timing_t, process "bridge"): cycles = messages taken from
  // shared memory, missing_inputs = messages lost (queue overflows' gaps, and `ring_full`, the
  // intake ring's), last_seq = the last position's, refused_inputs = LCM sends that failed,
  // skipped_inputs = queue overflows.
  LoopCounters::Snapshot loop_counts(int64_t ring_full) const noexcept;
  // The "ready" event's text: the channels and what the live view publishes.
  std::string ready_text() const;
  const transport::BridgeCounts& counts() const noexcept { return counts_; }

 private:
  transport::BridgeCounts counts_;  // per channel, with the seq gap across each queue overflow
  transport::LiveView view_;
  Send send_;
};

}  // namespace hddservo
