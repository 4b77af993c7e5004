// The write gate of track following (common/write_gate.hpp) on its limits: |PES| exactly on the
// threshold is on track at either sign, one ulp over it is off track; write is enabled again after
// exactly reenable_samples good samples, never after one fewer.
#include "common/write_gate.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace hddservo {
namespace {

TEST(WriteGateLimits, PesOnTheThresholdIsOnTrackAndOneUlpOverIsOff) {
  constexpr double th = 0.15;
  const double inf = std::numeric_limits<double>::infinity();
  for (const double pes : {th, -th, std::nextafter(th, 0.0), -std::nextafter(th, 0.0)}) {
    WriteGate gate(th, 0);
    gate.restart();
    EXPECT_TRUE(gate.on_sample(pes)) << pes;
    EXPECT_TRUE(gate.enabled()) << pes;
    EXPECT_EQ(gate.counts().over_threshold, 0) << pes;
  }
  for (const double pes : {std::nextafter(th, inf), -std::nextafter(th, inf)}) {
    WriteGate gate(th, 0);
    gate.restart();
    EXPECT_TRUE(gate.on_sample(pes)) << "written: the decision predates this sample";
    EXPECT_FALSE(gate.enabled()) << pes;
    EXPECT_EQ(gate.counts().over_threshold, 1) << pes;
    EXPECT_EQ(gate.counts().writes_over_threshold, 1) << pes;
  }
}

TEST(WriteGateLimits, ReenablesAfterExactlyTheConfiguredGoodSamples) {
  for (const int64_t n : {1, 2, 5, 9}) {
    WriteGate gate(0.1, n);
    EXPECT_EQ(gate.reenable_samples(), n);
    EXPECT_EQ(gate.threshold(), 0.1);
    gate.restart();
    EXPECT_FALSE(gate.enabled()) << "a window starts inhibited";
    for (int64_t k = 0; k < n - 1; ++k) {
      EXPECT_FALSE(gate.on_sample(0.1)) << n << " " << k;
      EXPECT_FALSE(gate.enabled()) << n << " " << k;
    }
    EXPECT_FALSE(gate.on_sample(0.0));
    EXPECT_TRUE(gate.enabled()) << n << ": after " << n << " good samples";
    EXPECT_TRUE(gate.on_sample(0.0));
    // Off track, then one fewer good sample than needed, then an off-track one restarts the count.
    gate.on_sample(0.2);
    for (int64_t k = 0; k < n - 1; ++k) gate.on_sample(0.0);
    EXPECT_FALSE(gate.enabled()) << n;
    gate.on_sample(-0.3);
    for (int64_t k = 0; k < n - 1; ++k) gate.on_sample(0.0);
    EXPECT_FALSE(gate.enabled()) << n;
    gate.on_sample(0.0);
    EXPECT_TRUE(gate.enabled()) << n;
    EXPECT_EQ(gate.counts().samples, n + 1 + 1 + (n - 1) + 1 + n);
    EXPECT_EQ(gate.counts().inhibited, n + (n - 1) + 1 + n);
    // Two samples over the threshold: 0.2 while write was enabled (an off-track write), -0.3 while
    // it was already inhibited (no write).
    EXPECT_EQ(gate.counts().over_threshold, 2);
    EXPECT_EQ(gate.counts().writes_over_threshold, 1);
  }
  WriteGate always(0.1, 0);
  always.restart();
  EXPECT_TRUE(always.enabled()) << "no re-enable count: write from the first sample";
}

}  // namespace
}  // namespace hddservo
