// TraceBuilder's record of what did not arrive: the runs of samples with no position
// (summary.json's skipped_runs, drawn on the report's timeline) and the reference held over a lost
// control message.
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
  EXPECT_EQ(t.reference[9], 59.0) << "no position, but the control came: its reference";
  EXPECT_EQ(t.reference[10], 59.0) << "both lost: the last one held (sample 9's control), not 0";
  EXPECT_EQ(t.target[10], 60.0);
  EXPECT_EQ(t.reference[11], 61.0);
}

// A sample whose position message was lost keeps what did arrive for it: the truth (head position,
// applied input), the control (u, and the reference it used) and the reference message. Only the
// measured position is held from the sample before; a sample with nothing but its position lost
// differs from its neighbours in every other column here, so a held value cannot pass for the real
// one.
TEST(TraceBuilder, ALostPositionKeepsTheTruthControlAndReferenceThatArrived) {
  TraceBuilder b(1e-4, 4);
  for (int64_t k = 0; k < 4; ++k) {
    const double x = static_cast<double>(k);
    if (k != 1 && k != 2) b.on_position(k, 100.0 + x);
    b.on_truth(k, 200.0 + x, 3.0 + x, 0.01 * (x + 1.0), 0.0, false);
    if (k != 2) b.on_control(k, 0.1 * (x + 1.0), 50.0 + x, 0, false);
    b.on_reference(k, 70.0 + x, 80.0, 0.0, false, 1);
  }
  EXPECT_EQ(b.skipped_runs(), nlohmann::json::parse("[[1, 2]]"));
  const Trace t = b.finish();
  ASSERT_EQ(t.size(), 4u);
  EXPECT_EQ(t.measured[1], 100.0) << "the position was lost: sample 0's held";
  EXPECT_EQ(t.true_position[1], 201.0) << "the truth came";
  EXPECT_EQ(t.applied_u[1], 0.02) << "the truth came";
  EXPECT_EQ(t.u[1], 0.2) << "the control came";
  EXPECT_EQ(t.reference[1], 51.0) << "the control came: the reference it used";
  // Sample 2: position and control lost, truth and reference message came.
  EXPECT_EQ(t.measured[2], 100.0);
  EXPECT_EQ(t.true_position[2], 202.0);
  EXPECT_EQ(t.applied_u[2], 0.01 * 3.0);
  EXPECT_EQ(t.u[2], 0.2) << "no control: sample 1's held";
  EXPECT_EQ(t.reference[2], 72.0) << "no control: the reference message's position";
  EXPECT_EQ(t.measured[3], 103.0);
}

}  // namespace
}  // namespace hddservo::monitor
