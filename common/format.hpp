#pragma once
// Numbers in messages people read: shortest faithful form ("100000", "0.0048", "3.7e-05").
#include <cstdio>
#include <string>

namespace hddservo {

inline std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace hddservo
