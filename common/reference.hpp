#pragma once
// The reference for one sample as the controller consumes it: what the reference generator streams
// (reference_t on the wire) plus the seek it belongs to. Shared by refgen, controller and monitor.
#include <cstdint>

namespace hddservo {

struct Reference {
  double position = 0.0;     // r_k [output unit]
  double velocity = 0.0;     // [output unit / s]
  double current = 0.0;      // [A]
  double feedforward = 0.0;  // u_ff,k [A or V]
  double target = 0.0;       // final position of the current seek [output unit]
  bool seeking = false;      // the profile is still moving
  int64_t seek_id = 0;       // 0: no seek yet
};

}  // namespace hddservo
