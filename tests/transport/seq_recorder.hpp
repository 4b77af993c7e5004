#pragma once
// A loop transport that records the seq of every message published through it (the int64 after
// LCM's 8-byte fingerprint, big-endian: transport::wire_seq), and the minimal message that carries
// a seq: what the fault stage and the hot bus tests put through a transport to see what leaves it.
#include <array>
#include <cstdint>
#include <vector>

#include "transport/loop_transport.hpp"
#include "transport/message_arrays.hpp"

namespace hddservo::transport {

class SeqRecorder final : public LoopTransport {
 public:
  explicit SeqRecorder(std::vector<int64_t>& out) : out_(out) {}
  TransportKind kind() const noexcept override { return TransportKind::lcm; }
  using LoopTransport::subscribe;
  void subscribe(HotChannel, RawHandler, Wake) override {}
  void advertise(HotChannel) override {}
  bool wait_for_subscribers(double) override { return true; }
  bool wait_for_subscriptions(double) override { return true; }
  bool publish_bytes(HotChannel, const uint8_t* data, int size) noexcept override {
    out_.push_back(wire_seq(data, size));
    return true;
  }
  int dispatch(int64_t) noexcept override { return 0; }

 private:
  std::vector<int64_t>& out_;
};

// 24 bytes: a zero fingerprint, `seq` big-endian, eight zero bytes.
inline std::array<uint8_t, 24> seq_message(int64_t seq) {
  std::array<uint8_t, 24> m{};
  for (int i = 0; i < 8; ++i) m[static_cast<size_t>(15 - i)] = static_cast<uint8_t>(seq >> (8 * i));
  return m;
}

}  // namespace hddservo::transport
