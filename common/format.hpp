#pragma once
// Numbers in messages people read.
#include <cstdio>
#include <cstdlib>
#include <string>

namespace hddservo {

// Measured values: six significant digits ("100000", "0.0048", "3.7e-05").
inline std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// Values checked against a limit (what a file gave, and the limit itself): the shortest form that
// reads back as the same double, so a value just past a limit never prints as the limit ("got
// 100000.001", not "got 100000"). Six digits when they suffice, up to 17.
inline std::string format_exact(double v) {
  char buf[32];
  for (int digits = 6; digits <= 17; ++digits) {
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

}  // namespace hddservo
