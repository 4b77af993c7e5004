#include "monitor/seek_metrics.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "monitor/summary.hpp"
#include "monitor/trace_builder.hpp"

namespace hddservo::monitor {
namespace {

// y = target - D e^{-t/tau}: |y - target| <= band from t = tau ln(D / band) on, so the settling
// time is the first sample at or after that instant.
TEST(SeekMetrics, ExponentialApproachSettlesAtTheAnalyticTime) {
  const double T = 1e-4, tau = 1e-3, D = 100.0, band = 0.2;
  std::vector<double> y(400);
  for (size_t k = 0; k < y.size(); ++k) y[k] = D - D * std::exp(-static_cast<double>(k) * T / tau);
  const SeekMetrics m = seek_metrics(y, {}, 0, 400, 0.0, D, band, T);
  const double analytic = tau * std::log(D / band);  // 6.2146 ms
  EXPECT_TRUE(m.settled);
  EXPECT_NEAR(m.settling_time_s, std::ceil(analytic / T - 1e-9) * T, 1e-12);
  EXPECT_EQ(m.overshoot, 0.0);
}

// A damped oscillation that crosses back out of the band: settling is the last entry, not the
// first.
TEST(SeekMetrics, LeavingTheBandAgainMovesTheSettlingTime) {
  std::vector<double> y = {0, 50, 99.9, 100.1, 100.5, 100.1, 99.95, 100.0, 100.0};
  const SeekMetrics m = seek_metrics(y, {0, 3, -2, 1}, 0, 9, 0.0, 100.0, 0.2, 1.0);
  EXPECT_TRUE(m.settled);
  EXPECT_DOUBLE_EQ(m.settling_time_s, 5.0);  // sample 4 (100.5) is the last outside
  EXPECT_NEAR(m.overshoot, 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(m.peak_abs_u, 3.0);
}

TEST(SeekMetrics, NeverSettlingAndNegativeSeeks) {
  std::vector<double> y = {100, 80, 60, 40, 20, -5, 10};
  const SeekMetrics down = seek_metrics(y, {}, 0, 7, 100.0, 0.0, 1.0, 1.0);
  EXPECT_FALSE(down.settled);
  EXPECT_NEAR(down.overshoot, 5.0,
              1e-12);  // past the target in the direction of motion (downwards)
  EXPECT_THROW(seek_metrics(y, {}, 3, 99, 0, 0, 1, 1), std::invalid_argument);
}

// The band edge by hand (band 0.25, exact in binary): |y - target| = band is inside. Settling is
// counted from the window's start, one sample after the last one outside; a last sample outside is
// not settled.
TEST(SeekMetrics, OnTheBandEdgeIsInsideAndTimesCountFromTheWindowStart) {
  const std::vector<double> y = {0.0, 99.0, 100.25, 99.75, 100.0};
  const SeekMetrics m = seek_metrics(y, {}, 0, 5, 0.0, 100.0, 0.25, 0.5);
  EXPECT_TRUE(m.settled);
  EXPECT_DOUBLE_EQ(m.settling_time_s, 2 * 0.5);  // sample 1 is the last outside
  EXPECT_DOUBLE_EQ(m.overshoot, 0.25);
  const SeekMetrics inside = seek_metrics({100.0, 100.25}, {}, 0, 2, 100.0, 100.0, 0.25, 1.0);
  EXPECT_TRUE(inside.settled);
  EXPECT_DOUBLE_EQ(inside.settling_time_s, 0.0);
  const SeekMetrics late = seek_metrics({100.0, 100.0, 100.5}, {}, 0, 3, 0.0, 100.0, 0.25, 1.0);
  EXPECT_FALSE(late.settled);
  // A window that starts at sample 2 of a longer trace (samples before it are ignored).
  const SeekMetrics offset = seek_metrics({7.0, 7.0, 0.0, 100.0, 100.0}, {9.0, 9.0, 1.0, -2.0, 0.5},
                                          2, 5, 0.0, 100.0, 0.25, 1.0);
  EXPECT_TRUE(offset.settled);
  EXPECT_DOUBLE_EQ(offset.settling_time_s, 1.0);
  EXPECT_DOUBLE_EQ(offset.peak_abs_u, 2.0);
  // Downwards: overshoot is below the target; a rise above it is not overshoot.
  const SeekMetrics down =
      seek_metrics({500.0, 300.0, 299.0, 300.5, 300.0}, {}, 0, 5, 500.0, 300.0, 0.25, 1.0);
  EXPECT_DOUBLE_EQ(down.overshoot, 1.0);
  // Window edges: empty or beyond the trace is refused; the whole trace is allowed.
  EXPECT_THROW(seek_metrics(y, {}, 2, 2, 0.0, 100.0, 0.25, 1.0), std::invalid_argument);
  EXPECT_THROW(seek_metrics(y, {}, -1, 3, 0.0, 100.0, 0.25, 1.0), std::invalid_argument);
  EXPECT_THROW(seek_metrics(y, {}, 0, 6, 0.0, 100.0, 0.25, 1.0), std::invalid_argument);
  EXPECT_NO_THROW(seek_metrics(y, {}, 0, 5, 0.0, 100.0, 0.25, 1.0));
}

// Messages joined by sample index: the same trace whatever order they arrive in.
TEST(TraceBuilder, OrderOfArrivalDoesNotMatter) {
  TraceBuilder in_order(1e-3, 4), shuffled(1e-3, 4);
  auto feed = [](TraceBuilder& b, int64_t k) {
    b.on_position(k, 10.0 + static_cast<double>(k));
    b.on_truth(k, 10.0 + static_cast<double>(k), 0, 0.1 * static_cast<double>(k), 0, false);
    b.on_control(k, -0.5 * static_cast<double>(k), 12.0, 0, false);
    b.on_reference(k, 12.0, 12.0, 0, false, 1);
  };
  for (int64_t k : {0, 1, 2, 3}) feed(in_order, k);
  for (int64_t k : {2, 0, 3, 1}) feed(shuffled, k);
  const Trace a = in_order.finish(), b = shuffled.finish();
  EXPECT_EQ(trace_digest(a), trace_digest(b));
  EXPECT_EQ(a.measured, b.measured);
  EXPECT_EQ(a.u, b.u);
  EXPECT_EQ(shuffled.counts().out_of_order, 8);  // 0 after 2, 1 after 3, on each of four channels
  EXPECT_EQ(in_order.counts().out_of_order, 0);
  shuffled.on_position(1, 99.0);
  EXPECT_EQ(shuffled.counts().duplicates, 1);
  EXPECT_EQ(shuffled.finish().measured[1], 11.0)
      << "a duplicate never overwrites the first message";
}

TEST(Summary, TrackFollowingWindowStartsWhenTheSeekSettles) {
  Trace t;
  t.sample_time_s = 1.0;
  t.resize(10);
  const double y[] = {0, 0, 5, 9, 10.5, 10.05, 10.0, 9.98, 10.01, 10.0};
  for (size_t k = 0; k < 10; ++k) {
    t.true_position[k] = t.measured[k] = y[k];
    t.target[k] = k >= 2 ? 10.0 : 0.0;
    t.seek_id[k] = k >= 2 ? 1 : 0;
  }
  const auto seeks = seeks_from_trace(t, 0.0);
  ASSERT_EQ(seeks.size(), 1u);
  EXPECT_EQ(seeks[0].start_seq, 2);
  const auto w = track_following_windows(t, seeks, 0.1, 100);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].begin, 5);  // sample 4 (10.5) is the last outside the band
  EXPECT_EQ(w[0].end, 10);
}

}  // namespace
}  // namespace hddservo::monitor
