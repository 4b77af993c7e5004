// summary.json's monitor_intake (transport/hot_channel_intake.hpp, intake_report_json): the
// intake's counts and stalls as given, times converted to ms and s.
#include <gtest/gtest.h>

#include "transport/hot_channel_intake.hpp"

namespace hddservo::transport {
namespace {

TEST(IntakeReport, CountsAndStallsAreWrittenAsGivenInMillisecondsAndSeconds) {
  const IntakeCounts counts{.records = 1000,
                            .ring_full = 2,
                            .queue_overflows = 3,
                            .peak_bytes = 4096,
                            .capacity_bytes = 1 << 20};
  const IntakeStall stall{.at_ns = 2'500'000'000,
                          .gap_ns = 7'000'000,
                          .run_delay_ns = 1'500'000,
                          .minor_faults = 4,
                          .major_faults = 0,
                          .voluntary_switches = 1,
                          .involuntary_switches = 6};
  const IntakeStall stalls[] = {stall};
  EXPECT_EQ(
      intake_report_json(counts, true, 7'000'000, 9, stalls).dump(),
      R"({"capacity_bytes":1048576,"max_poll_gap_ms":7.0,"peak_bytes":4096,"queue_overflows":3,"realtime":true,)"
      R"("records":1000,"ring_full":2,"stall_count":9,"stalls":[{"at_s":2.5,"gap_ms":7.0,"involuntary_switches":6,)"
      R"("major_faults":0,"minor_faults":4,"run_delay_ms":1.5,"voluntary_switches":1}]})");
}

}  // namespace
}  // namespace hddservo::transport
