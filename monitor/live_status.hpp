#pragma once
// The live monitor's rules that are not its ingest (monitor/trace_builder.hpp): when its run is
// over, the one-line status it prints each second, and the verdict's core it hands to the launcher
// when summary.json cannot be written. Pure logic on given numbers and the builder: no clock, no
// LCM, no file I/O.
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "monitor/summary.hpp"
#include "monitor/trace_builder.hpp"

namespace hddservo::monitor {

// The run is over kStragglersNs after the end was first seen (the plant's "stopped" event, or of
// the bridge's stream in a shared-memory launch; or a stop request), so that messages still on
// their way are taken; or max_wait_s after the start, whatever came.
class LiveRunEnd {
 public:
  static constexpr int64_t kStragglersNs = 500'000'000;
  LiveRunEnd(int64_t start_ns, double max_wait_s)
      : start_ns_(start_ns), max_wait_ns_(static_cast<int64_t>(max_wait_s * 1e9)) {}
  // Called on every turn of the loop with the time [ns] and whether the end has been seen.
  bool over(int64_t now_ns, bool end_seen) noexcept {
    if (end_seen && stop_at_ns_ == 0) stop_at_ns_ = now_ns + kStragglersNs;
    if (stop_at_ns_ != 0 && now_ns >= stop_at_ns_) return true;
    return now_ns - start_ns_ > max_wait_ns_;
  }

 private:
  int64_t start_ns_, max_wait_ns_, stop_at_ns_ = 0;
};

// When the status line after one due at `due_ns` is due [ns]: a period on, or, when the loop came
// back later than that (a busy CPU held it, a long drain), a period after `now_ns`: lines missed
// are skipped, never printed in a burst once the loop catches up.
constexpr int64_t next_status_due(int64_t due_ns, int64_t now_ns, int64_t period_ns) noexcept {
  return due_ns + period_ns > now_ns ? due_ns + period_ns : now_ns + period_ns;
}

// The samples of the status line's window: the last second, round(1 / T).
int64_t status_window_samples(double sample_time_s);

// The status line after the last second ("t=.. s sample K (+N/s) PES 3-sigma (last 1 s following)
// .. UNIT", `peaks`, the message counts, the write gate over the window's following samples when
// the plant has one, each loop's wake-up p99 and misses). `last_status_seq`: the sample of the line
// before (-1 at first).
std::string status_line(const TraceBuilder& builder, const RunInfo& info, double sample_time_s,
                        int64_t last_status_seq, const std::string& peaks);

// The verdict's core of a summary (what the launcher needs for its verdict when summary.json could
// not be written: the monitor's "summary_unwritten" event): the keys of kSummaryCoreKeys that the
// summary has.
nlohmann::json summary_core(const nlohmann::json& summary);
inline constexpr const char* kSummaryCoreKeys[] = {
    "passed", "failures", "completed",  "samples", "samples_expected", "samples_seen",    "rt",
    "pes",    "seeks",    "write_gate", "safety",  "log_complete",     "log_write_error", "plant"};

}  // namespace hddservo::monitor
