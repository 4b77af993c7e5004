// The live monitor's rules (monitor/live_status.hpp): the run ends 500 ms after its end was first
// seen or after the longest wait; the status line's numbers; the verdict's core keeps only its
// keys.
#include "monitor/live_status.hpp"

#include <gtest/gtest.h>

namespace hddservo::monitor {
namespace {

TEST(LiveRunEnd, TheRunEndsFiveHundredMillisecondsAfterItsEndWasFirstSeen) {
  LiveRunEnd end(1'000'000'000, 3600.0);
  EXPECT_FALSE(end.over(2'000'000'000, false));
  EXPECT_FALSE(end.over(2'100'000'000, true));  // first seen: over at 2.6 s
  EXPECT_FALSE(end.over(2'599'999'999, true));
  EXPECT_FALSE(end.over(2'599'999'999, false));  // the first sighting holds
  EXPECT_TRUE(end.over(2'600'000'000, false));
}

TEST(LiveRunEnd, WithoutAnEndTheRunIsOverAfterTheLongestWait) {
  LiveRunEnd end(1'000'000'000, 2.0);
  EXPECT_FALSE(end.over(3'000'000'000, false));  // exactly max_wait: not yet
  EXPECT_TRUE(end.over(3'000'000'001, false));
}

// On time the lines keep their 1 s grid (no drift from when the loop got round to them); a loop
// that comes back 3.5 s late prints one line and the next a second later, not three more at once.
TEST(StatusLine, IsDueEverySecondOnItsGridAndSkipsTheLinesALateLoopMissed) {
  constexpr int64_t s = 1'000'000'000;
  EXPECT_EQ(next_status_due(5 * s, 5 * s + 2'000'000, s), 6 * s);
  EXPECT_EQ(next_status_due(5 * s, 6 * s - 1, s), 6 * s);
  EXPECT_EQ(next_status_due(5 * s, 8 * s + s / 2, s), 9 * s + s / 2);
  EXPECT_EQ(next_status_due(5 * s, 6 * s, s), 7 * s);
}

TEST(StatusLine, SaysTheSampleTheRateSinceTheLastLineAndTheMessageCounts) {
  TraceBuilder b(1e-3, 5000);
  for (int64_t k = 0; k < 1500; ++k) b.on_position(k, 0.0);
  for (int64_t k = 0; k < 1400; ++k) b.on_control(k, 0.1, 0.0, 0, false);
  RunInfo info;
  info.output_unit = "track";
  EXPECT_EQ(status_window_samples(1e-3), 1000);
  const std::string line = status_line(b, info, 1e-3, 499, " | PES peaks none");
  // t = (1499 + 1) T = 1.5 s; 1499 - 499 = 1000 samples since the line before.
  EXPECT_EQ(line.rfind("t=1.5 s sample 1499 (+1000/s) PES 3-sigma (last 1 s following) ", 0), 0u)
      << line;
  EXPECT_NE(line.find(" track | PES peaks none | pos 1500 ctl 1400 ref 0"), std::string::npos)
      << line;
  EXPECT_EQ(line.find("write inhibit"), std::string::npos);  // no write gate in this plant
}

TEST(SummaryCore, KeepsOnlyTheVerdictsKeysThatTheSummaryHas) {
  const nlohmann::json summary = {{"passed", false},
                                  {"failures", {"x"}},
                                  {"pes", {{"three_sigma", 0.1}}},
                                  {"trace_rows", 1000},
                                  {"events", nlohmann::json::array()}};
  EXPECT_EQ(summary_core(summary).dump(),
            R"({"failures":["x"],"passed":false,"pes":{"three_sigma":0.1}})");
}

}  // namespace
}  // namespace hddservo::monitor
