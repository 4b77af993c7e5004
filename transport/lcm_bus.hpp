#pragma once
// LCM transport helpers: the session's URL, a start-up receive check, and allocation-free publish
// and receive of the fixed-size loop messages.
//
// The network rule: UDP multicast with ttl=0, on loopback, inside the private network namespace
// that `servo launch` creates. Nothing here ever names another address.
#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/loop_signals.hpp"
#include "transport/message_arrays.hpp"

namespace hddservo {

namespace channel {
inline constexpr const char* position = "HDD_POSITION";
inline constexpr const char* control = "HDD_CONTROL";
inline constexpr const char* reference = "HDD_REFERENCE";
inline constexpr const char* seek_command = "HDD_SEEK_CMD";
inline constexpr const char* timing = "HDD_TIMING";
inline constexpr const char* truth = "HDD_TRUTH";
inline constexpr const char* event = "HDD_EVENT";
inline constexpr const char* plant_reset =
    "HDD_PLANT_RESET";  // seek_command_t from kLauncher: release a retract
inline constexpr const char* pes_spectrum =
    "HDD_PES_SPECTRUM";  // monitor output (pes_spectrum_t); not ingested
// LcmBus's start-up receive check publishes probes (event_t, kind "probe") on probe_prefix + pid;
// the monitor leaves them out of run.lcmlog (lcm tools could not decode them).
inline constexpr const char* probe_prefix = "HDD_PROBE_";
inline bool is_probe(const char* channel_name) {
  return std::strncmp(channel_name, probe_prefix, std::strlen(probe_prefix)) == 0;
}
}  // namespace channel

// Sender ids: common/loop_signals.hpp (SenderId).

// recv_buf_size: a 2 MiB socket buffer (the kernel caps it at net.core.rmem_max) holds about 100 ms
// of the loop's traffic, so a receiver descheduled for a few milliseconds does not drop packets.
// LCM queues at most 30 undelivered messages per subscription by default and silently drops the
// rest; every subscription here gets this bound instead (about 2 s of the loop's traffic).
inline constexpr int kSubscriptionQueue = 10000;

inline constexpr const char* kDefaultLcmUrl =
    "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=2097152";

// HDDSERVO_LCM_URL if set, else the default (ttl=0). Refuses a udpm URL with a ttl other than 0.
std::string lcm_url();

// The observation bus of a shared-memory launch: the bridge republishes the hot channels and the
// control bus there, for lcm-spy and any LCM tool. A port of its own, so that the full-rate stream
// does not reach the sockets of the monitor, the launcher and the processes on the control bus
// (every socket in a multicast group receives every packet). HDDSERVO_OBSERVE_URL overrides it
// (ttl=0 required).
inline constexpr const char* kDefaultObservationUrl =
    "udpm://239.255.76.67:7668?ttl=0&recv_buf_size=2097152";
std::string observation_url();

class TransportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class LcmBus {
 public:
  // Creates the LCM instance and checks that it can receive its own multicast; throws
  // TransportError with what to do otherwise (the usual cause: no multicast route on lo).
  enum class Use { send_and_receive, send_only };
  // A send-only bus skips the receive check: subscribing would start LCM's receive thread, which
  // reads every packet on the group, and every socket in the group costs each sender one more
  // loopback copy.
  explicit LcmBus(const std::string& process, const std::string& url = lcm_url(),
                  Use use = Use::send_and_receive);
  LcmBus(const std::string& process, Use use) : LcmBus(process, lcm_url(), use) {}

  lcm::LCM& lcm() { return lcm_; }
  lcm_t* raw() { return lcm_.getUnderlyingLCM(); }
  int fd() { return lcm_.getFileno(); }
  const std::string& url() const { return url_; }

  // Encodes into a buffer sized at construction and publishes the bytes: no allocation for
  // fixed-size types. Returns false when encoding or sending failed.
  template <typename Msg>
  bool publish(const char* channel_name, const Msg& msg) noexcept {
    const int n = msg.encode(buffer_.data(), 0, static_cast<int>(buffer_.size()));
    if (n < 0) return false;
    return lcm_publish(raw(), channel_name, buffer_.data(), static_cast<unsigned>(n)) == 0;
  }

  // Waits up to timeout_ms for traffic and dispatches it; returns >0 handled, 0 timeout, <0 error.
  int handle_timeout(int timeout_ms) { return lcm_.handleTimeout(timeout_ms); }

 private:
  std::string url_;
  lcm::LCM lcm_;
  std::vector<uint8_t> buffer_;
};

// Raw subscription decoding into a preallocated message: the callback sees the decoded message or,
// when the bytes are not of type Msg (fingerprint mismatch, truncated), a decode failure it counts.
template <typename Msg, typename Handler>
class TypedSubscription {
 public:
  TypedSubscription(LcmBus& bus, const char* channel_name, Handler handler)
      : handler_(std::move(handler)) {
    transport::reserve_arrays(msg_);
    sub_ = lcm_subscribe(bus.raw(), channel_name, &TypedSubscription::dispatch, this);
    lcm_subscription_set_queue_capacity(sub_, kSubscriptionQueue);
  }
  // Registered by address with LCM: never copied or moved.
  TypedSubscription(const TypedSubscription&) = delete;
  TypedSubscription& operator=(const TypedSubscription&) = delete;
  ~TypedSubscription() = default;  // the LCM instance outlives its subscriptions and frees them
  int64_t decode_errors() const { return decode_errors_; }

 private:
  static void dispatch(const lcm_recv_buf_t* rbuf, const char* channel, void* self_ptr) {
    auto* self = static_cast<TypedSubscription*>(self_ptr);
    const auto* bytes = static_cast<const uint8_t*>(rbuf->data);
    const int size = static_cast<int>(rbuf->data_size);
    if (!transport::decode_checked(self->msg_, bytes, size)) {
      ++self->decode_errors_;
      self->handler_(nullptr, channel, rbuf->recv_utime);
      return;
    }
    self->handler_(&self->msg_, channel, rbuf->recv_utime);
  }
  Handler handler_;
  Msg msg_{};
  lcm_subscription_t* sub_ = nullptr;
  int64_t decode_errors_ = 0;
};

}  // namespace hddservo
