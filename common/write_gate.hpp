#pragma once
// The write gate of track following: a drive may write a sector only while the head is on track.
// Rule, per servo sample k with PES e_k [output unit]:
//   - the sector after sample k-1 is written iff the gate is enabled when e_k arrives (the decision
//   was
//     made on e_0 .. e_{k-1}: the gate's one-sample latency);
//   - |e_k| > threshold inhibits the gate at once; it is enabled again after `reenable_samples`
//     consecutive samples with |e| <= threshold. A following window starts inhibited (the drive
//     writes only after reenable_samples good samples on the new track).
// A sample with |e_k| > threshold while the gate was still enabled is an "over-threshold write":
// the sector it covers was written off track (the count the summary reports as
// writes_over_threshold). Pure arithmetic, real-time safe: the controller side can gate with it as
// the monitor reports with it.
#include <cmath>
#include <cstdint>

namespace hddservo {

struct WriteGateCounts {
  int64_t samples = 0;                // following samples judged
  int64_t inhibited = 0;              // ... during which write was inhibited
  int64_t over_threshold = 0;         // ... with |PES| > threshold
  int64_t writes_over_threshold = 0;  // ... with |PES| > threshold while write was still enabled
  double inhibit_ratio() const {
    return samples > 0 ? static_cast<double>(inhibited) / static_cast<double>(samples) : 0.0;
  }
};

class WriteGate {
 public:
  WriteGate(double threshold, int64_t reenable_samples)
      : threshold_(threshold), reenable_(reenable_samples) {}

  // A new following window (a new track): inhibited until reenable_samples good samples.
  void restart() noexcept {
    enabled_ = reenable_ <= 0;
    good_ = 0;
  }
  // Sample k's PES. Returns whether the sector it covers was written (the gate as it stood before
  // e_k).
  bool on_sample(double pes) noexcept {
    const bool written = enabled_;
    const bool over = !(std::abs(pes) <= threshold_);  // NaN counts as off track
    ++counts_.samples;
    if (!written) ++counts_.inhibited;
    if (over) {
      ++counts_.over_threshold;
      if (written) ++counts_.writes_over_threshold;
      enabled_ = false;
      good_ = 0;
    } else if (!enabled_ && ++good_ >= reenable_) {
      enabled_ = true;
    }
    return written;
  }
  bool enabled() const noexcept { return enabled_; }
  const WriteGateCounts& counts() const noexcept { return counts_; }
  double threshold() const noexcept { return threshold_; }
  int64_t reenable_samples() const noexcept { return reenable_; }

 private:
  double threshold_;
  int64_t reenable_;
  bool enabled_ = false;
  int64_t good_ = 0;
  WriteGateCounts counts_;
};

}  // namespace hddservo
