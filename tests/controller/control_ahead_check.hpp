#pragma once
// Test support for the laws' control-ahead predictions (law.hpp, ControlOutput::u_ahead).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "controller/law.hpp"

namespace hddservo::controller {

// The input of sample k: measurement y, reference ref(k), and ref(k + 1 .. k + kMaxAhead) in `ahead`
// (the caller's storage, which must outlive the input).
template <class Ref>
ControlInput input_with_references_ahead(int k, double measured, Ref&& ref, Reference (&ahead)[kMaxAhead]) {
  for (int h = 0; h < kMaxAhead; ++h) ahead[h] = ref(k + 1 + h);
  ControlInput in;
  in.seq = k;
  in.measured = measured;
  in.reference = ref(k);
  in.ahead = ahead;
  in.ahead_count = kMaxAhead;
  return in;
}

// Each answer's predictions of the next kMaxAhead controls, and the controls the law then computed.
struct ControlAheadRecord {
  std::vector<std::array<double, kMaxAhead>> predictions;  // u_ahead[h][0] of answer k
  std::vector<double> controls;                            // u[0] of answer k
  double largest_u = 0.0;
  // max over k, h of |u_ahead[h] of answer k - u of answer k + 1 + h|.
  double worst_mismatch() const {
    double worst = 0.0;
    for (size_t k = 0; k + kMaxAhead < controls.size(); ++k)
      for (int h = 0; h < kMaxAhead; ++h) worst = std::max(worst, std::abs(predictions[k][h] - controls[k + 1 + h]));
    return worst;
  }
};

// Runs `law` in closed loop for `samples` samples: measure() gives y_k, advance(u_k) moves the plant one
// sample on with the answer's first sub-sample input held. Every answer must be ok and carry kMaxAhead
// predictions (checked).
template <class Ref, class Measure, class Advance>
ControlAheadRecord record_control_ahead(ControlLaw& law, int samples, Ref&& ref, Measure&& measure, Advance&& advance) {
  ControlAheadRecord rec;
  ControlOutput out;
  for (int k = 0; k < samples; ++k) {
    Reference ahead[kMaxAhead];
    const ControlInput in = input_with_references_ahead(k, measure(), ref, ahead);
    EXPECT_EQ(law.update(in, out), UpdateStatus::ok) << "k = " << k;
    EXPECT_EQ(out.n_ahead, kMaxAhead) << "k = " << k;
    std::array<double, kMaxAhead> p{};
    for (int h = 0; h < kMaxAhead; ++h) p[h] = out.u_ahead[h][0];
    rec.predictions.push_back(p);
    rec.controls.push_back(out.u[0]);
    rec.largest_u = std::max(rec.largest_u, std::abs(out.u[0]));
    advance(out.u[0]);
  }
  return rec;
}

}  // namespace hddservo::controller
