#include "transport/monitor_ingest.hpp"

#include <fcntl.h>

#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "hddservo/control_t.hpp"
#include "hddservo/pes_spectrum_t.hpp"
#include "monitor/spectrum.hpp"
#include "transport/process.hpp"
#include "transport/translators.hpp"
#include "hddservo/event_t.hpp"
#include "hddservo/loop_timing_t.hpp"
#include "hddservo/plant_truth_t.hpp"
#include "hddservo/position_t.hpp"
#include "hddservo/reference_t.hpp"

namespace hddservo::monitor {
namespace {

// True when the bytes of a loop_timing_t can hold the n_bins they declare. lcm-gen's decoder resizes the
// two bin arrays to n_bins before it checks the length, so a negative n_bins throws std::length_error out
// of the decoder and a large one allocates n_bins * 16 bytes for a message of a few hundred (found by
// tests/fuzz/monitor_ingest_fuzz.cpp). Reads the fixed prefix of lcmtypes/loop_timing_t.lcm (big-endian):
// hash 8, seq 8, sender_id 4, t_mono_ns 8, process (int32 length incl. NUL, bytes), realtime 1, nine
// int64 72, bin_ns 4, then n_bins; each bin costs 2 x 8 bytes.
bool timing_bins_fit(const void* data, int size) {
  const auto* b = static_cast<const uint8_t*>(data);
  auto int32_at = [&](int at) {
    return static_cast<int32_t>((uint32_t{b[at]} << 24) | (uint32_t{b[at + 1]} << 16) | (uint32_t{b[at + 2]} << 8) |
                                uint32_t{b[at + 3]});
  };
  constexpr int kStringAt = 8 + 8 + 4 + 8;
  if (size < kStringAt + 4) return false;
  const int32_t name_len = int32_at(kStringAt);
  if (name_len < 0 || name_len > size) return false;
  const int64_t n_bins_at = int64_t{kStringAt} + 4 + name_len + 1 + 72 + 4;
  if (n_bins_at + 4 > size) return false;
  const int32_t n_bins = int32_at(static_cast<int>(n_bins_at));
  return n_bins >= 0 && n_bins_at + 4 + int64_t{16} * n_bins <= size;
}

}  // namespace

bool ingest(TraceBuilder& b, const std::string& ch, const void* data, int size,
            const std::function<void(const EventRecord&)>& on_event) {
  auto decode = [&](auto& msg) { return msg.decode(data, 0, size) >= 0; };
  if (ch == channel::position) {
    hddservo::position_t m{};
    if (!decode(m)) return b.on_unknown(), false;
    if (!b.launch_key_ok(static_cast<uint64_t>(m.launch_key))) return true;
    MeasuredPosition y;
    transport::from_message(m, y);
    b.on_position(y.seq, y.position);
  } else if (ch == channel::truth) {
    hddservo::plant_truth_t m{};
    if (!decode(m)) return b.on_unknown(), false;
    if (!b.launch_key_ok(static_cast<uint64_t>(m.launch_key))) return true;
    // A batch whose seq + 25 would overflow (no sender makes one) is one bad value: seq + i below must not.
    if (m.seq < 0 || m.seq > std::numeric_limits<int64_t>::max() - 25) {
      b.on_truth(-1, 0.0, 0.0, 0.0, 0.0, false);
      return true;
    }
    for (int i = 0; i < std::clamp<int>(m.n, 0, 25); ++i) {
      const bool taken = b.on_truth(m.seq + i, m.true_position[i], m.velocity[i], m.applied_u[i], m.output_disturbance[i],
                                    m.control_missed[i] != 0, m.measured_position[i]);
      // The control answering the sample before this one, as the plant had it (plant_truth_t.answered).
      const int64_t answered_seq = i == 0 ? m.previous_seq : m.seq + i - 1;
      if (taken && m.answered[i] != 0 && answered_seq >= 0 && answered_seq < m.seq + i)
        b.on_control_from_truth(answered_seq, m.answer_u0[i], m.answer_reference[i], m.answer_mode[i], m.answer_saturated[i] != 0);
    }
  } else if (ch == channel::control) {
    hddservo::control_t m{};
    if (!decode(m)) return b.on_unknown(), false;
    if (!b.launch_key_ok(static_cast<uint64_t>(m.launch_key))) return true;
    ControlAnswer a;
    transport::from_message(m, a);
    b.on_control(a.seq, a.out.u[0], a.reference, static_cast<int>(a.out.mode), a.out.saturated);
  } else if (ch == channel::reference) {
    hddservo::reference_t m{};
    if (!decode(m)) return b.on_unknown(), false;
    if (!b.launch_key_ok(static_cast<uint64_t>(m.launch_key))) return true;
    ReferenceRun r;
    transport::from_message(m, r);
    b.on_reference_run(r.seq, r.last_seq, r.ref.position, r.ref.target, r.ref.feedforward, r.ref.seeking, r.ref.seek_id);
  } else if (ch == channel::timing) {
    hddservo::loop_timing_t m{};
    if (!timing_bins_fit(data, size) || !decode(m)) return b.on_unknown(), false;
    LoopTimingStats s;
    s.process = m.process;
    s.realtime = m.realtime != 0;
    s.period_ns = m.period_ns;
    s.cycles = m.cycles;
    s.overruns = m.overruns;
    s.deadline_misses = m.deadline_misses;
    s.missing_inputs = m.missing_inputs;
    s.refused_inputs = m.refused_inputs;
    s.skipped_inputs = m.skipped_inputs;
    s.allocations = m.allocations;
    s.last_seq = m.last_seq;
    s.wake = LatencyHistogram(m.bin_ns);
    s.exec = LatencyHistogram(m.bin_ns);
    s.wake.assign(m.wake_latency.data(), m.n_bins, m.wake_overflow, m.wake_max_ns, m.wake_max_seq);
    s.exec.assign(m.exec_time.data(), m.n_bins, m.exec_overflow, m.exec_max_ns, m.exec_max_seq);
    b.on_timing(s);
  } else if (ch == channel::event) {
    hddservo::event_t m{};
    if (!decode(m)) return b.on_unknown(), false;
    b.on_event();
    if (on_event) on_event({m.seq, m.ref_id, m.t_mono_ns, m.sender_id, m.process, m.kind, m.text});
  } else {
    return false;
  }
  return true;
}

LiveIngest::LiveIngest(LcmBus& bus, TraceBuilder& builder, std::function<void(const EventRecord&)> on_event,
                       const std::string& log_path, const std::string& lcm_channels)
    : bus_(bus), builder_(builder), on_event_(std::move(on_event)) {
  if (!log_path.empty()) {
    log_ = std::make_unique<lcm::LogFile>(log_path, "w");
    if (!log_->good()) throw std::runtime_error(log_path + ": cannot write the LCM log (" + std::strerror(errno) + ")");
  }
  sub_ = lcm_subscribe(bus_.raw(), lcm_channels.c_str(), &LiveIngest::dispatch, this);
  lcm_subscription_set_queue_capacity(sub_, kSubscriptionQueue);
}

LiveIngest::~LiveIngest() {
  lcm_unsubscribe(bus_.raw(), sub_);
  log_.reset();  // closes the file
}

void LiveIngest::dispatch(const lcm_recv_buf_t* rbuf, const char* ch, void* self_ptr) {
  static_cast<LiveIngest*>(self_ptr)->on_message(ch, rbuf->data, static_cast<int>(rbuf->data_size), rbuf->recv_utime);
}

void LiveIngest::on_message(const char* ch, const void* data, int size, int64_t recv_utime) {
  if (channel::is_probe(ch)) return;  // start-up probes: not the run's traffic, and no decodable type
  if (log_) {
    lcm::LogEvent e;
    e.eventnum = logged_++;
    e.timestamp = recv_utime;
    e.channel = ch;
    e.datalen = static_cast<int32_t>(size);
    e.data = const_cast<void*>(data);
    log_->writeEvent(&e);
    pace_writeback();
  }
  if (std::strncmp(ch, "HDD_", 4) == 0) ingest(builder_, ch, data, size, on_event_);
}

void LiveIngest::pace_writeback() noexcept {
  // Written back in 4 MB pieces as the log grows, not in the kernel's own bursts: left to itself, the kernel
  // wrote a 10 kHz run's dirty pages out every 30 s (dirty_expire), 100 MB at a time, and each burst stalled
  // the refgen for 5 to 67 ms (a 10-minute soak, 2026-12-15: reference gaps every 30.7 s). The piece before
  // the last is waited for and dropped from the page cache, so a long run does not fill memory either.
  constexpr off_t kPiece = off_t{4} << 20;
  FILE* f = log_->getFilePtr();
  const off_t written = ftello(f);
  if (written < synced_ + kPiece) return;
  std::fflush(f);
  const int fd = fileno(f);
  (void)sync_file_range(fd, synced_, written - synced_, SYNC_FILE_RANGE_WRITE);
  if (synced_ > 0) {
    (void)sync_file_range(fd, dropped_, synced_ - dropped_,
                          SYNC_FILE_RANGE_WAIT_BEFORE | SYNC_FILE_RANGE_WRITE | SYNC_FILE_RANGE_WAIT_AFTER);
    (void)posix_fadvise(fd, dropped_, synced_ - dropped_, POSIX_FADV_DONTNEED);
    dropped_ = synced_;
  }
  synced_ = written;
}

std::string publish_pes_spectrum(LcmBus& bus, const std::vector<double>& pes, double T, int64_t seq,
                                 const std::string& unit) {
  constexpr int kSegment = 1024;
  if (pes.size() < 2 * kSegment) return "";
  const monitor::Spectrum s = monitor::welch_spectrum(pes, T, kSegment);
  const std::vector<monitor::SpectralPeak> peaks = monitor::dominant_peaks(s, 3, 50.0);
  hddservo::pes_spectrum_t m{};
  m.seq = seq;
  m.sender_id = kMonitor;
  m.t_mono_ns = monotonic_ns();
  m.window_samples = static_cast<int32_t>(pes.size());
  m.resolution_hz = s.resolution_hz;
  m.total_3sigma = s.cumulative_3sigma.empty() ? 0.0 : s.cumulative_3sigma.back();
  m.n = static_cast<int32_t>(s.frequency_hz.size());
  m.frequency_hz = s.frequency_hz;
  m.asd = s.amplitude;
  m.cumulative_3sigma = s.cumulative_3sigma;
  m.n_peaks = static_cast<int8_t>(peaks.size());
  std::string line = " | PES peaks";
  for (const auto& p : peaks) {
    m.peak_hz.push_back(p.frequency_hz);
    m.peak_3sigma.push_back(p.band_3sigma);
    char buf[64];
    std::snprintf(buf, sizeof buf, " %.0f Hz %.3g", p.frequency_hz, p.band_3sigma);
    line += buf;
  }
  bus.publish(channel::pes_spectrum, m);
  return line + " " + unit;
}

LogReplay replay_log(const std::string& path, TraceBuilder& builder) {
  lcm::LogFile log(path, "r");
  if (!log.good()) throw std::runtime_error(path + ": cannot read the LCM log (" + std::strerror(errno) + ")");
  LogReplay r;
  while (const lcm::LogEvent* e = log.readNextEvent()) {
    ++r.events_read;
    if (e->channel.rfind("HDD_", 0) != 0) {
      ++r.other_channels;
      continue;
    }
    ingest(builder, e->channel, e->data, e->datalen, [&](const EventRecord& ev) { r.events.push_back(ev); });
  }
  return r;
}

nlohmann::json find_run_info(const std::string& path) {
  lcm::LogFile log(path, "r");
  if (!log.good()) throw std::runtime_error(path + ": cannot read the LCM log (" + std::strerror(errno) + ")");
  while (const lcm::LogEvent* e = log.readNextEvent()) {
    if (e->channel != channel::event) continue;
    hddservo::event_t m{};
    if (m.decode(e->data, 0, e->datalen) < 0) continue;
    if (m.kind == "run_info") {
      try {
        return nlohmann::json::parse(m.text);
      } catch (const nlohmann::json::exception& ex) {
        throw std::runtime_error(path + ": the run_info event does not hold valid JSON: " + ex.what());
      }
    }
  }
  throw std::runtime_error(path + ": no run_info event in the log (was it written by servo launch?)");
}

}  // namespace hddservo::monitor
