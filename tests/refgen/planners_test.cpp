// Seek planners from non-zero starting tracks, in both directions: the minimum-jerk profile against
// its closed form (Flash & Hogan 1985, refgen/planners.hpp) and a ZOH double integrator driven by
// its feed-forward; the Shim & Morris profile is the one from track 0, translated (and mirrored
// downwards).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "plant/model.hpp"
#include "refgen/planners.hpp"

namespace hddservo::refgen {
namespace {

constexpr double kT = 3.7879e-5;  // [s]
constexpr double kAmax = 5.0e7;   // [track/s^2]
constexpr double kK = 3.7449e9;   // [track/s^2 per A]

MinJerkPlanner min_jerk() { return MinJerkPlanner(MinJerkParams{kAmax, kK, kT}); }

TEST(MinJerk, FromNonZeroTracksInBothDirectionsFollowsTheClosedForm) {
  const MinJerkPlanner p = min_jerk();
  std::vector<ReferenceSample> prof;
  // (from, to): up and down, from tracks that are not 0, a length that is not a whole number of
  // tracks.
  for (const auto& [from, to] : std::vector<std::pair<double, double>>{
           {1234.5, 1434.5}, {5000.0, 4800.0}, {70000.0, 69999.25}, {3.0, 90003.0}}) {
    p.plan(from, to, prof);
    const double D = to - from;
    // t_f = sqrt((10 / sqrt 3) |D| / a_max), rounded up to whole samples.
    const long n =
        static_cast<long>(std::ceil(std::sqrt(5.773502691896258 * std::abs(D) / kAmax) / kT));
    ASSERT_EQ(prof.size(), static_cast<size_t>(n + 1)) << from << " -> " << to;
    const double tf = n * kT;
    EXPECT_EQ(prof.front().position, from);
    EXPECT_EQ(prof.back().position, to);
    EXPECT_EQ(prof.back().velocity, 0.0);
    // Every sample on r(t) = from + D (10 s^3 - 15 s^4 + 6 s^5), s = t / t_f (rounding: 1e-12 of
    // the track number).
    double peak_accel = 0.0;
    for (long k = 0; k < n; ++k) {
      const double s = k * kT / tf;
      EXPECT_NEAR(prof[k].position, from + D * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s),
                  1e-12 * std::max(std::abs(from), std::abs(to)) + 1e-12)
          << k;
      EXPECT_NEAR(prof[k].velocity, D / tf * 30.0 * s * s * (1.0 - s) * (1.0 - s),
                  1e-9 * std::abs(D) / tf)
          << k;
      peak_accel = std::max(peak_accel, std::abs(prof[k].feedforward) * kK);
    }
    // The mean acceleration never exceeds a_max (t_f rounded up).
    EXPECT_LE(peak_accel, kAmax * (1.0 + 1e-12)) << from << " -> " << to;
    // A ZOH double integrator y'' = K u started at rest on `from` and driven by the feed-forward
    // reaches the profile's velocity at every sample (exact: y += v T + K u T^2 / 2, v += K u T).
    // Its position step is then T (v_k + v_{k+1}) / 2, the trapezoidal rule on r'. Its error
    // (Euler-Maclaurin) ends at the T^4 term for a quintic (r^(6) = 0): y_k = r(t_k) + T^2 / 12
    // (r''(t_k) - r''(0)) - T^4 / 720 (r''''(t_k) - r''''(0)), with r'' = D / t_f^2 (60 s - 180 s^2
    // + 120 s^3), r'''' = D / t_f^4 (720 s - 360), exact up to rounding.
    double y = from, v = 0.0;
    for (long k = 0; k <= n; ++k) {
      const double s = static_cast<double>(k) / n;
      const double accel = D / (tf * tf) * (60.0 * s - 180.0 * s * s + 120.0 * s * s * s);
      const double r = from + D * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
      const double snap_change = D / (tf * tf * tf * tf) * 720.0 * s;
      const double predicted = r + kT * kT * accel / 12.0 - kT * kT * kT * kT * snap_change / 720.0;
      EXPECT_NEAR(y, predicted, 1e-9 + 1e-12 * std::abs(from) + 1e-12 * std::abs(D)) << k;
      EXPECT_NEAR(v, D / tf * 30.0 * s * s * (1.0 - s) * (1.0 - s), 1e-9 * std::abs(D) / tf) << k;
      if (k == n) break;
      const double u = prof[k].feedforward;
      y += v * kT + kK * u * kT * kT / 2.0;
      v += kK * u * kT;
    }
  }
}

TEST(MinJerk, ZeroLengthSeekIsOneSampleAtTheTarget) {
  std::vector<ReferenceSample> prof(5);
  min_jerk().plan(777.0, 777.0, prof);
  ASSERT_EQ(prof.size(), 1u);
  EXPECT_EQ(prof[0].position, 777.0);
  EXPECT_EQ(prof[0].feedforward, 0.0);
}

TEST(ShimMorrisPlan, FromANonZeroTrackIsTheProfileFromZeroTranslatedAndMirroredDownwards) {
  const auto plant = plant::make_plant_model(
      Config::load_file(std::string(HDD_SOURCE_DIR) + "/config/plants/vcm_emf.yaml"));
  const auto planner = make_planner(
      Config::parse("{profile: shim, velocity_limit_track_per_s: 5.9055e6, voltage_limit_v: 11.0}",
                    "shim_test.yaml"),
      plant->design_model());
  std::vector<ReferenceSample> base, up, down;
  for (double D : {37.0, 2500.0, 40000.0}) {
    planner->plan(0.0, D, base);
    const double from = 45000.5;
    planner->plan(from, from + D, up);
    planner->plan(from, from - D, down);
    ASSERT_EQ(up.size(), base.size()) << D;
    ASSERT_EQ(down.size(), base.size()) << D;
    for (size_t k = 0; k < base.size(); ++k) {
      EXPECT_NEAR(up[k].position, from + base[k].position, 1e-9 * from) << D << " k " << k;
      EXPECT_NEAR(down[k].position, from - base[k].position, 1e-9 * from) << D << " k " << k;
      EXPECT_NEAR(up[k].velocity, base[k].velocity, 1e-9 * std::abs(base[k].velocity) + 1e-6)
          << D << " k " << k;
      EXPECT_NEAR(down[k].velocity, -base[k].velocity, 1e-9 * std::abs(base[k].velocity) + 1e-6)
          << D << " k " << k;
      EXPECT_NEAR(up[k].feedforward, base[k].feedforward,
                  1e-12 + 1e-9 * std::abs(base[k].feedforward))
          << D;
      EXPECT_NEAR(down[k].feedforward, -base[k].feedforward,
                  1e-12 + 1e-9 * std::abs(base[k].feedforward))
          << D;
    }
    EXPECT_NEAR(up.front().position, from, 1e-12 * from);
    EXPECT_NEAR(down.back().position, from - D, 0.05);
  }
}

}  // namespace
}  // namespace hddservo::refgen
