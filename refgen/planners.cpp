#include "refgen/planners.hpp"
#include "refgen/shim_morris.hpp"

#include <cmath>
#include <stdexcept>

namespace hddservo::refgen {

void StepPlanner::plan(double, double to, std::vector<ReferenceSample>& profile) const {
  profile.clear();
  profile.push_back(ReferenceSample{to, 0.0, 0.0, 0.0});
}

void MinJerkPlanner::plan(double from, double to, std::vector<ReferenceSample>& profile) const {
  profile.clear();
  const double D = to - from;
  const double T = p_.sample_time_s;
  if (D == 0.0) {
    profile.push_back(ReferenceSample{to, 0.0, 0.0, 0.0});
    return;
  }
  const double tf_min = std::sqrt(10.0 / std::sqrt(3.0) * std::abs(D) / p_.max_acceleration);
  const long n = static_cast<long>(std::ceil(tf_min / T));
  const double tf = static_cast<double>(std::max(n, 1L)) * T;
  profile.reserve(static_cast<size_t>(n) + 1);
  auto velocity = [&](double t) {
    const double tau = t / tf;
    return D / tf * (30.0 * tau * tau - 60.0 * tau * tau * tau + 30.0 * tau * tau * tau * tau);
  };
  for (long k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) * T;
    const double tau = t / tf;
    const double t3 = tau * tau * tau, t4 = t3 * tau, t5 = t4 * tau;
    ReferenceSample s;
    s.position = from + D * (10.0 * t3 - 15.0 * t4 + 6.0 * t5);
    s.velocity = velocity(t);
    const double mean_accel = k < n ? (velocity(t + T) - s.velocity) / T : 0.0;
    s.feedforward = p_.acceleration_constant > 0.0 ? mean_accel / p_.acceleration_constant : 0.0;
    s.current = s.feedforward;
    profile.push_back(s);
  }
  profile.back() = ReferenceSample{to, 0.0, 0.0, 0.0};
}

const EnumNames<Profile>& profile_names() {
  static const EnumNames<Profile> names{
      {Profile::step, "step"}, {Profile::min_jerk, "min_jerk"}, {Profile::shim, "shim"}};
  return names;
}

std::unique_ptr<SeekPlanner> make_planner(const Config& c, const PlantDesignModel& model) {
  const Profile profile = c.enumerated("profile", profile_names());
  if (profile == Profile::shim) return make_shim_planner(c, model);
  if (profile == Profile::step) {
    c.expect_only({"profile", "lead_samples"});
    return std::make_unique<StepPlanner>();
  }
  c.expect_only({"profile", "lead_samples", "max_acceleration", "acceleration_constant"});
  MinJerkParams p;
  p.max_acceleration = c.number("max_acceleration", Range::positive());
  p.acceleration_constant = c.number("acceleration_constant", 0.0, Range::non_negative());
  p.sample_time_s = model.info.sample_time_s;
  return std::make_unique<MinJerkPlanner>(p);
}

}  // namespace hddservo::refgen
