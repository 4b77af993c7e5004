// The monitor's ingest core (monitor/trace_builder.hpp): messages joined by their own sample index,
// never by arrival order; duplicates and seqs past the run refused and counted, so a rogue
// far-future seq can neither grow the trace without bound nor pass for the run's progress.
#include "monitor/trace_builder.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include <limits>

namespace hddservo::monitor {
namespace {

TEST(TraceBuilder, JoinsBySampleIndexWhateverTheArrivalOrder) {
  TraceBuilder b(1e-4, 4);
  b.on_position(2, 2.5);
  b.on_position(0, 0.5);
  b.on_position(1, 1.5);
  b.on_control(1, 0.1, 1.0, 0, false);
  const Trace t = b.finish();
  ASSERT_EQ(t.size(), 3u);
  EXPECT_EQ(t.measured[0], 0.5);
  EXPECT_EQ(t.measured[1], 1.5);
  EXPECT_EQ(t.measured[2], 2.5);
  EXPECT_EQ(t.u[1], 0.1);
  EXPECT_EQ(b.counts().out_of_order, 2);
  EXPECT_EQ(b.last_position_seq(), 2);
}

TEST(TraceBuilder, RefusesSeqsPastTheRunAndDuplicates) {
  TraceBuilder b(1e-4, 100);
  b.on_position(0, 1.0);
  b.on_position(1'000'000'000'000, 9.0);  // would be a 10^12-sample trace
  b.on_position(100, 9.0);                // one past the last sample
  b.on_position(99, 2.0);                 // the last sample: fine
  b.on_position(0, 3.0);                  // a duplicate: the first one stands
  b.on_truth(100, 0, 0, 0, 0, false);
  b.on_control(5'000'000'000, 0, 0, 0, false);
  EXPECT_EQ(b.counts().out_of_run, 4);
  EXPECT_EQ(b.counts().duplicates, 1);
  EXPECT_EQ(b.last_position_seq(), 99);
  const Trace t = b.finish();
  EXPECT_EQ(t.size(), 100u);
  EXPECT_EQ(t.measured[0], 1.0);
  EXPECT_EQ(t.measured[99], 2.0);
}

TEST(TraceBuilder, AReferenceRunIsClippedToTheRunAndABackwardRunIsABadValue) {
  TraceBuilder b(1e-4, 10);
  b.on_reference_run(5, 1'000'000'000'000, 7.0, 7.0, 0.0, false, 1);  // a held target past the end
  b.on_reference_run(3, 2, 1.0, 1.0, 0.0, false, 1);                  // last_seq < seq
  b.on_position(9, 7.0);
  const Trace t = b.finish();
  EXPECT_EQ(b.counts().references, 5 + 1);  // samples 5 .. 9, and the bad run
  EXPECT_EQ(b.counts().bad_values, 1);
  EXPECT_EQ(t.target[9], 7.0);
  EXPECT_EQ(t.target[4], 0.0);
}

// The monitor_ingest fuzz target's case: a reference run from seq -2^63 into the run, walked sample
// by sample from -2^63, hangs the monitor. A run that starts before sample 0 is one bad value.
TEST(TraceBuilder, AReferenceRunStartingBeforeTheRunIsABadValueAndReturnsAtOnce) {
  TraceBuilder b(1e-4, 10);
  b.on_reference_run(std::numeric_limits<int64_t>::min(), 5, 7.0, 7.0, 0.0, false, 1);
  b.on_reference_run(-1, 3, 6.0, 6.0, 0.0, false, 1);
  b.on_position(9, 7.0);
  const Trace t = b.finish();
  EXPECT_EQ(b.counts().references, 2);
  EXPECT_EQ(b.counts().bad_values, 2);
  for (size_t k = 0; k < 10; ++k) EXPECT_EQ(t.target[k], 0.0) << k;
}

// The live PES statistic covers exactly the last `window` samples: an outlier one sample before
// them is left out. Samples 90 .. 99 alternate PES +1, -1 (mean 0, sample variance 10 / 9): 3 sigma
// = 3 sqrt(10/9); sample 89 has PES 100.
TEST(TraceBuilderWindow, TheRecentStatisticCoversExactlyTheLastWindowSamples) {
  TraceBuilder b(1e-4, 100);
  for (int64_t k = 0; k < 100; ++k) {
    const double pes = k == 89 ? 100.0 : (k >= 90 ? (k % 2 == 0 ? 1.0 : -1.0) : 0.0);
    b.on_position(k, 500.0 + pes);
    b.on_reference(k, 500.0, 500.0, 0.0, false, 0);
  }
  EXPECT_NEAR(b.recent_following_3sigma(10), 3.0 * std::sqrt(10.0 / 9.0), 1e-12);
  EXPECT_EQ(b.recent_following_pes(10).size(), 10u);
}

// A position taken from the truth batch (its message lost) counts as heard: a run whose last
// positions came only that way still ends at its last sample.
TEST(TraceBuilderWindow, PositionsFromTheTruthBatchExtendTheRunToItsLastSample) {
  TraceBuilder b(1e-4, 100);
  for (int64_t k = 0; k < 100; ++k) {
    if (k < 95) b.on_position(k, 500.0);
    b.on_truth(k, 500.0, 0.0, 0.0, 0.0, false, 500.0 + 0.01 * static_cast<double>(k));
  }
  EXPECT_EQ(b.last_position_seq(), 99);
  const Trace t = b.finish();
  ASSERT_EQ(t.size(), 100u);
  EXPECT_EQ(t.measured[99], 500.0 + 0.01 * 99.0);
}

}  // namespace
}  // namespace hddservo::monitor
