#pragma once
// The skeleton's seek profiles.
#include "refgen/planner.hpp"

namespace hddservo::refgen {

// A step: the reference jumps to the target at the seek's first sample. For laws that plan the
// motion themselves (PTOS, CNF: the reference is the target, the law handles seek, settle and
// follow).
class StepPlanner final : public SeekPlanner {
 public:
  std::string name() const override { return "step"; }
  void plan(double from, double to, std::vector<ReferenceSample>& profile) const override;
};

// Minimum-jerk motion (Flash & Hogan 1985): with D = to - from and tau = t / t_f in [0, 1],
//   r(t)  = from + D (10 tau^3 - 15 tau^4 + 6 tau^5)
//   r'(t) = D / t_f (30 tau^2 - 60 tau^3 + 30 tau^4)
//   r''(t)= D / t_f^2 (60 tau - 180 tau^2 + 120 tau^3),  peak |r''| = (10 / sqrt 3) |D| / t_f^2,
// so t_f = sqrt((10 / sqrt 3) |D| / a_max), rounded up to whole samples. The feed-forward held over
// [kT, (k+1)T) is u_ff,k = (r'((k+1)T) - r'(kT)) / (K T), the mean acceleration over the hold, so
// that a ZOH double integrator driven by it reaches the profile's velocity exactly at every sample
// instant (sampling r''(kT) instead lags by half a sample). K is the acceleration per unit input
// [output unit / s^2 per input unit]; 0 disables the feed-forward.
struct MinJerkParams {
  double max_acceleration = 0.0;  // a_max [output unit / s^2]
  double acceleration_constant =
      0.0;  // K [output unit / s^2 per input unit]; 0 disables feed-forward
  double sample_time_s = 0.0;
};

class MinJerkPlanner final : public SeekPlanner {
 public:
  explicit MinJerkPlanner(const MinJerkParams& p) : p_(p) {}
  std::string name() const override { return "min_jerk"; }
  void plan(double from, double to, std::vector<ReferenceSample>& profile) const override;

 private:
  MinJerkParams p_;
};

}  // namespace hddservo::refgen
