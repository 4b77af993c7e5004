#include "transport/timing_reporter.hpp"

#include <chrono>

#include "common/rt_loop.hpp"
#include "hddservo/loop_timing_t.hpp"

namespace hddservo {

void LoopCounters::store(const Snapshot& s) noexcept {
  constexpr auto r = std::memory_order_relaxed;
  cycles.store(s.cycles, r);
  overruns.store(s.overruns, r);
  deadline_misses.store(s.deadline_misses, r);
  missing_inputs.store(s.missing_inputs, r);
  last_seq.store(s.last_seq, r);
  bad_inputs.store(s.bad_inputs, r);
  refused_inputs.store(s.refused_inputs, r);
  skipped_inputs.store(s.skipped_inputs, r);
  allocations.store(alloc_counter::this_thread_count(), r);
}

TimingReporter::TimingReporter(std::string process, int32_t sender_id, int64_t period_ns,
                               bool realtime, int32_t bin_ns)
    : process_(std::move(process)),
      sender_id_(sender_id),
      period_ns_(period_ns),
      realtime_(realtime),
      wake_(bin_ns),
      exec_(bin_ns) {}

TimingReporter::~TimingReporter() { stop(); }

void TimingReporter::drain() noexcept {
  TimingSample s;
  while (ring_.try_pop(s)) {
    wake_.record(s.wake_latency_ns, s.seq);
    exec_.record(s.exec_ns, s.seq);
  }
}

void TimingReporter::publish_report(LcmBus& bus) {
  drain();
  hddservo::loop_timing_t m;
  m.seq = ++report_seq_;
  m.sender_id = sender_id_;
  m.t_mono_ns = monotonic_ns();
  m.process = process_;
  m.realtime = realtime_ ? 1 : 0;
  m.period_ns = period_ns_;
  m.cycles = counters.cycles.load();
  m.overruns = counters.overruns.load();
  m.deadline_misses = counters.deadline_misses.load();
  m.missing_inputs = counters.missing_inputs.load();
  m.refused_inputs = counters.refused_inputs.load();
  m.skipped_inputs = counters.skipped_inputs.load();
  m.allocations = counters.allocations.load();
  m.last_seq = counters.last_seq.load();
  m.bin_ns = wake_.bin_ns();
  m.n_bins = LatencyHistogram::kBins;
  m.wake_latency.assign(wake_.bins().begin(), wake_.bins().end());
  m.wake_overflow = wake_.overflow();
  m.wake_max_ns = wake_.max_ns();
  m.wake_max_seq = wake_.max_seq();
  m.exec_time.assign(exec_.bins().begin(), exec_.bins().end());
  m.exec_overflow = exec_.overflow();
  m.exec_max_ns = exec_.max_ns();
  m.exec_max_seq = exec_.max_seq();
  bus.lcm().publish(channel::timing, &m);
}

void TimingReporter::start(LcmBus& bus, int interval_ms) {
  bus_ = &bus;
  running_ = true;
  thread_ = std::thread([this, interval_ms] {
    (void)leave_loop_cpu_and_priority();  // not part of the loop (common/rt_loop.hpp says why)
    while (running_.load()) {
      for (int i = 0; i < interval_ms / 10 && running_.load(); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      publish_report(*bus_);
    }
  });
}

void TimingReporter::stop() {
  if (!thread_.joinable()) return;
  running_ = false;
  thread_.join();
  publish_report(*bus_);
}

}  // namespace hddservo
