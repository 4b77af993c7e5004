#include "transport/observation_bridge.hpp"

#include <spdlog/spdlog.h>
#include <sys/resource.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "transport/message_arrays.hpp"

namespace hddservo::transport {

void BridgeCounts::taken(HotChannel channel, int64_t seq) noexcept {
  Channel& c = channels_[static_cast<size_t>(channel)];
  if (c.gap_pending && c.last_seq >= 0 && seq > c.last_seq + 1)
    c.lost += channel == HotChannel::position || channel == HotChannel::control
                  ? seq - c.last_seq - 1
                  : 1;
  c.gap_pending = false;
  c.last_seq = seq;
  ++c.taken;
}

void BridgeCounts::overflowed(HotChannel channel) noexcept {
  Channel& c = channels_[static_cast<size_t>(channel)];
  ++c.overflows;
  c.gap_pending = true;
}

BridgeCounts::Totals BridgeCounts::totals() const noexcept {
  Totals t;
  for (const Channel& c : channels_)
    t.taken += c.taken, t.published += c.published, t.lost += c.lost, t.overflows += c.overflows;
  return t;
}

std::string BridgeCounts::describe() const {
  std::string text;
  for (int i = 0; i < kHotChannelCount; ++i) {
    const Channel& c = channels_[static_cast<size_t>(i)];
    text += std::string(i ? ", " : "") + lcm_channel_name(static_cast<HotChannel>(i)) + " " +
            std::to_string(c.taken) + " taken, " + std::to_string(c.published) + " published / " +
            std::to_string(c.lost) + " lost";
  }
  return text + ", LCM send failures " + std::to_string(send_failures_);
}

namespace {

// plant_truth_t's int16 n (the batch's samples) follows its launch key (message_arrays.hpp's
// layout): bytes 36..37. -1 when the bytes are too short to hold it.
constexpr int kWireTruthCountOffset = kWireKeyOffset + 8;
int wire_truth_count(const uint8_t* data, int size) noexcept {
  if (size < kWireTruthCountOffset + 2) return -1;
  return static_cast<int16_t>(
      static_cast<uint16_t>((data[kWireTruthCountOffset] << 8) | data[kWireTruthCountOffset + 1]));
}

}  // namespace

LiveView::LiveView(int64_t every) : every_(every) {
  if (every < 1)
    throw std::invalid_argument(
        "the live view's decimation must be at least 1 (every sample), got " +
        std::to_string(every));
}

bool LiveView::publishes(HotChannel channel, const uint8_t* data, int size) const noexcept {
  if (every_ == 1 || channel == HotChannel::reference) return true;
  const int64_t seq = wire_seq(data, size);
  if (seq < 0) return true;  // not a message of ours: lcm-spy shows it as it came
  // The samples the message holds: [seq, seq + n - 1]; one but for a truth batch.
  const int64_t n = channel == HotChannel::truth ? std::max(1, wire_truth_count(data, size)) : 1;
  // A multiple of `every` in [seq, seq + n - 1]: the first at or after seq is (every - seq mod
  // every) mod every samples on (no sum that could overflow a forged seq).
  const int64_t to_next_multiple = (every_ - seq % every_) % every_;
  return to_next_multiple <= n - 1;
}

int64_t default_live_view_every(int64_t wall_period_ns) {
  if (wall_period_ns <= 0) return 1;
  const double f_wall_hz = 1e9 / static_cast<double>(wall_period_ns);
  return std::max<int64_t>(1, static_cast<int64_t>(std::ceil(f_wall_hz / kLiveViewHz - 1e-9)));
}

void forward_every_channel(LcmBus& from, LcmBus& to) {
  lcm_subscription_t* forward = lcm_subscribe(
      from.raw(), ".*",
      [](const lcm_recv_buf_t* rbuf, const char* ch, void* o) {
        lcm_publish(static_cast<LcmBus*>(o)->raw(), ch, rbuf->data, rbuf->data_size);
      },
      &to);
  lcm_subscription_set_queue_capacity(forward, kSubscriptionQueue);
}

RtStatus enter_bridge_scheduling(int priority, int cpu, bool allow_rt) {
  RtStatus rt;
  if (!allow_rt) return rt;
  if (priority > 0) return enter_realtime({.priority = priority, .cpu = cpu, .lock_memory = false});
  if (setpriority(PRIO_PROCESS, 0, kBridgeNice) != 0)
    spdlog::warn("bridge: could not set nice {} ({}); it may drop messages under load", kBridgeNice,
                 std::strerror(errno));
  if (cpu >= 0 && !enter_realtime({.priority = 0, .cpu = cpu, .lock_memory = false}).pinned)
    spdlog::warn("bridge: could not pin to CPU {} ({})", cpu, std::strerror(errno));
  return rt;
}

}  // namespace hddservo::transport
