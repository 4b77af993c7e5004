// The receivers' window of believable sample indices (common/seq_window.hpp) on each of its limits.
#include "common/seq_window.hpp"

#include <gtest/gtest.h>

namespace hddservo {
namespace {

using Fit = SeqWindow::Fit;

TEST(SeqWindow, TheFirstSeqIsAcceptedUpToFirstMaxInclusive) {
  SeqWindow w(1000, 4, 10);
  EXPECT_EQ(w.check(10, 0), Fit::ok);
  EXPECT_EQ(w.check(11, 0), Fit::future);
  EXPECT_EQ(w.check(0, 0), Fit::ok);
  EXPECT_EQ(w.check(-1, 0), Fit::old);
}

// Lockstep (no clock): after seq `last`, last + 1 .. last + slack fit, last + slack + 1 does not;
// last itself and below are old.
TEST(SeqWindow, InLockstepTheWindowIsLastPlusOneToLastPlusSlack) {
  for (const int64_t slack : {1, 4, 64}) {
    SeqWindow w(0, slack, 100);
    w.accept(7, 0);
    EXPECT_EQ(w.check(7, 0), Fit::old) << slack;
    EXPECT_EQ(w.check(6, 0), Fit::old) << slack;
    EXPECT_EQ(w.check(8, 0), Fit::ok) << slack;
    EXPECT_EQ(w.check(7 + slack, 0), Fit::ok) << slack;
    EXPECT_EQ(w.check(7 + slack + 1, 0), Fit::future) << slack;
  }
}

// With a clock (period 1000 ns): the offset is the smallest arrival - seq T seen, and a seq fits up
// to (now - offset) / T + slack. Sample 5 arrived at 5300 (offset 300), sample 6 at 6100 (offset
// 100, kept: the smaller). At now = 10100: (10100 - 100) / 1000 = 10, so up to 10 + slack fits.
TEST(SeqWindow, WithAClockTheWindowEndsAtTheElapsedSamplesPlusSlack) {
  SeqWindow w(1000, 2, 100);
  w.accept(5, 5300);
  w.accept(6, 6100);
  EXPECT_EQ(w.check(12, 10100), Fit::ok);
  EXPECT_EQ(w.check(13, 10100), Fit::future);
  // A later, slower arrival does not move the offset up: 7 at 9900 (offset 2900).
  w.accept(7, 9900);
  EXPECT_EQ(w.check(12, 10100), Fit::ok);
  EXPECT_EQ(w.check(13, 10100), Fit::future);
  EXPECT_EQ(w.check(7, 10100), Fit::old);
}

}  // namespace
}  // namespace hddservo
