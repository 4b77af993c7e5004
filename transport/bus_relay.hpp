#pragma once
// The relay of a split launch (`servo launch --split`; README, "Split launch"): two LCM buses that
// never meet, the drive's (the plant's network namespace) and the host's (controller, refgen,
// monitor, launcher), joined by forwarding each loop channel one way only, datagram for datagram as
// LCM sent it (same channel, same bytes, same fingerprint):
//
//   drive -> host: HDD_POSITION, HDD_TRUTH, HDD_EVENT, HDD_TIMING   (what the plant publishes)
//   host -> drive: HDD_CONTROL, HDD_PLANT_RESET                     (what the plant subscribes to)
//
// One way per channel is what keeps it a link and not a loop: multicast delivers a sender its own
// datagrams, so a channel forwarded both ways would come back and go round again. The relay is a
// wire, not a node: it checks no value (a NaN or a rogue control reaches the plant, which refuses
// it and counts), and it adds only its own hop, which it measures: the age of each position and
// control when the relay takes it, from the sender's t_mono_ns (CLOCK_MONOTONIC is one clock in
// every namespace).
//
// Why datagrams and not two LCM instances: every socket in an LCM group receives every datagram on
// it, and LCM hands each one from its receive thread to the handling thread through a pipe.
// Relaying the IEEJ follow scenario at 5 kHz that way takes 0.57 of CPU 0 at SCHED_FIFO 82 (two
// wake-ups per datagram, most of them for channels it drops), and CPU 0 is throttled (950 ms of
// real-time work in a second) with 12.7 % plant misses and a retract. Here each side's socket
// carries a kernel filter (classic BPF) that passes only the channels it forwards, so the relay
// wakes only for them, once, and one thread forwards what came without a queue between.
//
// LCM's small-message datagram (its UDP multicast protocol): magic "LC02" (uint32, big-endian), a
// uint32 sequence number, the channel name with its NUL, then the message. Every loop message is
// small; LCM's fragmented form (magic "LC03", for messages over about 64 kB) is not forwarded and
// is counted.
#include <linux/filter.h>
#include <netinet/in.h>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "common/histogram.hpp"
#include "transport/lcm_bus.hpp"

namespace hddservo::transport {

// A classic BPF program for a UDP socket that passes an LCM small-message datagram only when its
// channel is one of `channels` (whole name, with its NUL), and drops everything else.
std::vector<sock_filter> lcm_channel_filter(const std::vector<std::string>& channels);

// One side of the relay, in the network namespace that is current when it is made: a socket joined
// to the LCM group of `lcm_url` (udpm://GROUP:PORT?ttl=0...) that receives only `channels`
// (lcm_channel_filter), and a socket that sends to the group with ttl 0 on the namespace's
// loopback. Throws TransportError.
class RelayPort {
 public:
  RelayPort(const std::string& lcm_url, const std::vector<std::string>& channels);
  RelayPort(const RelayPort&) = delete;
  RelayPort& operator=(const RelayPort&) = delete;
  ~RelayPort();
  int receive_fd() const { return receive_fd_; }
  bool send(const uint8_t* datagram, size_t size) noexcept;

 private:
  int receive_fd_ = -1, send_fd_ = -1;
  sockaddr_in group_{};
};

class BusRelay {
 public:
  enum class Direction { drive_to_host, host_to_drive };
  struct Route {
    const char* channel;
    Direction direction;
  };
  static constexpr std::array<Route, 6> kRoutes{{{channel::position, Direction::drive_to_host},
                                                 {channel::truth, Direction::drive_to_host},
                                                 {channel::event, Direction::drive_to_host},
                                                 {channel::timing, Direction::drive_to_host},
                                                 {channel::control, Direction::host_to_drive},
                                                 {channel::plant_reset, Direction::host_to_drive}}};
  // The channels one side receives (and the relay forwards from it).
  static std::vector<std::string> channels_from(Direction direction);

  struct RouteCount {
    int64_t forwarded = 0, send_failures = 0;
  };

  // Both ports must outlive the relay. Preallocates its receive buffers (2 MiB).
  BusRelay(RelayPort& host, RelayPort& drive);

  // Waits up to timeout_ms for a datagram on either side and forwards all that is there; returns
  // the number forwarded (0 on a timeout, < 0 when polling failed).
  int pump(int timeout_ms);
  // After a stop: forwards until neither side has had a datagram for quiet_ms, or until max_ms, so
  // that the plant's last truth batch and its "stopped" event still reach the host.
  void drain(int quiet_ms, int max_ms);

  const RouteCount& count(size_t route) const { return counts_[route]; }
  int64_t unforwarded() const {
    return unforwarded_;
  }  // datagrams that passed a filter but were no route's
  // Age of each position (at the relay, drive side) and control (host side): relay receipt minus
  // the sender's publication [ns], 1 us bins.
  const LatencyHistogram& position_age() const { return position_age_; }
  const LatencyHistogram& control_age() const { return control_age_; }
  // Everything above as JSON text, for the relay's "counts" event and summary.json's split section,
  // with the heap allocations its loop made (alloc_counter, counted by the caller: 0 is the rule).
  std::string counts_json(int64_t loop_allocations = 0) const;

 private:
  static constexpr int kBatch = 32;
  static constexpr size_t kDatagramMax = 65536;
  int forward_all(RelayPort& from, RelayPort& to, Direction direction, int64_t now_ns);
  void forward(const uint8_t* datagram, size_t size, RelayPort& to, Direction direction,
               int64_t now_ns);

  RelayPort& host_;
  RelayPort& drive_;
  std::vector<uint8_t> buffers_;  // kBatch x kDatagramMax
  std::array<RouteCount, kRoutes.size()> counts_{};
  int64_t unforwarded_ = 0;
  LatencyHistogram position_age_, control_age_;
};

}  // namespace hddservo::transport
