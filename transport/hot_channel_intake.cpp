#include "transport/hot_channel_intake.hpp"

#include <fcntl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <stdexcept>
#include <vector>

#include "common/rt_loop.hpp"
#include "transport/message_arrays.hpp"

namespace hddservo::transport {

HotChannelIntake::HotChannelIntake(LoopTransport& hot, size_t ring_bytes, int64_t poll_period_ns,
                                   int fifo_priority, int cpu)
    : hot_(hot),
      ring_(ring_bytes),
      poll_period_ns_(poll_period_ns),
      fifo_priority_(fifo_priority),
      cpu_(cpu) {
  for (int i = 0; i < kHotChannelCount; ++i)
    // Wake::never: the thread polls; a message need not post anyone.
    hot_.subscribe(
        static_cast<HotChannel>(i),
        [this, i](const uint8_t* data, int size) {
          if (keep_ && !keep_(static_cast<HotChannel>(i), data, size)) {
            if (ring_.try_push(kSeqOnlyTag + static_cast<uint32_t>(i), wire_seq(data, size),
                               nullptr, 0))
              records_.fetch_add(1, std::memory_order_relaxed);
            else
              ring_full_.fetch_add(1, std::memory_order_relaxed);
            return;
          }
          // The log's timestamp on LCM's clock (wall time [us], as lcm_recv_buf_t.recv_utime), so
          // that the shared-memory and LCM events of one run.lcmlog interleave in time for
          // lcm-logplayer.
          const auto now = std::chrono::system_clock::now().time_since_epoch();
          const int64_t utime = std::chrono::duration_cast<std::chrono::microseconds>(now).count();
          if (ring_.try_push(static_cast<uint32_t>(i), utime, data, static_cast<uint32_t>(size)))
            records_.fetch_add(1, std::memory_order_relaxed);
          else
            ring_full_.fetch_add(1, std::memory_order_relaxed);
        },
        Wake::never);
  // An overflow goes into the ring too, as an empty record tagged kOverflowTag + channel, in the
  // stream where the transport reports it (just before the first message after the loss): a reader
  // that must know where the loss was (the bridge's count of lost seqs) sees it in order.
  for (int i = 0; i < kHotChannelCount; ++i)
    hot_.report_losses(static_cast<HotChannel>(i), [this, i] {
      queue_overflows_.fetch_add(1, std::memory_order_relaxed);
      (void)ring_.try_push(kOverflowTag + static_cast<uint32_t>(i), 0, nullptr,
                           0);  // full: ring_full counts what follows
    });
}

HotChannelIntake::~HotChannelIntake() { stop(); }

void HotChannelIntake::copy_only_if(std::function<bool(HotChannel, const uint8_t*, int)> keep) {
  if (thread_.joinable() || stop_.load())  // running, or stopped (stop() sets stop_)
    throw std::logic_error("HotChannelIntake::copy_only_if: the intake has already started");
  keep_ = std::move(keep);
}

void HotChannelIntake::start() {
  thread_ = std::thread([this] { run(); });
}

void HotChannelIntake::stop() {
  if (!thread_.joinable()) return;
  stop_.store(true);
  thread_.join();
}

void HotChannelIntake::poll_once() noexcept {
  (void)hot_.dispatch(0);
  const size_t used = ring_.used();
  if (used > peak_bytes_.load(std::memory_order_relaxed))
    peak_bytes_.store(used, std::memory_order_relaxed);
}

HotChannelIntake::ThreadUsage HotChannelIntake::usage_now() const noexcept {
  ThreadUsage u;
  u.at_ns = monotonic_ns();
  rusage r{};
  if (getrusage(RUSAGE_THREAD, &r) == 0) {
    u.minor_faults = r.ru_minflt;
    u.major_faults = r.ru_majflt;
    u.voluntary = r.ru_nvcsw;
    u.involuntary = r.ru_nivcsw;
  }
  // schedstat: "<ns on the CPU> <ns runnable, waiting for it> <timeslices>".
  char text[96];
  if (schedstat_fd_ >= 0) {
    const ssize_t n = ::pread(schedstat_fd_, text, sizeof text - 1, 0);
    if (n > 0) {
      text[n] = '\0';
      char* end = nullptr;
      (void)std::strtoll(text, &end, 10);
      u.run_delay_ns = std::strtoll(end, nullptr, 10);
    }
  }
  return u;
}

void HotChannelIntake::note_poll(const ThreadUsage& now) noexcept {
  const int64_t gap = now.at_ns - last_.at_ns;
  max_gap_ns_ = std::max(max_gap_ns_, gap);
  if (gap >= kStallPolls * poll_period_ns_) {
    if (stall_count_ < kMaxStalls)
      stalls_[static_cast<size_t>(stall_count_)] = {
          .at_ns = now.at_ns - started_ns_,
          .gap_ns = gap,
          .run_delay_ns = now.run_delay_ns - last_.run_delay_ns,
          .minor_faults = now.minor_faults - last_.minor_faults,
          .major_faults = now.major_faults - last_.major_faults,
          .voluntary_switches = now.voluntary - last_.voluntary,
          .involuntary_switches = now.involuntary - last_.involuntary};
    ++stall_count_;
  }
  last_ = now;
}

void HotChannelIntake::run() {
  if (fifo_priority_ > 0)
    realtime_.store(
        enter_realtime({.priority = fifo_priority_, .cpu = cpu_, .lock_memory = false}).fifo);
  schedstat_fd_ =
      ::open("/proc/thread-self/schedstat", O_RDONLY | O_CLOEXEC);  // -1: run_delay stays 0
  last_ = usage_now();
  started_ns_ = last_.at_ns;
  PeriodicClock clock(poll_period_ns_, monotonic_ns());
  while (!stop_.load(std::memory_order_relaxed)) {
    poll_once();
    (void)clock.wait_next();
    note_poll(usage_now());
  }
  poll_once();
  if (schedstat_fd_ >= 0) ::close(schedstat_fd_);
  timespec cpu{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &cpu) == 0)
    thread_cpu_ns_ = static_cast<int64_t>(cpu.tv_sec) * 1'000'000'000 + cpu.tv_nsec;
}

