#pragma once
// The non-real-time half of every loop: the real-time thread pushes one TimingSample per iteration
// into an SPSC ring and bumps a few atomic counters; a reporter thread drains the ring into
// fixed-bin histograms and publishes loop_timing_t once a second. The real-time side never blocks,
// allocates or logs; if the ring is full the sample is dropped and counted (it never is at 1 s
// reporting).
#include <atomic>
#include <cstdint>
#include <string>
#include <thread>

#include "common/histogram.hpp"
#include "common/spsc_ring.hpp"
#include "transport/lcm_bus.hpp"

namespace hddservo {

struct TimingSample {
  int64_t seq;
  int64_t wake_latency_ns;  // actual minus intended wake time
  int64_t exec_ns;          // time from wake to the end of the iteration's work
};

struct LoopCounters {
  std::atomic<int64_t> cycles{0}, overruns{0}, deadline_misses{0}, missing_inputs{0},
      allocations{0}, last_seq{-1};
  std::atomic<int64_t> dropped_samples{0}, bad_inputs{0}, wrong_type{0};
  std::atomic<int64_t> refused_inputs{0}, skipped_inputs{0};

  // One iteration's counts from a node, plus the calling thread's allocation count (real-time
  // safe).
  struct Snapshot {
    int64_t cycles = 0, overruns = 0, deadline_misses = 0, missing_inputs = 0, last_seq = -1,
            bad_inputs = 0, refused_inputs = 0, skipped_inputs = 0;
  };
  void store(const Snapshot& s) noexcept;
};

class TimingReporter {
 public:
  TimingReporter(std::string process, int32_t sender_id, int64_t period_ns, bool realtime,
                 int32_t bin_ns = 1000);
  ~TimingReporter();

  // Real-time side.
  void push(const TimingSample& s) noexcept {
    if (!ring_.try_push(s)) counters.dropped_samples.fetch_add(1, std::memory_order_relaxed);
  }
  LoopCounters counters;

  // Non-real-time side: starts the thread that drains and publishes on `bus` (a bus of its own, not
  // the real-time thread's) every `interval_ms`.
  void start(LcmBus& bus, int interval_ms = 1000);
  void stop();  // drains, publishes a final report, joins
  void drain() noexcept;
  void publish_report(LcmBus& bus);

  void set_realtime(bool realtime) { realtime_ = realtime; }  // before start()
  const LatencyHistogram& wake() const { return wake_; }
  const LatencyHistogram& exec() const { return exec_; }

 private:
  std::string process_;
  int32_t sender_id_;
  int64_t period_ns_;
  bool realtime_;
  int64_t report_seq_ = 0;
  SpscRing<TimingSample, 1 << 16> ring_;
  LatencyHistogram wake_, exec_;
  std::thread thread_;
  std::atomic<bool> running_{false};
  LcmBus* bus_ = nullptr;
};

}  // namespace hddservo
