#include "monitor/seek_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hddservo::monitor {

SeekMetrics seek_metrics(const std::vector<double>& y, const std::vector<double>& u, int64_t start,
                         int64_t end, double from, double target, double band,
                         double sample_time_s) {
  if (start < 0 || end > static_cast<int64_t>(y.size()) || start >= end)
    throw std::invalid_argument("seek_metrics: window [" + std::to_string(start) + ", " +
                                std::to_string(end) + ") outside the trace of " +
                                std::to_string(y.size()) + " samples");
  SeekMetrics m;
  // Walk back from the end to the last sample outside the band; settling ends one sample later.
  int64_t last_outside = start - 1;
  for (int64_t k = end - 1; k >= start; --k)
    if (!(std::abs(y[static_cast<size_t>(k)] - target) <= band)) {
      last_outside = k;
      break;
    }
  m.settled = last_outside < end - 1;
  m.settling_time_s = static_cast<double>(last_outside + 1 - start) * sample_time_s;
  const double direction = target >= from ? 1.0 : -1.0;
  for (int64_t k = start; k < end; ++k) {
    const auto i = static_cast<size_t>(k);
    m.overshoot = std::max(m.overshoot, direction * (y[i] - target));
    if (i < u.size()) m.peak_abs_u = std::max(m.peak_abs_u, std::abs(u[i]));
  }
  return m;
}

}  // namespace hddservo::monitor