int HotChannelIntake::drain(
    const std::function<void(HotChannel, const uint8_t*, int, int64_t)>& on_message,
    const std::function<void(HotChannel)>& on_overflow,
    const std::function<void(HotChannel, int64_t)>& on_seq_only) {
  int n = 0;
  while (ring_.try_pop([&](const SpscByteRing::Record& r) {
    if (r.tag >= kSeqOnlyTag) {
      if (on_seq_only) on_seq_only(static_cast<HotChannel>(r.tag - kSeqOnlyTag), r.stamp);
      ++n;
      return;
    }
    if (r.tag >= kOverflowTag) {
      if (on_overflow) on_overflow(static_cast<HotChannel>(r.tag - kOverflowTag));
      return;
    }
    on_message(static_cast<HotChannel>(r.tag), r.data, static_cast<int>(r.size), r.stamp);
    ++n;
  })) {
  }
  if (n > 0) cpu_in_run_.mark(process_cpu_ns(), monotonic_ns());
  return n;
}

IntakeCounts HotChannelIntake::counts() const {
  return {.records = records_.load(),
          .ring_full = ring_full_.load(),
          .queue_overflows = queue_overflows_.load(),
          .peak_bytes = peak_bytes_.load(),
          .capacity_bytes = ring_.capacity()};
}

nlohmann::json intake_report_json(const IntakeCounts& counts, bool realtime, int64_t max_gap_ns,
                                  int stall_count, std::span<const IntakeStall> stalls) {
  nlohmann::json j = {{"records", counts.records},
                      {"ring_full", counts.ring_full},
                      {"queue_overflows", counts.queue_overflows},
                      {"peak_bytes", counts.peak_bytes},
                      {"capacity_bytes", counts.capacity_bytes},
                      {"realtime", realtime},
                      {"max_poll_gap_ms", static_cast<double>(max_gap_ns) * 1e-6},
                      {"stall_count", stall_count}};
  nlohmann::json list = nlohmann::json::array();
  for (const IntakeStall& st : stalls)
    list.push_back({{"at_s", static_cast<double>(st.at_ns) * 1e-9},
                    {"gap_ms", static_cast<double>(st.gap_ns) * 1e-6},
                    {"run_delay_ms", static_cast<double>(st.run_delay_ns) * 1e-6},
                    {"minor_faults", st.minor_faults},
                    {"major_faults", st.major_faults},
                    {"voluntary_switches", st.voluntary_switches},
                    {"involuntary_switches", st.involuntary_switches}});
  j["stalls"] = list;
  return j;
}

nlohmann::json intake_report_json(const HotChannelIntake& intake) {
  std::vector<IntakeStall> stalls;
  for (int i = 0; i < std::min(intake.stall_count(), HotChannelIntake::kMaxStalls); ++i)
    stalls.push_back(intake.stall(i));
  return intake_report_json(intake.counts(), intake.realtime(), intake.max_gap_ns(),
                            intake.stall_count(), stalls);
}

}  // namespace hddservo::transport
