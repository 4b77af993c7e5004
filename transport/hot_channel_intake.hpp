#pragma once
// An observer's intake of the hot channels over shared memory (the monitor's and the bridge's): a
// thread of its own that empties the transport's subscriber queues every `poll_period_ns` into a
// large byte ring, so that the observer's main thread (the monitor's decoding, trace, run.lcmlog
// and status line; the bridge's LCM sends) may fall behind for seconds without a message being
// lost.
//
// Why: a shared-memory subscriber queue holds 256 messages of its channel, 25.6 ms of positions at
// 10 kHz. A 60 s soak at 10 kHz with the monitor draining them itself loses 8,331 positions while a
// build runs on the other core: the monitor is not real-time and is preempted longer than that. The
// intake thread is (SCHED_FIFO at `fifo_priority`, on `cpu`: the soak puts it on the loop's CPU,
// where CPU 0's stalls of up to 130 ms do not reach it, scenario.hpp `intake`), and cheap: it wakes
// once per poll period, not once per message, and only copies bytes; the ring (64 MB by default)
// holds 19 s of the 10 kHz loop. What it cannot keep (the ring full, or a queue that overflowed
// before a poll) is counted, never hidden: an overflow is handed on in stream order (drain's
// on_overflow), and counts() says where messages were lost.
#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <span>
#include <thread>

#include "common/cpu_window.hpp"
#include "common/spsc_byte_ring.hpp"
#include "transport/loop_transport.hpp"

namespace hddservo::transport {

struct IntakeCounts {
  int64_t records = 0;    // messages put in the ring (copied, or their seq only: copy_only_if)
  int64_t ring_full = 0;  // messages lost because the ring was full
  int64_t queue_overflows =
      0;  // polls that found a subscriber queue had overflowed (messages lost before)
  size_t peak_bytes = 0;  // the ring's fullest [bytes]
  size_t capacity_bytes = 0;
};

// One poll that came much later than its period (a stall of the intake thread), with what the
// kernel says the thread did meanwhile, so that a queue overflow can be put down to its cause:
// run_delay (woken but waiting for the CPU: a higher priority or throttling), faults (memory),
// voluntary switches beyond the poll's own sleep (blocked on a lock or I/O), involuntary switches
// (preempted while running).
struct IntakeStall {
  int64_t at_ns = 0;   // when the late poll ran [ns since the intake started]
  int64_t gap_ns = 0;  // since the poll before it [ns]
  int64_t run_delay_ns =
      0;  // time runnable but not running over the gap (/proc/thread-self/schedstat) [ns]
  int64_t minor_faults = 0, major_faults = 0, voluntary_switches = 0, involuntary_switches = 0;
};

class HotChannelIntake {
 public:
  // Subscribes to every hot channel on `hot` (which must not be dispatched by anyone else from now
  // on). fifo_priority 0: the thread stays SCHED_OTHER; cpu -1: on the process's CPUs.
  HotChannelIntake(LoopTransport& hot, size_t ring_bytes = size_t{64} << 20,
                   int64_t poll_period_ns = 1'000'000, int fifo_priority = 1, int cpu = -1);
  ~HotChannelIntake();
  HotChannelIntake(const HotChannelIntake&) = delete;
  HotChannelIntake& operator=(const HotChannelIntake&) = delete;

