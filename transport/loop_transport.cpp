#include "transport/loop_transport.hpp"

#include <cmath>
#include <vector>

#include "common/rt_loop.hpp"
#include "transport/lcm_bus.hpp"
#include "transport/shm_transport.hpp"

namespace hddservo::transport {

const char* lcm_channel_name(HotChannel channel) noexcept {
  switch (channel) {
    case HotChannel::position:
      return channel::position;
    case HotChannel::control:
      return channel::control;
    case HotChannel::reference:
      return channel::reference;
    case HotChannel::truth:
      return channel::truth;
  }
  return "HDD_UNKNOWN";
}

const char* to_string(TransportKind kind) noexcept { return transport_names().name(kind); }

namespace {

// The hot channels over LCM udpm: one LCM instance per loop thread, as before the interface
// existed.
class LcmLoopTransport final : public LoopTransport {
 public:
  LcmLoopTransport(const std::string& process, WaitPolicy wait) : bus_(process), wait_(wait) {}
  TransportKind kind() const noexcept override { return TransportKind::lcm; }

  using LoopTransport::subscribe;
  void subscribe(HotChannel channel, RawHandler handler,
                 Wake /*every message wakes an LCM reader*/) override {
    handlers_.push_back(std::make_unique<RawHandler>(std::move(handler)));
    lcm_subscription_t* sub = lcm_subscribe(
        bus_.raw(), lcm_channel_name(channel),
        [](const lcm_recv_buf_t* rbuf, const char*, void* h) {
          (*static_cast<RawHandler*>(h))(static_cast<const uint8_t*>(rbuf->data),
                                         static_cast<int>(rbuf->data_size));
        },
        handlers_.back().get());
    lcm_subscription_set_queue_capacity(sub, kSubscriptionQueue);
  }
  void advertise(HotChannel) override {}
  bool wait_for_subscribers(double) override { return true; }
  bool wait_for_subscriptions(double) override { return true; }

  bool publish_bytes(HotChannel channel, const uint8_t* data, int size) noexcept override {
    return lcm_publish(bus_.raw(), lcm_channel_name(channel), data, static_cast<unsigned>(size)) ==
           0;
  }

  int dispatch(int64_t timeout_ns) noexcept override {
    int handled = 0;
    if (wait_.spin_ns >
        0) {  // poll the socket until a message is there or the spin budget is spent
      const int64_t until = monotonic_ns() + std::min(wait_.spin_ns, timeout_ns);
      while (handled == 0 && monotonic_ns() < until) handled = std::max(0, bus_.handle_timeout(0));
      timeout_ns = std::max<int64_t>(0, timeout_ns - wait_.spin_ns);
    }
    if (handled == 0) {
      const int first = bus_.handle_timeout(static_cast<int>((timeout_ns + 999'999) / 1'000'000));
      if (first <= 0) return first;
      handled = first;
    }
    for (int more; (more = bus_.handle_timeout(0)) > 0;) handled += more;
    return handled;
  }

 private:
  LcmBus bus_;
  WaitPolicy wait_;
  std::vector<std::unique_ptr<RawHandler>> handlers_;  // registered by address with LCM
};

}  // namespace

void prepare_process_transport(TransportKind kind, const std::string& process) {
  if (kind == TransportKind::shm) prepare_shm_process(process);
}

std::unique_ptr<LoopTransport> make_loop_transport(TransportKind kind, const std::string& process,
                                                   WaitPolicy wait, Delivery delivery) {
  if (kind == TransportKind::shm) return make_shm_transport(wait, delivery);
  return std::make_unique<LcmLoopTransport>(process, wait);
}

}  // namespace hddservo::transport
