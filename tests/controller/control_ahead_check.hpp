#pragma once
// Test support for the laws' control-ahead predictions (law.hpp, ControlOutput::u_ahead).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "controller/law.hpp"

namespace hddservo::controller {

// The input of sample k: measurement y, reference ref(k), and ref(k + 1 .. k + kMaxAhead) in
// `ahead` (the caller's storage, which must outlive the input).
template <class Ref>
ControlInput input_with_references_ahead(int k, double measured, Ref&& ref,
                                         Reference (&ahead)[kMaxAhead]) {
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
      for (int h = 0; h < kMaxAhead; ++h)
        worst = std::max(worst, std::abs(predictions[k][h] - controls[k + 1 + h]));
    return worst;
  }
  // The same against what the plant applies: each control clamped to +-input_limit [input unit]
  // (the amplifier's saturation, plant/emulator.cpp), and every prediction must lie within the
  // limit too.
  double worst_mismatch_with_the_applied(double input_limit) const {
    double worst = 0.0;
    for (size_t k = 0; k < controls.size(); ++k)
      for (int h = 0; h < kMaxAhead; ++h) {
        if (std::abs(predictions[k][h]) > input_limit)
          worst = std::max(worst, std::abs(predictions[k][h]));
        if (k + 1 + h < controls.size())
          worst =
              std::max(worst, std::abs(predictions[k][h] -
                                       std::clamp(controls[k + 1 + h], -input_limit, input_limit)));
      }
    return worst;
  }
};

