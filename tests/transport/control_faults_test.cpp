// The controller's own loop faults (transport/control_faults.hpp): the answer to every N-th sample
// k, 0 < k <= max_seq, carries u = NaN or a far-future seq; a NaN wins where both fall; the report
// counts them.
#include "transport/control_faults.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace hddservo::transport {
namespace {

TEST(ControlFaults, EveryNthAnswerInsideTheFaultedSamplesIsCorruptedAndANanWinsWhereBothFall) {
  ControlFaultInjector corrupt(parse_faults({"nan-control:every=5", "future-control:every=3"}), 20);
  ASSERT_TRUE(corrupt.active());
  std::vector<int64_t> nan, future;
  for (int64_t k = 0; k <= 25; ++k) {
    hddservo::control_t msg{};
    msg.seq = k;
    msg.u[0] = 0.25;
    corrupt.apply(k, msg);
    if (std::isnan(msg.u[0])) nan.push_back(k);
    if (msg.seq == k + kFutureSeqOffset)
      future.push_back(k);
    else
      EXPECT_EQ(msg.seq, k);
  }
  // k = 0 and k > 20 stay clean; 15 is a multiple of both: NaN.
  EXPECT_EQ(nan, (std::vector<int64_t>{5, 10, 15, 20}));
  EXPECT_EQ(future, (std::vector<int64_t>{3, 6, 9, 12, 18}));
  EXPECT_EQ(corrupt.nan_controls(), 4);
  EXPECT_EQ(corrupt.future_controls(), 5);
  EXPECT_EQ(
      corrupt.counts_json(),
      R"({"future_controls":5,"future_every":3,"future_offset":1000000000,"injector":"controller","max_seq":20,)"
      R"("nan_controls":4,"nan_every":5})");
}

TEST(ControlFaults, WithoutItsFaultsNothingIsTouched) {
  ControlFaultInjector corrupt(parse_faults({"drop:control:0.5"}), 100);
  EXPECT_FALSE(corrupt.active());
  hddservo::control_t msg{};
  msg.seq = 10;
  msg.u[0] = 1.5;
  corrupt.apply(10, msg);
  EXPECT_EQ(msg.seq, 10);
  EXPECT_EQ(msg.u[0], 1.5);
}

}  // namespace
}  // namespace hddservo::transport
