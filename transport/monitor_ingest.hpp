#pragma once
// Message -> TraceBuilder translation, shared by the live monitor and `servo replay` so that a log
// replays through exactly the code that summarised the run.
#include <sys/types.h>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "monitor/trace_builder.hpp"
#include "transport/lcm_bus.hpp"
#include "transport/lcm_log_reader.hpp"

namespace hddservo::monitor {

struct EventRecord {
  int64_t seq, ref_id, t_mono_ns;
  int32_t sender_id;
  std::string process, kind, text;
};

// What the monitor takes from a run's events (live, or read back from its log): every event for
// summary.json's "events", whether the plant said "stopped", and the plant's safety report (its
// "safety" event's JSON; null when it sent none or it does not parse).
struct RunEvents {
  std::vector<EventRecord> list;
  bool plant_stopped = false;
  nlohmann::json safety = nullptr;
  void add(const EventRecord& e);
  // summary.json's "events": [{"process", "kind", "seq", "text"}, ...] in order, all but run_info.
  nlohmann::json to_json() const;
};

// Decodes one message of any project channel into the builder; events go to `on_event`.
// Returns false when the bytes are not the channel's type (counted as unknown).
bool ingest(TraceBuilder& builder, const std::string& channel_name, const void* data, int size,
            const std::function<void(const EventRecord&)>& on_event);

// The LCM channels other than the hot ones (for LiveIngest's lcm_channels).
inline constexpr const char* kNonHotChannels = "(?!HDD_(POSITION|CONTROL|REFERENCE|TRUTH)$).*";

// Subscribes to every channel on `bus`, feeding `builder` with the project's and, when `log_path`
// is not empty, writing every message to an LCM log file there (the run's run.lcmlog). The monitor
// writes the log rather than lcm-logger, whose fixed 30-message subscription queue drops messages
// whenever it is preempted for more than about 2 ms (measured on this VM: 2-10 messages lost per
// 15,000-sample run).
class LiveIngest {
 public:
  // `lcm_channels`: the LCM channels to take (a regex; LCM anchors it). A shared-memory launch's
  // monitor takes the hot channels from shared memory instead (on_message) and everything else from
  // LCM.
  LiveIngest(LcmBus& bus, TraceBuilder& builder, std::function<void(const EventRecord&)> on_event,
             const std::string& log_path = "", const std::string& lcm_channels = ".*");
  // One message from any source: logged (with this receive time [us]) and ingested.
  void on_message(const char* channel, const void* data, int size, int64_t recv_utime);
  // Flushes and closes the log: every message handled so far is on disk, and later ones are not
  // logged. Called when the run's traffic is over, before the (long) summary, so that a monitor
  // killed during it leaves a complete log. A write that fails (a full disk) ends the log there:
  // log_error() then names the file, the system's error and how much the log holds; later messages
  // are still ingested, not logged.
  void close_log();
  int64_t logged() const { return logged_; }
  const std::string& log_error() const { return log_error_; }
  ~LiveIngest();
  LiveIngest(const LiveIngest&) = delete;
  LiveIngest& operator=(const LiveIngest&) = delete;

 private:
  static void dispatch(const lcm_recv_buf_t* rbuf, const char* channel, void* self);
  void pace_writeback();
  void log_failed(const char* what, int err);
  LcmBus& bus_;
  TraceBuilder& builder_;
  std::function<void(const EventRecord&)> on_event_;
  lcm_subscription_t* sub_ = nullptr;
  std::unique_ptr<lcm::LogFile> log_;
  int64_t logged_ = 0;
  std::string log_path_, log_error_;
  // Log bytes handed to the stream, counted from each event's size (kept here because ftello on a
  // write stream is an lseek system call: once per message it was half the monitor's CPU at 26.4
  // kHz).
  off_t handed_ = 0;
  off_t synced_ = 0,
        dropped_ = 0;  // log bytes whose writeback was started / waited for and dropped
};

// The monitor's live spectrum: the Welch spectrum (1024-sample Hann segments) of the last window's
// following PES, published as pes_spectrum_t on HDD_PES_SPECTRUM (for lcm-spy and any live view);
// returns " | PES peaks f1 Hz s1, ..." (each peak's +-2-bin 3-sigma) for the status line, or ""
// when the window holds too few following samples.
std::string publish_pes_spectrum(LcmBus& bus, const std::vector<double>& pes, double T, int64_t seq,
                                 const std::string& unit);

struct LogReplay {
  int64_t events_read = 0;
  int64_t other_channels = 0;  // e.g. LCM_SELF_TEST
  // The log reader's (transport/lcm_log_reader.hpp): bytes skipped between events, at how many
  // places, and the bytes of a last event cut off by the end of the file.
  int64_t corrupt_bytes = 0, corrupt_runs = 0, truncated_bytes = 0;
  std::vector<EventRecord> events;
};
// Reads an LCM log file, resynchronising past corrupt events; throws std::runtime_error naming the
// file when it cannot be read.
LogReplay replay_log(const std::string& path, TraceBuilder& builder);
LogReplay replay_log(transport::LcmLogReader& log, TraceBuilder& builder);
// The run_info event the monitor writes at start; throws naming the file if the log has none.
nlohmann::json find_run_info(const std::string& path);

}  // namespace hddservo::monitor
