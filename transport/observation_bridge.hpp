#pragma once
// The pieces of the observation bridge of a shared-memory launch (processes/bridge_main.cpp: the
// hot channels from shared memory onto LCM's observation bus, with the control bus forwarded as it
// is).
//
// BridgeCounts: per hot channel what was taken from shared memory and what was published on the
// observation bus (LiveView decides), and the seq gap across each queue overflow, exact for the
// channels whose seqs are consecutive (position and control: the gap k_after - k_before - 1
// samples); a reference run or a truth batch lost counts as one message. Not real-time (the
// bridge's own thread), no allocation.
#include <array>
#include <cstdint>
#include <string>

#include "common/rt_loop.hpp"
#include "transport/lcm_bus.hpp"
#include "transport/loop_transport.hpp"

namespace hddservo::transport {

class BridgeCounts {
 public:
  struct Channel {
    int64_t taken = 0, published = 0, lost = 0, overflows = 0, last_seq = -1;
    bool gap_pending =
        false;  // an overflow came since the last message: the next one's seq tells the gap
  };
  struct Totals {
    int64_t taken = 0, published = 0, lost = 0, overflows = 0;
  };

  // A message of `channel` with sample index `seq` (transport::wire_seq) came from shared memory.
  void taken(HotChannel channel, int64_t seq) noexcept;
  // ... and went out on the observation bus.
  void published(HotChannel channel) noexcept {
    ++channels_[static_cast<size_t>(channel)].published;
  }
  // The channel's queue overflowed before the next message (HotChannelIntake::drain's on_overflow).
  void overflowed(HotChannel channel) noexcept;
  void send_failed() noexcept { ++send_failures_; }

  const Channel& channel(HotChannel c) const noexcept { return channels_[static_cast<size_t>(c)]; }
  Totals totals() const noexcept;
  int64_t send_failures() const noexcept { return send_failures_; }
  // The bridge's "stopped" event: "HDD_POSITION T taken, P published / L lost, ..., LCM send
  // failures N".
  std::string describe() const;

 private:
  std::array<Channel, kHotChannelCount> channels_{};
  int64_t send_failures_ = 0;
};

// The live view's decimation: which hot messages the bridge publishes on the observation bus.
// lcm-spy needs no 26,400 positions a second, and each one published is a UDP send (a system call
// of several microseconds on a VM), so by default the bridge publishes the messages that hold a
// sample k with k mod every = 0: the position and the control of every `every`-th sample, and each
// truth batch [seq, seq + n - 1] holding such a sample. References are all published (one run per
// refgen poll, and a run left out would hide a step of the reference). every = 1: the full stream.
// run.lcmlog is not affected: the monitor takes every message from shared memory itself.
class LiveView {
 public:
  explicit LiveView(int64_t every);  // every >= 1, else std::invalid_argument
  int64_t every() const noexcept { return every_; }
  bool publishes(HotChannel channel, const uint8_t* data, int size) const noexcept;

 private:
  int64_t every_;
};

// The live view's rate by default [Hz]: enough for lcm-spy's plots and a human eye, a fiftieth of
// the IEEJ benchmark's 26.4 kHz.
inline constexpr double kLiveViewHz = 500.0;
// The default decimation for a loop whose wall-clock period is wall_period_ns: the smallest `every`
// that keeps each decimated channel at or below kLiveViewHz, every = ceil(f_wall / kLiveViewHz)
// (26.4 kHz: 53, 498 Hz; 10 kHz: 20; 500 Hz or slower: 1, the full stream).
int64_t default_live_view_every(int64_t wall_period_ns);

// Republishes every message of `from` onto `to`, the same bytes on the same channel, as `from` is
// handled (its subscription queue: kSubscriptionQueue). Both buses must outlive the subscription.
void forward_every_channel(LcmBus& from, LcmBus& to);

// The bridge's scheduling (scenario.hpp realtime.bridge): priority > 0, SCHED_FIFO at it (no
// mlockall); else nice kBridgeNice, ahead of the monitor's main thread and any build. cpu >= 0 pins
// it either way. allow_rt false (--no-rt): nothing. What did not take effect is warned about,
// naming the system's error.
inline constexpr int kBridgeNice = -10;
RtStatus enter_bridge_scheduling(int priority, int cpu, bool allow_rt);

}  // namespace hddservo::transport
