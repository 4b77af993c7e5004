#include "transport/monitor_ingest.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "hddservo/control_t.hpp"
#include "hddservo/event_t.hpp"
#include "hddservo/loop_timing_t.hpp"
#include "hddservo/pes_spectrum_t.hpp"
#include "hddservo/plant_truth_t.hpp"
#include "hddservo/position_t.hpp"
#include "hddservo/reference_t.hpp"
#include "monitor/spectrum.hpp"
#include "transport/lcm_log_reader.hpp"
#include "transport/process.hpp"
#include "transport/translators.hpp"

namespace hddservo::monitor {

void RunEvents::add(const EventRecord& e) {
  list.push_back(e);
  if (e.sender_id == kPlant && e.kind == "stopped") plant_stopped = true;
  if (e.sender_id == kPlant && e.kind == "safety")
    safety = nlohmann::json::parse(e.text, nullptr, false);
}

nlohmann::json RunEvents::to_json() const {
  nlohmann::json ev = nlohmann::json::array();
  for (const auto& e : list)
    if (e.kind != "run_info")
      ev.push_back({{"process", e.process}, {"kind", e.kind}, {"seq", e.seq}, {"text", e.text}});
  return ev;
}

namespace {

// One message into the builder. Each is decoded into a fresh message (transport::decode_checked:
// its counts and string lengths walked before LCM's decoder sees them), so its classification
// depends on it alone.
bool ingest_one(TraceBuilder& b, const std::string& ch, const void* data, int size,
                const std::function<void(const EventRecord&)>& on_event) {
  auto decode = [&](auto& msg) { return transport::decode_checked(msg, data, size); };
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
    // A batch whose seq + 25 would overflow (no sender makes one) is one bad value: seq + i below
    // must not.
    if (m.seq < 0 || m.seq > std::numeric_limits<int64_t>::max() - 25) {
      b.on_truth(-1, 0.0, 0.0, 0.0, 0.0, false);
      return true;
    }
    for (int i = 0; i < std::clamp<int>(m.n, 0, 25); ++i) {
      const bool taken =
          b.on_truth(m.seq + i, m.true_position[i], m.velocity[i], m.applied_u[i],
                     m.output_disturbance[i], m.control_missed[i] != 0, m.measured_position[i]);
      // The control answering the sample before this one, as the plant had it
      // (plant_truth_t.answered).
      const int64_t answered_seq = i == 0 ? m.previous_seq : m.seq + i - 1;
      if (taken && m.answered[i] != 0 && answered_seq >= 0 && answered_seq < m.seq + i)
        b.on_control_from_truth(answered_seq, m.answer_u0[i], m.answer_reference[i],
                                m.answer_mode[i], m.answer_saturated[i] != 0);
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
    b.on_reference_run(r.seq, r.last_seq, r.ref.position, r.ref.target, r.ref.feedforward,
                       r.ref.seeking, r.ref.seek_id);
  } else if (ch == channel::timing) {
    hddservo::loop_timing_t m{};
    if (!decode(m)) return b.on_unknown(), false;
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

}  // namespace

bool ingest(TraceBuilder& b, const std::string& ch, const void* data, int size,
            const std::function<void(const EventRecord&)>& on_event) {
  // Whatever a message holds, it is one counted bad message: an exception out of here would end the
  // monitor (and over LCM unwind through liblcm's dispatch) with no summary.
  try {
    return ingest_one(b, ch, data, size, on_event);
  } catch (const std::exception&) {
    b.on_unknown();
    return false;
  }
}

namespace {
// An LCM log event on disk (liblcm eventlog.c, lcm_eventlog_write_event): sync word (int32), event
// number (int64), timestamp (int64), channel length (int32), data length (int32), then the channel
// name and the data [bytes].
constexpr off_t kEventHeaderBytes = 4 + 8 + 8 + 4 + 4;
}  // namespace

LiveIngest::LiveIngest(LcmBus& bus, TraceBuilder& builder,
                       std::function<void(const EventRecord&)> on_event,
                       const std::string& log_path, const std::string& lcm_channels)
    : bus_(bus), builder_(builder), on_event_(std::move(on_event)), log_path_(log_path) {
  if (!log_path.empty()) {
    log_ = std::make_unique<lcm::LogFile>(log_path, "w");
    if (!log_->good())
      throw std::runtime_error(log_path + ": cannot write the LCM log (" + std::strerror(errno) +
                               ")");
  }
  sub_ = lcm_subscribe(bus_.raw(), lcm_channels.c_str(), &LiveIngest::dispatch, this);
  lcm_subscription_set_queue_capacity(sub_, kSubscriptionQueue);
}

LiveIngest::~LiveIngest() {
  lcm_unsubscribe(bus_.raw(), sub_);
  log_.reset();  // closes the file
}

void LiveIngest::dispatch(const lcm_recv_buf_t* rbuf, const char* ch, void* self_ptr) {
  static_cast<LiveIngest*>(self_ptr)->on_message(ch, rbuf->data, static_cast<int>(rbuf->data_size),
                                                 rbuf->recv_utime);
}

void LiveIngest::on_message(const char* ch, const void* data, int size, int64_t recv_utime) {
  if (channel::is_probe(ch))
    return;  // start-up probes: not the run's traffic, and no decodable type
  if (log_) {
    lcm::LogEvent e;
    e.eventnum = logged_++;
    e.timestamp = recv_utime;
    e.channel = ch;
    e.datalen = static_cast<int32_t>(size);
    e.data = const_cast<void*>(data);
    errno = 0;
    if (log_->writeEvent(&e) != 0 || std::ferror(log_->getFilePtr())) {
      --logged_;
      log_failed("write", errno);
    } else {
      handed_ += kEventHeaderBytes + static_cast<off_t>(std::strlen(ch)) + size;
      pace_writeback();
    }
  }
  if (std::strncmp(ch, "HDD_", 4) == 0) ingest(builder_, ch, data, size, on_event_);
}

void LiveIngest::log_failed(const char* what, int err) {
  // What reached the file: the stream's position less what is still in its buffer is not known to
  // the byte, so the count is of whole messages handed to it before the failure.
  log_error_ = log_path_ + ": cannot " + what + " (" + std::strerror(err != 0 ? err : EIO) +
               ") after " + std::to_string(logged_) + " messages: the log is incomplete";
  log_.reset();
}

void LiveIngest::close_log() {
  if (!log_) return;
  // Flushed and fsync'ed here, so that a full disk shows now and not as a silent loss in fclose.
  FILE* f = log_->getFilePtr();
  errno = 0;
  if (std::fflush(f) != 0 || std::ferror(f)) return log_failed("write", errno);
  if (::fsync(fileno(f)) != 0) return log_failed("fsync", errno);
  log_.reset();
}

void LiveIngest::pace_writeback() {
  // Written back in 4 MB pieces as the log grows, not in the kernel's own bursts: left to itself,
  // the kernel writes a 10 kHz run's dirty pages out every 30 s (dirty_expire), 100 MB at a time,
  // and each burst stalls the refgen for 5 to 67 ms (a 10-minute soak: reference gaps every 30.7
  // s). The piece before the last is waited for and dropped from the page cache, so a long run does
  // not fill memory either.
  constexpr off_t kPiece = off_t{4} << 20;
  const off_t written = handed_;
  if (written < synced_ + kPiece) return;
  FILE* f = log_->getFilePtr();
  if (std::fflush(f) != 0) return log_failed("write", errno);
  const int fd = fileno(f);
  (void)sync_file_range(fd, synced_, written - synced_, SYNC_FILE_RANGE_WRITE);
  if (synced_ > 0) {
    (void)sync_file_range(
        fd, dropped_, synced_ - dropped_,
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
  transport::LcmLogReader log(path);
  return replay_log(log, builder);
}

LogReplay replay_log(transport::LcmLogReader& log, TraceBuilder& builder) {
  LogReplay r;
  transport::LogEventView e;
  std::string channel_name;
  while (log.next(e)) {
    ++r.events_read;
    if (e.channel.rfind("HDD_", 0) != 0) {
      ++r.other_channels;
      continue;
    }
    channel_name.assign(e.channel);
    ingest(builder, channel_name, e.data, e.size,
           [&](const EventRecord& ev) { r.events.push_back(ev); });
  }
  r.corrupt_bytes = log.corrupt_bytes();
  r.corrupt_runs = log.corrupt_runs();
  r.truncated_bytes = log.truncated_bytes();
  return r;
}

nlohmann::json find_run_info(const std::string& path) {
  transport::LcmLogReader log(path);
  transport::LogEventView e;
  while (log.next(e)) {
    if (e.channel != channel::event) continue;
    hddservo::event_t m{};
    if (!transport::decode_checked(m, e.data, e.size)) continue;
    if (m.kind == "run_info") {
      try {
        return nlohmann::json::parse(m.text);
      } catch (const nlohmann::json::exception& ex) {
        throw std::runtime_error(path +
                                 ": the run_info event does not hold valid JSON: " + ex.what());
      }
    }
  }
  throw std::runtime_error(path +
                           ": no run_info event in the log (was it written by servo launch?)");
}

}  // namespace hddservo::monitor