// Runs `law` in closed loop for `samples` samples: measure() gives y_k, advance(u_k) moves the
// plant one sample on with the answer's first sub-sample input held. Every answer must be ok and
// carry kMaxAhead predictions (checked).
template <class Ref, class Measure, class Advance>
ControlAheadRecord record_control_ahead(ControlLaw& law, int samples, Ref&& ref, Measure&& measure,
                                        Advance&& advance) {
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

// A controller that missed `gap` samples after it answered sample `gap_after` (a gap no position of
// which reached it: the plant on a shared CPU ran the overdue ticks at once and published only the
// newest). The plant ran every period of the gap (plant_node.hpp): u_k, then the answer's
// predictions u_ahead[0 .. n_ahead) in order, then its last input held; the next position the law
// sees is sample gap_after + 1 + gap, with skipped = gap. The loop then runs on without gaps for
// `after` answers. Returns those answers, from the first after the gap: their controls and
// predictions, to compare the predictions with the controls the law then computed on the plant
// (ControlAheadRecord::worst_mismatch_with_the_applied). `apply(u, n_u)` runs the plant one sample.
template <class Ref, class Measure, class Apply>
ControlAheadRecord record_control_ahead_across_a_hold(ControlLaw& law, int gap_after, int64_t gap,
                                                      int after, Ref&& ref, Measure&& measure,
                                                      Apply&& apply) {
  ControlAheadRecord rec;
  ControlOutput out;
  int64_t k = 0;
  for (; k <= gap_after; ++k) {
    Reference ahead[kMaxAhead];
    EXPECT_EQ(
        law.update(input_with_references_ahead(static_cast<int>(k), measure(), ref, ahead), out),
        UpdateStatus::ok);
    apply(out.u, out.n_u);
  }
  EXPECT_EQ(out.n_ahead, kMaxAhead);
  EXPECT_GT(gap, out.n_ahead) << "the gap must outlast the plan, or nothing is held";
  const double* held = out.u;
  for (int64_t j = 0; j < gap; ++j) {
    if (j < out.n_ahead) held = out.u_ahead[j];  // the plan, then its last entry held
    apply(held, out.n_u);
  }
  k += gap;
  for (int j = 0; j < after; ++j, ++k) {
    Reference ahead[kMaxAhead];
    ControlInput in = input_with_references_ahead(static_cast<int>(k), measure(), ref, ahead);
    if (j == 0) in.skipped = gap;
    EXPECT_EQ(law.update(in, out), UpdateStatus::ok) << "k = " << k;
    EXPECT_EQ(out.n_ahead, kMaxAhead) << "k = " << k;
    std::array<double, kMaxAhead> p{};
    for (int h = 0; h < kMaxAhead; ++h) p[h] = out.u_ahead[h][0];
    rec.predictions.push_back(p);
    rec.controls.push_back(out.u[0]);
    rec.largest_u = std::max(rec.largest_u, std::abs(out.u[0]));
    apply(out.u, out.n_u);
  }
  return rec;
}

// Gaps inside the control-ahead horizon (a controller miss, plant_node.hpp), against an independent
// loop. The law is run twice in closed loop for `samples` samples; a gap of gap_length[i] samples
// follows sample gap_after[i], and through it the plant applies what the answer before it sent:
// u_ahead[j].
//  - told: the law is also told every sample of the gap, each with the measurement it expects
//    (`expected()`: its estimator's prediction, zero innovation). It then computes the very inputs
//    it had planned and steps all of its state (notches, filters, estimator) with them.
//  - gapped: the law is not told; its next input says `skipped` = the gap's length, and it must
//    catch up on its own.
// After each gap both must answer the same. The plant here may be any model: the comparison does
// not need the predictions to be right, only the law to go through the gap as it would have.
// reset_plant() restarts the plant; measure() gives y_k; apply(u, n_u) runs it one sample with the
// sub-sample inputs u[0..n_u).
struct GapComparison {
  double worst = 0.0,
         largest = 0.0;  // max |u_gapped - u_told| and max |u_told| over the compared answers [A]
  int compared = 0;      // answers compared (every one outside the gaps)
};
template <class Ref, class ResetPlant, class Measure, class Apply, class Expected>
GapComparison compare_gaps_with_the_law_told_every_sample(
    ControlLaw& law, double start, int samples, Ref&& ref, const std::vector<int>& gap_after,
    const std::vector<int>& gap_length, ResetPlant&& reset_plant, Measure&& measure, Apply&& apply,
    Expected&& expected) {
  auto loop = [&](bool told) {
    law.reset(start);
    reset_plant();
    std::vector<double> controls(static_cast<size_t>(samples), std::nan(""));
    ControlOutput out;
    for (int k = 0; k < samples; ++k) {
      Reference ahead[kMaxAhead];
      EXPECT_EQ(law.update(input_with_references_ahead(k, measure(), ref, ahead), out),
                UpdateStatus::ok)
          << k;
      controls[static_cast<size_t>(k)] = out.u[0];
      apply(out.u, out.n_u);
      const auto gap = std::find(gap_after.begin(), gap_after.end(), k);
      if (gap == gap_after.end()) continue;
      const int n = gap_length[static_cast<size_t>(gap - gap_after.begin())];
      if (told) {
        for (int j = 1; j <= n; ++j) {
          Reference ahead_j[kMaxAhead];
          EXPECT_EQ(law.update(input_with_references_ahead(k + j, expected(), ref, ahead_j), out),
                    UpdateStatus::ok);
          apply(out.u, out.n_u);
        }
        k += n;
        continue;
      }
      const ControlOutput sent = out;
      EXPECT_GE(sent.n_ahead, n) << "the gap must lie inside the horizon";
      for (int j = 0; j < n; ++j) apply(sent.u_ahead[j], sent.n_u);
      Reference ahead_next[kMaxAhead];
      ControlInput next = input_with_references_ahead(k + n + 1, measure(), ref, ahead_next);
      next.skipped = n;
      EXPECT_EQ(law.update(next, out), UpdateStatus::ok);
      controls[static_cast<size_t>(k + n + 1)] = out.u[0];
      apply(out.u, out.n_u);
      k += n + 1;
    }
    return controls;
  };
  const std::vector<double> told = loop(true), gapped = loop(false);
  GapComparison c;
  for (size_t k = 0; k < told.size(); ++k) {
    if (std::isnan(gapped[k]) || std::isnan(told[k])) continue;
    c.largest = std::max(c.largest, std::abs(told[k]));
    c.worst = std::max(c.worst, std::abs(gapped[k] - told[k]));
    ++c.compared;
  }
  return c;
}

}  // namespace hddservo::controller
