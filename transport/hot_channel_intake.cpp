#include "transport/hot_channel_intake.hpp"

#include <chrono>

#include "common/rt_loop.hpp"

namespace hddservo::transport {

HotChannelIntake::HotChannelIntake(LoopTransport& hot, size_t ring_bytes, int64_t poll_period_ns, int fifo_priority)
    : hot_(hot), ring_(ring_bytes), poll_period_ns_(poll_period_ns), fifo_priority_(fifo_priority) {
  for (int i = 0; i < kHotChannelCount; ++i)
    hot_.subscribe(static_cast<HotChannel>(i), [this, i](const uint8_t* data, int size) {
      // The log's timestamp on LCM's clock (wall time [us], as lcm_recv_buf_t.recv_utime), so that the
      // shared-memory and LCM events of one run.lcmlog interleave in time for lcm-logplayer.
      const auto now = std::chrono::system_clock::now().time_since_epoch();
      const int64_t utime = std::chrono::duration_cast<std::chrono::microseconds>(now).count();
      if (ring_.try_push(static_cast<uint32_t>(i), utime, data, static_cast<uint32_t>(size)))
        records_.fetch_add(1, std::memory_order_relaxed);
      else
        ring_full_.fetch_add(1, std::memory_order_relaxed);
    });
}

HotChannelIntake::~HotChannelIntake() { stop(); }

void HotChannelIntake::start() { thread_ = std::thread([this] { run(); }); }

void HotChannelIntake::stop() {
  if (!thread_.joinable()) return;
  stop_.store(true);
  thread_.join();
}

void HotChannelIntake::poll_once() noexcept {
  for (int i = 0; i < kHotChannelCount; ++i)
    if (hot_.lost_messages_since_last_call(static_cast<HotChannel>(i))) queue_overflows_.fetch_add(1, std::memory_order_relaxed);
  (void)hot_.dispatch(0);
  const size_t used = ring_.used();
  if (used > peak_bytes_.load(std::memory_order_relaxed)) peak_bytes_.store(used, std::memory_order_relaxed);
}

void HotChannelIntake::run() {
  if (fifo_priority_ > 0)
    realtime_.store(enter_realtime({.priority = fifo_priority_, .cpu = -1, .lock_memory = false}).fifo);
  PeriodicClock clock(poll_period_ns_, monotonic_ns());
  while (!stop_.load(std::memory_order_relaxed)) {
    poll_once();
    (void)clock.wait_next();
  }
  poll_once();
}

int HotChannelIntake::drain(const std::function<void(HotChannel, const uint8_t*, int, int64_t)>& on_message) {
  int n = 0;
  while (ring_.try_pop([&](const SpscByteRing::Record& r) {
    on_message(static_cast<HotChannel>(r.tag), r.data, static_cast<int>(r.size), r.stamp);
  }))
    ++n;
  return n;
}

IntakeCounts HotChannelIntake::counts() const {
  return {.records = records_.load(), .ring_full = ring_full_.load(), .queue_overflows = queue_overflows_.load(),
          .peak_bytes = peak_bytes_.load(), .capacity_bytes = ring_.capacity()};
}

}  // namespace hddservo::transport
