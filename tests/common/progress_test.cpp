// common/progress: the ETA from the mean rate, the bar on a terminal, plain lines at most every
// interval (and at the end) otherwise.
#include "common/progress.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>
#include <vector>

namespace hddservo {
namespace {

TEST(Progress, PlainLinesAtMostEveryIntervalWithTheEta) {
  double now = 100.0;
  std::vector<std::string> lines;
  Progress p(
      "IEEJ cases", 30, stderr, /*tty=*/0, [&] { return now; },
      [&](const std::string& s) { lines.push_back(s); }, 10.0);
  for (int done = 1; done <= 30; ++done) {
    now += 2.0;  // 2 s per case
    p.update(done, "case " + std::to_string(done));
  }
  // Lines at 102 s (first), then every >= 10 s: 112, 122, ... 152, 160 (the end).
  ASSERT_EQ(lines.size(), 7u);
  EXPECT_EQ(lines[0], "IEEJ cases: 1/30   3%, elapsed 0:02, ETA 0:58: case 1");  // 2 s * 29 left
  EXPECT_EQ(lines[1], "IEEJ cases: 6/30  20%, elapsed 0:12, ETA 0:48: case 6");
  EXPECT_EQ(lines.back(), "IEEJ cases: 30/30 100%, elapsed 1:00, ETA 0:00: case 30");
}

TEST(Progress, BarRedrawsInPlaceOnATerminal) {
  char* buffer = nullptr;
  size_t size = 0;
  std::FILE* out = open_memstream(&buffer, &size);
  double now = 0.0;
  std::vector<std::string> lines;
  {
    Progress p(
        "scan", 4, out, /*tty=*/1, [&] { return now; },
        [&](const std::string& s) { lines.push_back(s); });
    now = 3.0;
    p.update(1);
    now = 6.0;
    p.update(2, "half");
  }  // the destructor ends the line
  std::fclose(out);
  const std::string text(buffer, size);
  std::free(buffer);
  EXPECT_TRUE(lines.empty()) << "no plain lines on a terminal";
  // 1/4: 7 of 30 marks (floor(0.25 * 30)), ETA 3 s * 3 left; 2/4: 15 marks, ETA 6 s.
  EXPECT_EQ(
      text,
      "\rscan [#######.......................] 1/4  25%, elapsed 0:03, ETA 0:09\x1b[K"
      "\rscan [###############...............] 2/4  50%, elapsed 0:06, ETA 0:06: half\x1b[K\n");
}

TEST(Progress, ClockText) {
  EXPECT_EQ(Progress::clock_text(0.4), "0:00");
  EXPECT_EQ(Progress::clock_text(65.0), "1:05");
  EXPECT_EQ(Progress::clock_text(3723.0), "1:02:03");
}

}  // namespace
}  // namespace hddservo
