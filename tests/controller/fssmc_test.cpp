// FSSMC (eqs. (3)-(8)), the sliding-surface check of eq. (32) and the online peak identifier.
#include <gtest/gtest.h>

#include <unsupported/Eigen/Polynomials>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "common/rng.hpp"
#include "control_ahead_check.hpp"
#include "controller/fssmc.hpp"
#include "controller/peak_identifier.hpp"
#include "controller/sliding_surface_check.hpp"
#include "controller/smc.hpp"
#include "plant/model.hpp"

namespace hddservo::controller {
namespace {

const std::string kRoot = HDD_SOURCE_DIR;
constexpr double kT = 3.7879e-5;
constexpr double kPi = std::numbers::pi;

// Every h2 > 0 at which a root of eq. (29), h2 p A(p) + B(p) = 0 (A, B the products of (20)'s
// denominators and numerators), lies on the imaginary axis, sorted. With F(g) = B(jg) / (jg A(jg))
// that is h2 = -F(g) where Im F(g) = 0: sign changes of Im F on a fine log grid of g (1 Hz .. 100
// kHz), refined by bisection.
std::vector<double> imaginary_axis_crossings(const PeakSpec* peaks, int n) {
  auto F = [&](double g) {
    const std::complex<double> p(0.0, g);
    std::complex<double> num = 1.0, den = p;
    for (int i = 0; i < n; ++i) {
      const double wd = 2 * kPi * peaks[i].frequency_hz;
      num *= p * p + 2.0 * peaks[i].b * wd * p + wd * wd;
      den *= p * p + 2.0 * peaks[i].a * wd * p + wd * wd;
    }
    return num / den;
  };
  std::vector<double> h;
  double g0 = 2 * kPi * 1.0;
  for (double lg = 0.0; lg < 5.0; lg += 1e-4) {
    const double g1 = 2 * kPi * std::pow(10.0, lg + 1e-4);
    if ((F(g0).imag() > 0) != (F(g1).imag() > 0)) {
      double lo = g0, hi = g1;
      for (int it = 0; it < 100; ++it) {
        const double mid = 0.5 * (lo + hi);
        ((F(mid).imag() > 0) == (F(lo).imag() > 0) ? lo : hi) = mid;
      }
      const double h2 = -F(0.5 * (lo + hi)).real();
      if (h2 > 0) h.push_back(h2);
    }
    g0 = g1;
  }
  std::sort(h.begin(), h.end());
  return h;
}

SmcParams base_params(double h2) {
  SmcParams p;
  p.sample_time_s = kT;
  p.h2 = h2;
  p.q = 0.1 / kT;
  p.phi = 0.05;
  p.D = 1e-4;
  p.Va = 1e-3;
  return p;
}

TEST(Fssmc, WithoutPeaksItIsSmc) {
  FssmcParams fp;
  fp.smc = base_params(2e-4);
  FssmcLaw f(fp);
  SmcLaw s(fp.smc);
  EXPECT_NEAR(f.HB(), s.HB(), 1e-12 * s.HB());
  EXPECT_NEAR(f.beta(), s.beta(), 1e-12 * s.beta());
  Rng rng(3);
  Vec ew = Vec::Zero(0);
  for (int i = 0; i < 100; ++i) {
    const double e1 = 0.2 * rng.gaussian(), e2 = 500.0 * rng.gaussian();
    EXPECT_NEAR(f.control(ew, e1, e2), s.control(e1, e2),
                1e-12 * std::abs(s.control(e1, e2)) + 1e-15);
  }
}

// Control-ahead for SMC and FSSMC: on their own nominal model (exact start, no noise, no notches)
// every measurement equals the estimator's prediction, so the predictions u_ahead[h] sent with u_k
// are the controls u_{k+1+h} the law then computes (to 1e-12 A), given the references ahead. The
// reference steps by 2 tracks (inside neither law's boundary layer: the saturated reaching law is
// exercised too).
void expect_predictions_are_the_next_controls(ControlLaw& law, const SmcParams& p) {
  const NominalErrorModel m(p);
  law.reset(0.0);
  auto ref = [](int k) {
    Reference r;
    r.position = k < 10 ? 0.0 : 2.0;
    return r;
  };
  double y = 0.0, v = 0.0;
  const ControlAheadRecord rec = record_control_ahead(
      law, 400, ref, [&] { return y; },
      [&](double u) {
        y += m.T * v + m.B1 * u;
        v += m.B2 * u;
      });
  EXPECT_GT(rec.largest_u, 1e-3);
  EXPECT_LT(rec.worst_mismatch(), 1e-12 * std::max(1.0, rec.largest_u));
  EXPECT_NEAR(y, 2.0, 0.05);  // and the loop did follow the step
}

// An SMC and an FSSMC (one 1200 Hz peak) on the same parameters, for the control-ahead checks;
// `with_notches`: and fssmc.yaml's first and third output notches, run at T/2 (n_u = 2).
template <class Check>
void for_smc_and_fssmc(Check&& check, bool with_notches = false) {
  SmcParams p = base_params(2e-4);
  p.kv = 951.2;
  p.ky = 3.937e6;
  if (with_notches) {
    p.substeps = 2;
    p.notches = {NotchSpec{.frequency_hz = 4100.0, .depth_db = 18.0, .width_hz = 6000.0},
                 NotchSpec{.frequency_hz = 8200.0, .depth_db = 12.0, .width_hz = 4000.0}};
  }
  SmcLaw smc(p);
  check(smc, p);
  FssmcParams fp;
  fp.smc = p;
  fp.a = 0.1;
  fp.b = 0.6;
  fp.phase_deg = 120.0;
  fp.peaks = {PeakSpec{1200.0, 0.1, 0.6, 120.0}};
  FssmcLaw fssmc(fp);
  check(fssmc, p);
}

TEST(Fssmc, ControlAheadPredictionsAreTheNextControlsOnTheNominalModel) {
  for_smc_and_fssmc(expect_predictions_are_the_next_controls);
}

// A controller miss of 12 and of 20 samples, longer than the plan, two samples into a step from
// track 500, none of whose positions reached the controller (skipped = the gap: the plant on a
// shared CPU ran the overdue ticks at once and published the newest): the plant ran every period of
// it, the answer's eight predictions, then the last one held (control_ahead_check.hpp). SMC and
// FSSMC on the nominal model (2), amplifier limit 0.5 A: after a 10-track step (unsaturated) the
// predictions sent from the gap on are the controls each law then computes on the plant, to 1e-10 A
// (the estimator ran every period the plant ran, with what it applied: an estimate that stopped
// after the plan is 4 to 20 held periods behind the head); through a 500-track step (saturated)
// every prediction lies within the amplifier's +-0.5 A, what the plant can apply.
TEST(Fssmc, AfterAMissLongerThanThePlanThePredictionsAreTheControlsToComeWithinTheAmplifiersLimit) {
  SmcParams p = base_params(2e-4);
  p.kv = 951.2;
  p.ky = 3.937e6;
  p.input_limit = 0.5;
  FssmcParams fp;
  fp.smc = p;
  fp.a = 0.1;
  fp.b = 0.6;
  fp.phase_deg = 120.0;
  fp.peaks = {PeakSpec{1200.0, 0.1, 0.6, 120.0}};
  const NominalErrorModel m(p);
  for (const int64_t gap : {12, 20})
    for (const double step : {10.0, 500.0}) {
      SmcLaw smc(p);
      FssmcLaw fssmc(fp);
      for (ControlLaw* law : {static_cast<ControlLaw*>(&smc), static_cast<ControlLaw*>(&fssmc)}) {
        SCOPED_TRACE(law->name() + ", gap " + std::to_string(gap) + ", step " +
                     std::to_string(step));
        double y = 500.0, v = 0.0;
        law->reset(500.0);
        auto ref = [step](int k) {
          Reference r;
          r.position = k < 10 ? 500.0 : 500.0 + step;
          return r;
        };
        const ControlAheadRecord rec = record_control_ahead_across_a_hold(
            *law, 12, gap, 300, ref, [&] { return y; },
            [&](const double* u, int) {
              const double applied = std::clamp(u[0], -p.input_limit, p.input_limit);
              y += m.T * v + m.B1 * applied;
              v += m.B2 * applied;
            });
        double largest_prediction = 0.0;
        for (const auto& pr : rec.predictions)
          for (double u : pr) largest_prediction = std::max(largest_prediction, std::abs(u));
        EXPECT_LE(largest_prediction, p.input_limit);
        if (step == 10.0) {
          EXPECT_LT(rec.largest_u, p.input_limit);
          EXPECT_GT(rec.largest_u, 1e-3);
          EXPECT_LT(rec.worst_mismatch_with_the_applied(p.input_limit), 1e-10);
        } else {
          EXPECT_GT(rec.largest_u, p.input_limit) << "the 500-track step saturates";
        }
      }
    }
}

// Gaps inside the control-ahead horizon (a controller miss, plant_node.hpp): the plant applies the
// predictions through the gap, and the law told `skipped` catches up with the same inputs and, for
// FSSMC, steps its peak filter once per skipped sample with the predicted e_1. On the nominal model
// every answer after a gap then equals the answer of the loop that never skipped (to 1e-12 A):
// compared sample by sample.
void expect_gaps_with_predictions_leave_the_controls_unchanged(ControlLaw& law,
                                                               const SmcParams& p) {
  const NominalErrorModel m(p);
  auto ref = [](int k) {
    Reference r;
    r.position = k < 10 ? 0.0 : 2.0;
    return r;
  };
  auto loop = [&](const std::vector<int>& skipped_at, const std::vector<int>& lengths) {
    law.reset(0.0);
    std::vector<double> controls(400, std::nan(""));
    double y = 0.0, v = 0.0;
    ControlOutput out;
    int64_t skipped = 0;
    for (int k = 0; k < 400; ++k) {
      Reference ahead[kMaxAhead];
      ControlInput in = input_with_references_ahead(k, y, ref, ahead);
      in.skipped = skipped;  // none of the gap's positions reached the law
      EXPECT_EQ(law.update(in, out), UpdateStatus::ok);
      controls[k] = out.u[0];
      const auto gap = std::find(skipped_at.begin(), skipped_at.end(), k);
      const int n = gap == skipped_at.end() ? 0 : lengths[gap - skipped_at.begin()];
      // The period after k with u_k, then one per skipped sample with the predictions, in order.
      for (int j = 0; j <= n; ++j) {
        const double u = j == 0 ? out.u[0] : out.u_ahead[j - 1][0];
        y += m.T * v + m.B1 * u;
        v += m.B2 * u;
      }
      skipped = n;
      k += n;
    }
    return controls;
  };
  const std::vector<double> straight = loop({}, {});
  const std::vector<double> gapped = loop({40, 90, 150}, {1, 3, kMaxAhead});
  double worst = 0.0, largest = 0.0;
  int compared = 0;
  for (size_t k = 0; k < straight.size(); ++k) {
    largest = std::max(largest, std::abs(straight[k]));
    if (std::isnan(gapped[k])) continue;  // a skipped sample: no answer
    worst = std::max(worst, std::abs(gapped[k] - straight[k]));
    ++compared;
  }
  EXPECT_EQ(compared, 400 - 1 - 3 - kMaxAhead);
  EXPECT_GT(largest, 1e-3);
  EXPECT_LT(worst, 1e-12 * std::max(1.0, largest));
}

TEST(Fssmc, GapsInsideTheHorizonWithThePredictionsAppliedLeaveTheControlsUnchanged) {
  for_smc_and_fssmc(expect_gaps_with_predictions_leave_the_controls_unchanged);
}

// The output notches through a gap (control_ahead_check.hpp,
// compare_gaps_with_the_law_told_every_sample). The plant is the nominal model driven by the
// notched output, so the estimator's predictions miss and the comparison above with the loop that
// never skipped does not apply; the law told every sample of the gap with the measurement it
// expects is the reference instead. After each gap the law told `skipped` must answer as that one
// does (to 1e-12 A). With the notches left as they were through the gap, it is off by 9.5e-6 A
// (SMC) and 3.1e-5 A (FSSMC) (measured).
template <class Law>
void expect_gaps_step_the_notches_as_the_planned_inputs_would(Law& law, const SmcParams& p) {
  ASSERT_FALSE(p.notches.empty());
  const NominalErrorModel m(p);
  double y = 0.0, v = 0.0;
  const GapComparison c = compare_gaps_with_the_law_told_every_sample(
      law, 0.0, 400,
      [](int k) {
        Reference r;
        r.position = k < 10 ? 0.0 : 2.0;
        return r;
      },
      {40, 90, 150}, {1, 3, kMaxAhead}, [&] { y = v = 0.0; }, [&] { return y; },
      [&](const double* u, int) {
        y += m.T * v + m.B1 * u[0];
        v += m.B2 * u[0];
      },
      [&] { return law.estimator().position(); });
  EXPECT_EQ(c.compared, 400 - 1 - 3 - kMaxAhead);
  EXPECT_GT(c.largest, 1e-3);
  EXPECT_LT(c.worst, 1e-12 * std::max(1.0, c.largest));
}

TEST(Fssmc, GapsStepTheOutputNotchesWithThePlannedInputs) {
  for_smc_and_fssmc(
      [](auto& law, const SmcParams& p) {
        expect_gaps_step_the_notches_as_the_planned_inputs_would(law, p);
      },
      /*with_notches=*/true);
}

// A non-finite u_k (a reference velocity or a feedforward that is not finite, past the law's check
// of the measurement and the reference position) must not latch: the law answers u = 0, no
// predictions and `diverged`, and from the next sample on answers exactly as a copy of it made
// before any sample and reset at that sample's measurement (bit for bit: the same operations on the
// same state). Before, its estimator, notches and peak-filter state held the NaN and every later
// output was NaN.
template <class Law>
void expect_a_non_finite_control_restarts_the_law(Law& law, const SmcParams& p) {
  for (const char* what : {"velocity", "feedforward"}) {
    SCOPED_TRACE(what);
    Law fresh = law;  // before any sample: as configured
    const NominalErrorModel m(p);
    double y = 500.0, v = 0.0;
    law.reset(y);
    auto input = [&](int k) {
      ControlInput in;
      in.seq = k;
      in.measured = y;
      in.reference.position = k < 10 ? 500.0 : 502.0;
      return in;
    };
    auto advance = [&](const ControlOutput& out) {
      y += m.T * v + m.B1 * out.u[0];
      v += m.B2 * out.u[0];
    };
    ControlOutput out;
    for (int k = 0; k < 60; ++k) {
      ASSERT_EQ(law.update(input(k), out), UpdateStatus::ok) << k;
      advance(out);
    }
    ASSERT_GT(std::abs(v), 0.0)
        << "the head moves: the state the non-finite sample meets is not a reset one";
    ControlInput bad = input(60);
    (std::string(what) == "velocity" ? bad.reference.velocity : bad.reference.feedforward) =
        std::string(what) == "velocity" ? std::nan("") : std::numeric_limits<double>::infinity();
    ASSERT_EQ(law.update(bad, out), UpdateStatus::diverged);
    for (int i = 0; i < out.n_u; ++i) EXPECT_EQ(out.u[i], 0.0) << i;
    EXPECT_EQ(out.n_ahead, 0);
    fresh.reset(bad.measured);
    int compared = 0;
    for (int k = 61; k < 200; ++k) {
      const ControlInput in = input(k);
      ControlOutput expected;
      ASSERT_EQ(law.update(in, out), UpdateStatus::ok) << k;
      ASSERT_EQ(fresh.update(in, expected), UpdateStatus::ok) << k;
      ASSERT_EQ(out.n_u, expected.n_u);
      for (int i = 0; i < out.n_u; ++i) {
        ASSERT_TRUE(std::isfinite(out.u[i])) << k;
        EXPECT_EQ(out.u[i], expected.u[i]) << k << " " << i;
      }
      ASSERT_EQ(out.n_ahead, expected.n_ahead) << k;
      for (int h = 0; h < out.n_ahead; ++h)
        EXPECT_EQ(out.u_ahead[h][0], expected.u_ahead[h][0]) << k << " " << h;
      advance(out);
      ++compared;
    }
    EXPECT_EQ(compared, 139);
    EXPECT_NEAR(y, 502.0, 0.05) << "and the loop went on to follow the step";
  }
}

TEST(Fssmc, ANonFiniteControlRestartsTheLawAsAFreshResetOne) {
  for_smc_and_fssmc(
      [](auto& law, const SmcParams& p) { expect_a_non_finite_control_restarts_the_law(law, p); },
      /*with_notches=*/true);
}

TEST(Fssmc, Eq8MakesTheAugmentedSurfaceFollowTheReachingLaw) {
  // Augmented dynamics (5)-(7) simulated here from the filter realization and eq. (2): with d = v_a
  // = 0 and the sat in its linear region, s(k+1) = (1 - qT - (eps T + beta)/phi) s(k) exactly.
  FssmcParams fp;
  fp.smc = base_params(2e-4);
  fp.smc.phi = 10.0;
  fp.peaks = {{900.0, 0.03, 3.0}, {1170.0, 0.03, 3.0}, {2500.0, 0.03, 3.0}};
  FssmcLaw law(fp);
  const double rho = 1.0 - 0.1 - (1e-4 * kT + law.beta()) / fp.smc.phi;
  const double k = fp.smc.ky * fp.smc.kv;
  Vec ew = Vec::Zero(6);
  double e1 = 0.5, e2 = -200.0;
  double s = law.surface(ew, e1, e2);
  for (int i = 0; i < 300; ++i) {
    const double u = law.control(ew, e1, e2);
    law.advance_filter(ew, e1);
    const double n1 = e1 + kT * e2 + kT * kT * k / 2.0 * u, n2 = e2 + kT * k * u;
    e1 = n1;
    e2 = n2;
    const double s_next = law.surface(ew, e1, e2);
    // Rounding scale: s is a sum of terms much larger than s itself (C_w e_w, D_w e_1, h2 e_2).
    const auto& w = law.filter().realization();
    double scale = std::abs(w.D * e1) + std::abs(fp.smc.h2 * e2);
    for (int j = 0; j < 6; ++j) scale += std::abs(w.C(j) * ew(j));
    ASSERT_NEAR(s_next, rho * s, 1e-12 * scale * 300 + 1e-14) << i;
    s = s_next;
  }
}

TEST(SlidingSurface, SinglePeakTheoremHoldsOverAGrid) {
  // Theorem (sec. 4.1): 0 < a < b < 1 and h2 > 0 -> the surface is stable. Checked three ways: eq.
  // (32) (discrete, Aberth and Eigen's PolynomialSolver), eq. (29) (continuous), and Routh on the
  // cubic (25).
  int cases = 0;
  for (double a : {0.001, 0.01, 0.05, 0.2, 0.5, 0.9})
    for (double b : {0.002, 0.02, 0.1, 0.3, 0.6, 0.95, 0.999})
      for (double h2 : {1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1})
        for (double hz : {300.0, 1200.0, 4000.0}) {
          if (!(a < b)) continue;
          const PeakSpec pk{hz, a, b};
          PeakFilter f;
          f.design(&pk, 1, kT, false);
          const SurfaceRoots r = sliding_surface_roots(f, h2);
          const SurfaceRoots ref = sliding_surface_roots_reference(f, h2);
          const SurfaceRoots c = sliding_surface_roots_continuous(&pk, 1, h2);
          ASSERT_TRUE(r.stable) << describe_unstable_surface(f, h2, r);
          ASSERT_TRUE(ref.stable) << describe_unstable_surface(f, h2, ref);
          ASSERT_TRUE(c.stable) << "continuous, a = " << a << " b = " << b << " h2 = " << h2;
          EXPECT_NEAR(r.worst, ref.worst, 1e-9);
          // Routh on (25): h2 p^3 + (1 + 2 a w h2) p^2 + (h2 w^2 + 2 b w) p + w^2.
          const double w = 2 * kPi * hz;
          const double c2 = 1 + 2 * a * w * h2, c1 = h2 * w * w + 2 * b * w, c0 = w * w;
          EXPECT_GT(c2 * c1 - h2 * c0, 0.0);
          ++cases;
        }
  EXPECT_GT(cases, 450);
}

TEST(SlidingSurface, DiscreteRootsAreTheTustinImagesOfTheContinuousOnes) {
  const PeakSpec peaks[3] = {{900.0, 0.03, 3.0}, {1170.0, 0.03, 3.0}, {2500.0, 0.03, 3.0}};
  for (double h2 : {1e-5, 2e-4, 1e-2}) {
    PeakFilter f;
    f.design(peaks, 3, kT, false);
    const SurfaceRoots d = sliding_surface_roots(f, h2);
    const SurfaceRoots c = sliding_surface_roots_continuous(peaks, 3, h2);
    ASSERT_EQ(d.count, 7);
    ASSERT_EQ(c.count, 7);
    for (int i = 0; i < c.count; ++i) {
      const std::complex<double> z = (1.0 + c.roots[i] * kT / 2.0) / (1.0 - c.roots[i] * kT / 2.0);
      double best = 1e9;
      for (int j = 0; j < d.count; ++j) best = std::min(best, std::abs(d.roots[j] - z));
      EXPECT_LT(best, 1e-7) << "h2 = " << h2 << " root " << c.roots[i];
    }
  }
}

TEST(SlidingSurface, NominalClosedLoopPolesAreTheRootsOf32AndTheReachingPole) {
  FssmcParams fp;
  fp.smc = base_params(2e-4);
  fp.peaks = {{900.0, 0.03, 3.0}, {1170.0, 0.03, 3.0}, {2500.0, 0.03, 3.0}};
  FssmcLaw law(fp);
  const Eigen::VectorXcd poles = law.nominal_closed_loop_poles();
  const SurfaceRoots r = sliding_surface_roots(law.filter(), fp.smc.h2);
  ASSERT_EQ(poles.size(), r.count + 1);
  const double rho = 1.0 - 0.1 - (1e-4 * kT + law.beta()) / fp.smc.phi;
  std::vector<std::complex<double>> expected(r.roots.begin(), r.roots.begin() + r.count);
  expected.push_back(rho);
  for (const auto& e : expected) {
    double best = 1e9;
    for (int j = 0; j < poles.size(); ++j) best = std::min(best, std::abs(poles(j) - e));
    EXPECT_LT(best, 1e-6) << e;
  }
}

TEST(SlidingSurface, PapersThreePeakExampleOverARangeOfH2) {
  // Sec. 4.2 claims a = 0.03, b = 3, peaks 900 / 1170 / 2500 Hz is stable for every h2 > 0. We scan
  // h2 over 1e-7 .. 1 s (log grid); the discrete and continuous verdicts must agree, and we print
  // what we find.
  const PeakSpec peaks[3] = {{900.0, 0.03, 3.0}, {1170.0, 0.03, 3.0}, {2500.0, 0.03, 3.0}};
  PeakFilter f;
  f.design(peaks, 3, kT, false);
  int unstable = 0, n = 0;
  double first_bad = 0.0, last_bad = 0.0, worst = 0.0;
  for (double lg = -7.0; lg <= 0.0 + 1e-9; lg += 0.02, ++n) {
    const double h2 = std::pow(10.0, lg);
    const SurfaceRoots d = sliding_surface_roots(f, h2);
    const SurfaceRoots c = sliding_surface_roots_continuous(peaks, 3, h2);
    const SurfaceRoots ref = sliding_surface_roots_reference(f, h2);
    ASSERT_EQ(d.stable, c.stable) << "h2 = " << h2;
    ASSERT_EQ(d.stable, ref.stable) << "h2 = " << h2;
    worst = std::max(worst, d.worst);
    if (!d.stable) {
      if (unstable == 0) first_bad = h2;
      last_bad = h2;
      ++unstable;
    }
  }
  std::printf("three-peak example: %d of %d h2 values in [1e-7, 1] s unstable", unstable, n);
  if (unstable) std::printf(" (from h2 = %.3g to %.3g s)", first_bad, last_bad);
  std::printf("; worst |z| = %.9f\n", worst);
  RecordProperty("unstable_h2_count", unstable);
  // What we find (and the report quotes): the claim does NOT hold. The root loci of (29) leave the
  // left half plane for h2 between about 1.8e-5 s and 4.4e-2 s. The boundaries are checked
  // independently of the root finders below (ImaginaryAxisCrossings...); here the scan must bracket
  // them to one grid step.
  const std::vector<double> crossings = imaginary_axis_crossings(peaks, 3);
  ASSERT_EQ(crossings.size(), 2u);
  EXPECT_GT(unstable, 0);
  const double step = std::pow(10.0, 0.02);
  EXPECT_GE(first_bad, crossings[0]);
  EXPECT_LT(first_bad, crossings[0] * step);
  EXPECT_LE(last_bad, crossings[1]);
  EXPECT_GT(last_bad, crossings[1] / step);
}

TEST(SlidingSurface, ImaginaryAxisCrossingsOfThePapersExampleBoundItsUnstableRange) {
  // Independent of the root finders: the paper's own argument (sec. 4.1). A root of (29),
  // h2 p A(p) + B(p) = 0, sits on the imaginary axis at p = j g exactly when h2 = -B(jg) / (jg
  // A(jg)) is real and positive; scanning g for sign changes of the imaginary part gives every h2
  // at which a root crosses.
  const PeakSpec peaks[3] = {{900.0, 0.03, 3.0}, {1170.0, 0.03, 3.0}, {2500.0, 0.03, 3.0}};
  const std::vector<double> h = imaginary_axis_crossings(peaks, 3);
  ASSERT_EQ(h.size(), 2u);
  // The figures quoted in the README.
  EXPECT_NEAR(h[0], 1.8e-5, 0.1e-5);
  EXPECT_NEAR(h[1], 4.4e-2, 0.3e-2);
  PeakFilter f;
  f.design(peaks, 3, kT, false);
  // Just inside and just outside each crossing (1 %): the discrete check (32) and the continuous
  // one flip there.
  for (const double hc : h) {
    EXPECT_NE(sliding_surface_roots(f, hc * 0.99).stable,
              sliding_surface_roots(f, hc * 1.01).stable)
        << hc;
    EXPECT_NE(sliding_surface_roots_continuous(peaks, 3, hc * 0.99).stable,
              sliding_surface_roots_continuous(peaks, 3, hc * 1.01).stable)
        << hc;
  }
  EXPECT_TRUE(sliding_surface_roots(f, h[0] * 0.99).stable);
  EXPECT_FALSE(sliding_surface_roots(f, std::sqrt(h[0] * h[1])).stable);
  EXPECT_TRUE(sliding_surface_roots(f, h[1] * 1.01).stable);
}

TEST(SlidingSurface, AnUnstableDesignIsRefusedWithRootsAndParameters) {
  // The paper's own three-peak example (a = 0.03, b = 3, 900 / 1170 / 2500 Hz) at h2 = 2e-4 s:
  // inside the unstable range found above.
  const Config pc = Config::load_file(kRoot + "/config/plants/double_integrator.yaml");
  auto plant = plant::make_plant_model(pc);
  const LawContext ctx(plant->design_model());
  const std::string yaml =
      "law: fssmc\nh2: 2.0e-4\nphi: 1.0\npeak_filter: {a: 0.03, b: 3, peaks_hz: [900, 1170, "
      "2500]}\n";
  // First make sure the design really is unstable by the independent continuous check.
  const PeakSpec pk[3] = {{900, 0.03, 3}, {1170, 0.03, 3}, {2500, 0.03, 3}};
  ASSERT_FALSE(sliding_surface_roots_continuous(pk, 3, 2e-4).stable);
  try {
    make_law(Config::parse(yaml, "unstable_fssmc.yaml"), ctx);
    FAIL() << "accepted an unstable sliding surface";
  } catch (const ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("unstable_fssmc.yaml"), std::string::npos) << m;
    EXPECT_NE(m.find("unstable sliding surface (characteristic equation (32))"), std::string::npos)
        << m;
    EXPECT_NE(m.find("|z| = "), std::string::npos) << m;
    EXPECT_NE(m.find("h2 = 0.0002 s"), std::string::npos) << m;
    EXPECT_NE(m.find("2500 Hz (a = 0.03, b = 3)"), std::string::npos) << m;
  }
}

TEST(PeakIdentifier, FindsThreeTonesInNoise) {
  // Three sinusoids (900, 1200, 2500 Hz, different levels) plus white noise, as a PES would carry
  // them.
  PeakIdentifierParams p;
  p.peaks = 3;
  p.min_hz = 300.0;
  p.max_hz = 4000.0;
  PeakIdentifier id(p, kT);
  Rng rng(5);
  const double f[3] = {900.0, 1200.0, 2500.0}, amp[3] = {0.1, 0.06, 0.04};
  const int n = static_cast<int>(0.6 / kT);
  for (int k = 0; k < n; ++k) {
    double x = 0.01 * rng.gaussian();
    for (int j = 0; j < 3; ++j) x += amp[j] * std::sin(2 * kPi * f[j] * k * kT + j);
    id.update(x);
  }
  std::vector<double> est;
  for (int j = 0; j < 3; ++j) est.push_back(id.frequency_hz(j));
  std::sort(est.begin(), est.end());
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(est[j], f[j], 0.01 * f[j]) << j;
  EXPECT_TRUE(id.all_settled());
}

}  // namespace
}  // namespace hddservo::controller
