#pragma once
// Per-seek metrics on a sampled trace.
#include <cstdint>
#include <vector>

namespace hddservo::monitor {

struct SeekMetrics {
  double settling_time_s =
      0.0;  // from the seek's first sample until |y - target| stays within the band [s]
  bool settled =
      false;  // false: the trace leaves the band after its last entry, or never enters it
  double overshoot =
      0.0;  // largest excursion past the target in the direction of motion, >= 0 [output unit]
  double peak_abs_u = 0.0;  // max |u| over the window [input unit]
};

// Settling time as the CNF paper defines it: the time from the seek command (sample `start`) until
// |y_k - target| <= band for every k up to the end of the window [start, end). `u` may be empty.
SeekMetrics seek_metrics(const std::vector<double>& y, const std::vector<double>& u, int64_t start,
                         int64_t end, double from, double target, double band,
                         double sample_time_s);

}  // namespace hddservo::monitor
