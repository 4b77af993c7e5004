#pragma once
// A loop transport for the process pieces' tests: it keeps the handlers subscribed to it (deliver()
// hands them bytes, as a dispatch would), records every message published on it by channel, and
// counts its dispatches and advertisements. No shared memory, no LCM.
#include <cstdint>
#include <functional>
#include <map>
#include <vector>

#include "transport/loop_transport.hpp"

namespace hddservo {

class RecordingTransport final : public transport::LoopTransport {
 public:
  transport::TransportKind kind() const noexcept override { return transport::TransportKind::lcm; }
  using LoopTransport::subscribe;
  void subscribe(transport::HotChannel channel, transport::RawHandler handler,
                 transport::Wake) override {
    handlers[channel].push_back(std::move(handler));
  }
  void advertise(transport::HotChannel channel) override { advertised.push_back(channel); }
  bool wait_for_subscribers(double) override { return peers_connected; }
  bool wait_for_subscriptions(double) override { return peers_connected; }
  bool publish_bytes(transport::HotChannel channel, const uint8_t* data,
                     int size) noexcept override {
    published[channel].emplace_back(data, data + size);
    return true;
  }
  int dispatch(int64_t) noexcept override { return ++dispatches, 0; }
  void report_losses(transport::HotChannel channel, std::function<void()> on_loss) override {
    losses[channel] = std::move(on_loss);
  }

  // Hands the message to every handler of `channel`, as a dispatch that found it would.
  template <typename Msg>
  void deliver(transport::HotChannel channel, const Msg& msg) {
    std::vector<uint8_t> bytes(static_cast<size_t>(msg.getEncodedSize()));
    msg.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
    deliver_bytes(channel, bytes);
  }
  void deliver_bytes(transport::HotChannel channel, const std::vector<uint8_t>& bytes) {
    for (auto& h : handlers[channel]) h(bytes.data(), static_cast<int>(bytes.size()));
  }
  // The messages published on `channel`, decoded.
  template <typename Msg>
  std::vector<Msg> sent(transport::HotChannel channel) const {
    std::vector<Msg> v;
    if (const auto it = published.find(channel); it != published.end())
      for (const auto& b : it->second) {
        Msg m{};
        if (m.decode(b.data(), 0, static_cast<int>(b.size())) >= 0) v.push_back(m);
      }
    return v;
  }

  std::map<transport::HotChannel, std::vector<transport::RawHandler>> handlers;
  std::map<transport::HotChannel, std::vector<std::vector<uint8_t>>> published;
  std::map<transport::HotChannel, std::function<void()>> losses;  // report_losses's, to call
  std::vector<transport::HotChannel> advertised;
  bool peers_connected = true;
  int64_t dispatches = 0;
};

}  // namespace hddservo
