#pragma once
// An observer's CPU while the loop ran at rate (the monitor's and the bridge's "cpu_in_run" event,
// summary.json `cpu.<process>.in_run_share`): the process's CPU time (user + system, every thread:
// CLOCK_PROCESS_CPUTIME_ID) between the first and the last time it found hot messages, over the
// wall time between the two. Why: the launcher's whole-life share (getrusage of the reaped child
// over the plant's run) also counts the observer's start-up (scenario, transport, a 64 MB ring)
// and the monitor's summary and trace writing after the plant stops, and for a short run those
// outweigh the loop's own cost.
//
// share = (cpu_last - cpu_first) / (wall_last - wall_first)   [cores; 0.5 is half a core]
//
// mark() is cheap (two clock reads, no allocation): the observers call it once per drain of their
// ring that found messages (every 10 ms).
#include <cstdint>
#include <ctime>
#include <string>

namespace hddservo {

inline int64_t process_cpu_ns() noexcept {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

class CpuWindow {
 public:
  // A moment within the run: the process's CPU time and the monotonic clock, both [ns].
  void mark(int64_t cpu_ns, int64_t wall_ns) noexcept {
    if (first_wall_ns_ < 0) first_cpu_ns_ = cpu_ns, first_wall_ns_ = wall_ns;
    last_cpu_ns_ = cpu_ns, last_wall_ns_ = wall_ns;
  }
  bool seen() const noexcept { return first_wall_ns_ >= 0; }
  double cpu_s() const noexcept {
    return seen() ? static_cast<double>(last_cpu_ns_ - first_cpu_ns_) * 1e-9 : 0.0;
  }
  double wall_s() const noexcept {
    return seen() ? static_cast<double>(last_wall_ns_ - first_wall_ns_) * 1e-9 : 0.0;
  }
  // cpu_s / wall_s [cores]; 0 for a window of no length.
  double share() const noexcept { return wall_s() > 0.0 ? cpu_s() / wall_s() : 0.0; }
  // The "cpu_in_run" event's text: {"cpu_s": ..., "wall_s": ...} (the launcher divides).
  std::string to_json_text() const {
    return "{\"cpu_s\": " + std::to_string(cpu_s()) + ", \"wall_s\": " + std::to_string(wall_s()) +
           "}";
  }

 private:
  int64_t first_cpu_ns_ = 0, first_wall_ns_ = -1, last_cpu_ns_ = 0, last_wall_ns_ = 0;
};

}  // namespace hddservo
