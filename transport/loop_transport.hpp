#pragma once
// The loop's hot channels (position, control, reference, truth) behind one interface, so that a
// process main does not know which middleware carries them:
//   shm  iceoryx shared memory between the processes of one host (transport/shm_transport.cpp),
//   default; lcm  LCM udpm multicast (transport/lcm_bus.hpp), for a loop split across hosts and for
//   comparison runs.
// Either way the payload is the LCM-encoded message (same fingerprint): a hot-channel message is
// the same bytes on shared memory, on the observation bus (the bridge republishes shm onto LCM) and
// in run.lcmlog.
//
// Real-time use: subscribe, advertise and wait_for_peers at start-up; publish and dispatch in the
// loop, where neither allocates, locks or logs. A handler runs on the thread that calls dispatch().
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "common/realtime_kinds.hpp"
#include "transport/message_arrays.hpp"

namespace hddservo::transport {

enum class HotChannel : uint8_t { position, control, reference, truth };
inline constexpr int kHotChannelCount = 4;
const char* lcm_channel_name(HotChannel channel) noexcept;  // HDD_POSITION, HDD_CONTROL, ...

using hddservo::TransportKind;  // common/realtime_kinds.hpp: its names, read by the scenario loader
const char* to_string(TransportKind kind) noexcept;

// How a loop waits for its next input when nothing is there (README, "Wake-up strategy").
struct WaitPolicy {
  int64_t spin_ns = 0;  // poll for up to this long before blocking (0: block at once: a futex wake)
};

// The bytes of one message, valid only during the call.
using RawHandler = std::function<void(const uint8_t* data, int size)>;

// Whether a message on a subscribed channel ends a blocking dispatch (wakes the subscriber).
// `never`: the subscriber drains the channel on its own schedule (a poller, or a stream read when
// another channel's message comes), so the publisher's message costs it no wake-up. On shared
// memory that is what it says; on LCM every message arrives on the one socket and wakes the reader.
enum class Wake { on_message, never };

// What a subscriber that falls a whole queue behind costs its publishers. Real time: nothing, it
// loses its oldest messages (counted), so that no observer can ever hold up the loop. Lockstep has
// no deadline, and its promise is a run equal to `servo sim` that the monitor saw completely: there
// the monitor's queues are lossless and the loop's publishers wait while one of them is full. Only
// the monitor asks for lossless, and it never publishes on a hot channel, so no two processes can
// wait on each other. (Over shm a waiting publisher yields in a loop inside iceoryx until the queue
// has room; LCM has no back-pressure at all: there every subscription is `drop_oldest`, whatever is
// asked.)
enum class Delivery {
  drop_oldest,        // real time: publishers never wait, subscriptions lose their oldest messages
  wait_for_lossless,  // a lockstep loop: its publishers wait for lossless subscriptions; its own
                      // drop
  lossless,           // the lockstep monitor: its subscriptions are never overrun
};

class LoopTransport {
 public:
  virtual ~LoopTransport() = default;
  virtual TransportKind kind() const noexcept = 0;

  // Start-up only (these allocate).
  virtual void subscribe(HotChannel channel, RawHandler handler, Wake wake) = 0;
  void subscribe(HotChannel channel, RawHandler handler) {
    subscribe(channel, std::move(handler), Wake::on_message);
  }
  virtual void advertise(HotChannel channel) = 0;
  // Wait until every advertised channel has a subscriber (every subscription is acknowledged), or
  // the timeout passes; return whether they all connected. RouDi matches an offer, or a
  // subscription, with every peer that exists at that moment, so a process started after its peers
  // knows, once these return true, that the peers will see its first message and it will see
  // theirs. LCM has no connections: true.
  virtual bool wait_for_subscribers(double timeout_s) = 0;
  virtual bool wait_for_subscriptions(double timeout_s) = 0;

  // Real-time: publishes the bytes on an advertised channel; never blocks (a subscriber that falls
  // behind loses its oldest messages), unless the transport was made with
  // Delivery::wait_for_lossless for a lockstep run. Returns false when the message could not be
  // sent.
  virtual bool publish_bytes(HotChannel channel, const uint8_t* data, int size) noexcept = 0;
  // Real-time: hands every message that is there to its handler, in subscription order per call (so
  // subscribe the channel whose messages should be seen first first); when none is there, waits up
  // to timeout_ns for one (the policy says how). Returns the number handled (0: the timeout
  // passed), < 0 on a transport error.
  virtual int dispatch(int64_t timeout_ns) noexcept = 0;

  // Start-up only, after subscribe(channel): from now on dispatch() calls on_loss() in the stream,
  // just before the first message it takes after `channel`'s queue overflowed (lost its oldest
  // messages), so a reader that counts seq gaps across a loss (the bridge) finds the gap right
  // after it. The queue's missed-data flag is read before every take: a loss lies between the
  // message taken before the read and the one taken after it, so the report is in place unless the
  // overflow falls in the instant between a read and its take. LCM reports nothing (a full socket
  // buffer drops unseen).
  virtual void report_losses(HotChannel /*channel*/, std::function<void()> /*on_loss*/) {}

  // Encodes into a buffer sized at construction (no allocation) and publishes.
  template <typename Msg>
  bool publish(HotChannel channel, const Msg& msg) noexcept {
    const int n = msg.encode(buffer_.data(), 0, static_cast<int>(buffer_.size()));
    return n >= 0 && publish_bytes(channel, buffer_.data(), n);
  }

 private:
  std::array<uint8_t, 4096> buffer_{};  // the largest hot message, plant_truth_t, is 1,272 bytes
};

// The process-wide part of a transport, done once per process while it is still single-threaded,
// before any LCM bus exists (joining a mount namespace needs that): for shm it enters the launch's
// own IPC and mount namespaces (HDDSERVO_SHM_NAMESPACE_PID, set by the launcher: a private /dev/shm
// and socket folder, so two launches never share a RouDi) and registers the process with RouDi.
void prepare_process_transport(TransportKind kind, const std::string& process);

// The hot-channel transport of one loop thread. Create it after entering real time (LCM's receive
// thread inherits the creator's scheduling).
std::unique_ptr<LoopTransport> make_loop_transport(TransportKind kind, const std::string& process,
                                                   WaitPolicy wait = {},
                                                   Delivery delivery = Delivery::drop_oldest);

}  // namespace hddservo::transport