  // Before start(): copy into the ring only the messages keep(channel, data, size) accepts (on the
  // intake thread: it must be cheap and must not allocate); of each other message only its sample
  // index (transport::wire_seq) goes in, a 16-byte record in place of the message's 16 + its bytes,
  // and drain hands it to on_seq_only. The bridge's use: it forwards one sample in 53 to lcm-spy
  // but counts every message, and the copies, the clock read and its own handling of the rest
  // were most of its work. Without a filter every message is copied (the monitor's use).
  void copy_only_if(std::function<bool(HotChannel, const uint8_t*, int)> keep);
  void start();
  // Stops the thread after one last poll (so nothing already queued is left behind).
  void stop();
  // Hands every message in the ring to on_message(channel, data, size, recv_utime [us, wall clock])
  // on the calling thread, each queue overflow, where it happened in the stream, to
  // on_overflow(channel) if given, and each message that copy_only_if left uncopied, in its place
  // in the stream, to on_seq_only(channel, seq) if given; returns how many messages (of both
  // kinds).
  int drain(const std::function<void(HotChannel, const uint8_t*, int, int64_t)>& on_message,
            const std::function<void(HotChannel)>& on_overflow = nullptr,
            const std::function<void(HotChannel, int64_t)>& on_seq_only = nullptr);
  // The process's CPU while messages came (common/cpu_window.hpp): marked by each drain that handed
  // on at least one message, so from the first drain of the run to the last. Read on the draining
  // thread.
  const CpuWindow& cpu_in_run() const noexcept { return cpu_in_run_; }
  // The intake thread's own CPU time over its life [s]. Read after stop().
  double thread_cpu_s() const noexcept { return static_cast<double>(thread_cpu_ns_) * 1e-9; }
  // Safe to read at any time (the thread's own counters, published after each poll).
  IntakeCounts counts() const;
  bool realtime() const { return realtime_.load(); }
  // The polls that came at least kStallPolls periods late (the first kMaxStalls of them), and how
  // many in all. Read after stop().
  static constexpr int kStallPolls = 5, kMaxStalls = 16;
  int stall_count() const { return stall_count_; }
  const IntakeStall& stall(int i) const { return stalls_[static_cast<size_t>(i)]; }
  int64_t max_gap_ns() const { return max_gap_ns_; }

 private:
  void run();
  void poll_once() noexcept;
  static constexpr uint32_t kOverflowTag =
      1000;  // ring tag of an overflow marker: kOverflowTag + channel
  // Ring tag of a message left uncopied: kSeqOnlyTag + channel, its seq in the record's stamp.
  static constexpr uint32_t kSeqOnlyTag = 2000;
  std::function<bool(HotChannel, const uint8_t*, int)> keep_;  // empty: copy everything

  LoopTransport& hot_;
  SpscByteRing ring_;
  int64_t poll_period_ns_;
  int fifo_priority_, cpu_;
  std::thread thread_;
  std::atomic<bool> stop_{false}, realtime_{false};
  std::atomic<int64_t> records_{0}, ring_full_{0}, queue_overflows_{0};
  std::atomic<size_t> peak_bytes_{0};

  // The thread's own bookkeeping for IntakeStall (written by the intake thread only; read after
  // stop()).
  struct ThreadUsage {
    int64_t at_ns = 0, run_delay_ns = 0, minor_faults = 0, major_faults = 0, voluntary = 0,
            involuntary = 0;
  };
  ThreadUsage usage_now() const noexcept;
  void note_poll(const ThreadUsage& now) noexcept;
  int schedstat_fd_ = -1;
  int64_t started_ns_ = 0, max_gap_ns_ = 0;
  ThreadUsage last_{};
  std::array<IntakeStall, kMaxStalls> stalls_{};
  int stall_count_ = 0;
  int64_t thread_cpu_ns_ = 0;
  CpuWindow cpu_in_run_;  // the draining thread's
};

// summary.json's monitor_intake (README, summary.json keys): the counts, whether the thread was
// real-time, its longest poll gap [ms] and the stalls recorded (at_s [s], gap_ms, run_delay_ms
// [ms], the kernel's counts):
// {"records", "ring_full", "queue_overflows", "peak_bytes", "capacity_bytes", "realtime",
// "max_poll_gap_ms",
//  "stall_count", "stalls": [{"at_s", "gap_ms", "run_delay_ms", "minor_faults", "major_faults",
//  "voluntary_switches", "involuntary_switches"}, ...]}.
nlohmann::json intake_report_json(const IntakeCounts& counts, bool realtime, int64_t max_gap_ns,
                                  int stall_count, std::span<const IntakeStall> stalls);
// The same for an intake that has stopped.
nlohmann::json intake_report_json(const HotChannelIntake& intake);

}  // namespace hddservo::transport
