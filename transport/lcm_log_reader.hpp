#pragma once
// Reads an LCM log file (the run's run.lcmlog) event by event, resynchronising past corrupt bytes.
// liblcm's reader (lcm::LogFile) ends the log at the first event whose header it cannot take (a
// channel length outside 1..999 or a negative data length): one corrupt event in the middle of a 10
// MB log made `servo replay` drop everything after it and report the log as cut. This reader takes
// an event only when its whole frame holds, and otherwise looks for the next one that does,
// counting what it skipped.
//
// An LCM log event (lcm/eventlog.c, big-endian): sync word 0xEDA1DA01 (int32), event number
// (int64), timestamp [us] (int64), channel length (int32), data length (int32), the channel's
// bytes, the data. An event is taken when its sync word is there, its channel length is in 1..999
// (liblcm's own bound) and printable, its data length is >= 0, it ends inside the file, and either
// the next sync word (or the end of the file, or a cut-off start of one) follows it, or no whole
// event starts inside it (the next event's sync word is what was corrupted): so a corrupt length
// cannot swallow the events after it. Bytes between taken events are corrupt_bytes; an event cut
// off by the end of the file (a sync word whose frame runs past it) is truncated_bytes, and the log
// is then cut there, as before.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace hddservo::transport {

struct LogEventView {
  int64_t eventnum = 0, timestamp_us = 0;
  std::string_view channel;
  const uint8_t* data = nullptr;  // valid while the reader lives
  int32_t size = 0;
};

class LcmLogReader {
 public:
  // Maps the file; throws std::runtime_error naming it when it cannot be read.
  explicit LcmLogReader(const std::string& path);
  // A reader over bytes in memory (not owned; they must outlive it): for tests and the fuzz target.
  LcmLogReader(const uint8_t* bytes, size_t size) noexcept : bytes_(bytes), size_(size) {}
  ~LcmLogReader();
  LcmLogReader(const LcmLogReader&) = delete;
  LcmLogReader& operator=(const LcmLogReader&) = delete;

  // The next event that holds; false at the end of the log.
  bool next(LogEventView& event) noexcept;
  int64_t corrupt_bytes() const noexcept { return corrupt_bytes_; }  // skipped between events
  int64_t corrupt_runs() const noexcept {
    return corrupt_runs_;
  }  // places where the reader resynchronised
  int64_t truncated_bytes() const noexcept {
    return truncated_bytes_;
  }  // a last event cut off by the end

  static constexpr uint32_t kSyncWord = 0xEDA1DA01;
  static constexpr size_t kHeaderBytes = 4 + 8 + 8 + 4 + 4;
  static constexpr int32_t kMaxChannelBytes = 999;

 private:
  // whole: followed by the next event; unfollowed: consistent in itself, but no sync word follows
  // it.
  enum class Frame { whole, unfollowed, past_end, bad };
  // The first position after `from` where a whole event starts (size_ when none does).
  size_t next_whole(size_t from) const noexcept;
  Frame frame_at(size_t at, LogEventView* event, size_t* end) const noexcept;
  bool sync_at(size_t at) const noexcept;
  const uint8_t* bytes_ = nullptr;
  size_t size_ = 0;
  size_t at_ = 0;
  bool mapped_ = false;
  int64_t corrupt_bytes_ = 0, corrupt_runs_ = 0, truncated_bytes_ = 0;
};

}  // namespace hddservo::transport
