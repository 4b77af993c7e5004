// TraceBuilder's record of what did not arrive: the runs of samples with no position (summary.json's
// skipped_runs, drawn on the report's timeline) and the reference held over a lost control message.
#include "monitor/trace_builder.hpp"

#include <gtest/gtest.h>

namespace hddservo::monitor {
namespace {

TEST(TraceBuilder, SkippedRunsAndHeldReference) {
  TraceBuilder b(1e-4, 12);
  for (int64_t k = 0; k < 12; ++k) {
    if (k != 4 && k != 5 && k != 9) b.on_position(k, 100.0 + static_cast<double>(k));
    if (k != 7 && k != 10) b.on_control(k, 0.1, 50.0 + static_cast<double>(k), 0, false);
    if (k != 10) b.on_reference(k, 50.0 + static_cast<double>(k), 60.0, 0.0, false, 1);
  }
  EXPECT_EQ(b.skipped_samples(), 3);
  EXPECT_EQ(b.skipped_runs(), nlohmann::json::parse("[[4, 2], [9, 1]]"));
  const Trace t = b.finish();
  EXPECT_EQ(t.reference[7], 57.0) << "the control was lost: the reference message's position";
  EXPECT_EQ(t.u[7], 0.0) << "no control arrived for sample 7";
  EXPECT_EQ(t.reference[10], 58.0) << "both lost: the last one held (sample 9, no position, holds 8's), not 0";
  EXPECT_EQ(t.target[10], 60.0);
  EXPECT_EQ(t.reference[11], 61.0);
}

}  // namespace
}  // namespace hddservo::monitor
