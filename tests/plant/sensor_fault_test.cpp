// The sensor faults of `--fault stuck-sensor@T+D` and `--fault glitch@T:tracks=N`
// (plant/sensor_fault.hpp): y_k = y_{k0-1} for k0 <= k < k0 + n, y_{kg} + offset at kg, every other
// sample untouched.
#include "plant/sensor_fault.hpp"

#include <gtest/gtest.h>

namespace hddservo::plant {
namespace {

TEST(SensorFault, AStuckSensorRepeatsTheMeasurementBeforeItsFirstSampleForExactlyNSamples) {
  SensorFault f({.stuck_from = 3, .stuck_samples = 4});
  for (int64_t k = 0; k < 10; ++k) {
    const double measured = 100.0 + static_cast<double>(k);
    const double y = f.apply(k, measured);
    if (k >= 3 && k < 7)
      EXPECT_EQ(y, 102.0) << k;  // y_2, bit for bit
    else
      EXPECT_EQ(y, measured) << k;
  }
  EXPECT_EQ(f.counts().stuck, 4);
  EXPECT_EQ(f.counts().frozen_value, 102.0);
  EXPECT_EQ(f.counts().glitched, 0);
}

TEST(SensorFault, AGlitchOffsetsOneSampleByTheGivenTracks) {
  SensorFault f({.glitch_at = 5, .glitch_offset = -5.0});
  for (int64_t k = 0; k < 10; ++k) {
    const double measured = 0.25 * static_cast<double>(k);
    EXPECT_EQ(f.apply(k, measured), k == 5 ? measured - 5.0 : measured) << k;
  }
  EXPECT_EQ(f.counts().glitched, 1);
  EXPECT_EQ(f.counts().glitched_seq, 5);
  EXPECT_EQ(f.counts().stuck, 0);
}

TEST(SensorFault, AGlitchWhoseSampleWasSkippedFallsOnTheNextPublishedOne) {
  SensorFault f({.glitch_at = 5, .glitch_offset = 3.0});
  for (int64_t k : {3, 4, 7, 8})
    EXPECT_EQ(f.apply(k, 1.0), k == 7 ? 4.0 : 1.0) << k;  // 5 and 6 skipped
  EXPECT_EQ(f.counts().glitched, 1);
  EXPECT_EQ(f.counts().glitched_seq, 7);
}

TEST(SensorFault, AStuckSensorFromTheFirstSampleHoldsThatSample) {
  SensorFault f({.stuck_from = 0, .stuck_samples = 2});
  EXPECT_EQ(f.apply(0, 7.0), 7.0);
  EXPECT_EQ(f.apply(1, 8.0), 7.0);
  EXPECT_EQ(f.apply(2, 9.0), 9.0);
  EXPECT_EQ(f.counts().stuck, 2);
}

}  // namespace
}  // namespace hddservo::plant
