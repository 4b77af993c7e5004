#pragma once
// The monitor's intake of the hot channels over shared memory: a thread of its own that empties the
// transport's subscriber queues every `poll_period_ns` into a large byte ring, so that the monitor's main
// thread (decoding, the trace, writing run.lcmlog, the status line) may fall behind for seconds without a
// message being lost.
//
// Why: a shared-memory subscriber queue holds 256 messages, 6.4 ms of a 10 kHz loop's four hot channels.
// A 60 s soak at 10 kHz with the monitor draining them itself lost 8,331 positions while a build ran on the
// other core (2026-12-15): the monitor is not real-time and was preempted longer than that. The intake
// thread is (SCHED_FIFO at `fifo_priority`, any CPU), and cheap: it wakes once per poll period, not once
// per message, and only copies bytes; the ring (64 MB by default) holds 19 s of the 10 kHz loop.
// What it cannot keep (the ring full, or a queue that overflowed before a poll) is counted, never hidden:
// the monitor's trace shows the gaps by channel and seq, and counts() says where they were lost.
#include <atomic>
#include <cstdint>
#include <functional>
#include <thread>

#include "common/spsc_byte_ring.hpp"
#include "transport/loop_transport.hpp"

namespace hddservo::transport {

struct IntakeCounts {
  int64_t records = 0;          // messages copied into the ring
  int64_t ring_full = 0;        // messages lost because the ring was full
  int64_t queue_overflows = 0;  // polls that found a subscriber queue had overflowed (messages lost before)
  size_t peak_bytes = 0;        // the ring's fullest [bytes]
  size_t capacity_bytes = 0;
};

class HotChannelIntake {
 public:
  // Subscribes to every hot channel on `hot` (which must not be dispatched by anyone else from now on).
  HotChannelIntake(LoopTransport& hot, size_t ring_bytes = size_t{64} << 20, int64_t poll_period_ns = 1'000'000,
                   int fifo_priority = 1);
  ~HotChannelIntake();
  HotChannelIntake(const HotChannelIntake&) = delete;
  HotChannelIntake& operator=(const HotChannelIntake&) = delete;

  void start();
  // Stops the thread after one last poll (so nothing already queued is left behind).
  void stop();
  // Hands every message in the ring to on_message(channel, data, size, recv_utime [us, wall clock]) on the
  // calling thread; returns how many.
  int drain(const std::function<void(HotChannel, const uint8_t*, int, int64_t)>& on_message);
  // Safe to read at any time (the thread's own counters, published after each poll).
  IntakeCounts counts() const;
  bool realtime() const { return realtime_.load(); }

 private:
  void run();
  void poll_once() noexcept;

  LoopTransport& hot_;
  SpscByteRing ring_;
  int64_t poll_period_ns_;
  int fifo_priority_;
  std::thread thread_;
  std::atomic<bool> stop_{false}, realtime_{false};
  std::atomic<int64_t> records_{0}, ring_full_{0}, queue_overflows_{0};
  std::atomic<size_t> peak_bytes_{0};
};

}  // namespace hddservo::transport
