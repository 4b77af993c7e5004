#include "plant/safety.hpp"

#include <algorithm>
#include <cmath>

#include "common/format.hpp"

namespace hddservo::plant {

const std::vector<std::string>& safety_keys() {
  static const std::vector<std::string> keys{
      "watchdog_timeout_s",     "inner_crash_stop",      "outer_crash_stop",
      "crash_stop_restitution", "park_position",         "retract_velocity",
      "retract_input_limit",    "write_fault_threshold", "write_reenable_samples"};
  return keys;
}

std::vector<std::string> with_safety_keys(std::vector<std::string> keys) {
  keys.insert(keys.end(), safety_keys().begin(), safety_keys().end());
  return keys;
}

SafetyConfig read_safety_config(const Config& c, const PlantInfo& info) {
  SafetyConfig s;
  const double T = info.sample_time_s;
  const double stroke = info.last_track;
  // Well under a millisecond beyond the control-ahead horizon: a drive parks long before the head
  // can drift off a track it must not write over; 10 ms covers any real controller stall that
  // should not.
  s.watchdog_timeout_s = c.number("watchdog_timeout_s", 0.5e-3, Range::closed(0.0, 10e-3));
  s.watchdog_samples =
      s.watchdog_timeout_s > 0.0
          ? std::max<int64_t>(1, static_cast<int64_t>(std::ceil(s.watchdog_timeout_s / T - 1e-9)))
          : 0;
  s.inner_crash_stop = c.number("inner_crash_stop", -0.01 * stroke, Range{});
  if (!(s.inner_crash_stop < 0.0))
    c.fail("inner_crash_stop", "expected a position below the data band's first track 0, got " +
                                   format_exact(s.inner_crash_stop));
  s.outer_crash_stop = c.number("outer_crash_stop", 1.01 * stroke, Range{});
  if (!(s.outer_crash_stop > stroke))
    c.fail("outer_crash_stop", "expected a position beyond last_track " + format_exact(stroke) +
                                   ", got " + format_exact(s.outer_crash_stop));
  s.crash_stop_restitution = c.number("crash_stop_restitution", 0.3, Range::closed(0.0, 1.0));
  s.park_position = c.number("park_position", 0.5 * (stroke + s.outer_crash_stop), Range{});
  if (!(s.park_position > stroke && s.park_position <= s.outer_crash_stop))
    c.fail("park_position", "expected the ramp past the data band, in (" + format_exact(stroke) +
                                ", " + format_exact(s.outer_crash_stop) +
                                "] (last_track, outer_crash_stop], got " +
                                format_exact(s.park_position));
  s.retract_velocity = c.number("retract_velocity", 5.0 * stroke, Range::positive());
  s.retract_input_limit = info.input_limit > 0.0
                              ? c.number("retract_input_limit", 0.25 * info.input_limit,
                                         Range{0.0, info.input_limit, true})
                              : c.number("retract_input_limit", std::nan(""), Range::positive());
  return s;
}

}  // namespace hddservo::plant
