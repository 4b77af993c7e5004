#pragma once
// Sensor faults in the plant's measurement path (`--fault stuck-sensor@T+D`, `--fault
// glitch@T:tracks=N`, README "Fault injection"): what the plant publishes as y_k, after the model,
// with the model itself untouched (the truth stays true):
//   stuck:  y_k = y_{k0 - 1} for k0 <= k < k0 + n  (the demodulator repeats its last good burst)
//   glitch: y_k = y_k + offset for the first published k >= k_g  (one misread servo burst, offset
//   in
//           output units; the first published one, so that a late wake-up that skips k_g moves it,
//           not loses it)
// Real-time safe: apply() is arithmetic on members.
#include <cstdint>

namespace hddservo::plant {

struct SensorFaultConfig {
  int64_t stuck_from = -1;     // k0 (-1: no stuck sensor)
  int64_t stuck_samples = 0;   // n
  int64_t glitch_at = -1;      // k_g (-1: no glitch)
  double glitch_offset = 0.0;  // [output unit]
};

struct SensorFaultCounts {
  int64_t stuck = 0;          // samples published with the frozen value
  int64_t glitched = 0;       // samples published with the offset
  int64_t glitched_seq = -1;  // the one that was
  double frozen_value = 0.0;  // the value repeated [output unit]
};

class SensorFault {
 public:
  explicit SensorFault(const SensorFaultConfig& config) : config_(config) {}

  // The y_k to publish for sample k whose measurement is `measured`. Call once per published
  // sample, in increasing k.
  double apply(int64_t k, double measured) noexcept {
    double y = measured;
    if (config_.stuck_from >= 0 && k >= config_.stuck_from &&
        k < config_.stuck_from + config_.stuck_samples) {
      if (!frozen_) {  // the measurement before k0 (k0's own when k0 is the first published sample)
        frozen_ = true;
        counts_.frozen_value = have_last_ ? last_ : measured;
      }
      y = counts_.frozen_value;
      ++counts_.stuck;
    }
    if (config_.glitch_at >= 0 && k >= config_.glitch_at && counts_.glitched == 0) {
      y += config_.glitch_offset;
      ++counts_.glitched;
      counts_.glitched_seq = k;
    }
    last_ = measured;
    have_last_ = true;
    return y;
  }
  const SensorFaultCounts& counts() const { return counts_; }
  const SensorFaultConfig& config() const { return config_; }

 private:
  SensorFaultConfig config_;
  SensorFaultCounts counts_;
  double last_ = 0.0;
  bool frozen_ = false, have_last_ = false;
};

}  // namespace hddservo::plant
