// The benchmark's PES metrics on synthetic signals with known answers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "common/rng.hpp"
#include "monitor/pes_metrics.hpp"

namespace hddservo::monitor {
namespace {

constexpr double kTs = 60.0 / 7200.0 / 220.0;  // 1/26400 s
constexpr int kN = 220;
constexpr int kDrop = 264;  // 10 ms at Ts = 1/26400 s, exactly
constexpr double kPi = std::numbers::pi;

// RRO of the benchmark's kind: a 120 Hz and a 360 Hz component on the sector grid [track].
double rro(int64_t k) {
  const double n = static_cast<double>(k % kN);
  return 0.15 * std::sin(2 * kPi * n / kN + 0.3) + 0.006 * std::sin(2 * kPi * 3 * n / kN + 1.1);
}

TEST(PesMetrics, PureRroGivesItsPeakToPeakAndNoNrpe) {
  const int R = 20;
  std::vector<double> pes(kDrop + R * kN);
  for (size_t k = 0; k < pes.size(); ++k) pes[k] = rro(static_cast<int64_t>(k));
  // Independent: peak-to-peak of the function over one revolution of sectors.
  double lo = 1e9, hi = -1e9;
  for (int n = 0; n < kN; ++n) lo = std::min(lo, rro(n)), hi = std::max(hi, rro(n));
  const PesMetrics m = pes_metrics(pes, kTs, kN, 0.010, 1.0);
  EXPECT_EQ(m.samples, R * kN);
  EXPECT_EQ(m.revolutions, R);
  EXPECT_NEAR(m.rpe_pp, hi - lo, 1e-12);
  EXPECT_LT(m.nrpe_3sigma, 1e-12);
  // Whole revolutions of two harmonics: mean 0, variance (a1^2 + a3^2)/2, unbiased: times n/(n-1).
  const double n = R * kN;
  EXPECT_NEAR(m.total_3sigma, 3.0 * std::sqrt((0.15 * 0.15 + 0.006 * 0.006) / 2.0 * n / (n - 1)),
              1e-12);
  EXPECT_NEAR(m.rms, std::sqrt((0.15 * 0.15 + 0.006 * 0.006) / 2.0), 1e-12);
  EXPECT_NEAR(m.rpe_pp_pct_tp, 100.0 * (hi - lo), 1e-10);
}

TEST(PesMetrics, PureWhiteNoiseGivesNrpeThreeSigma) {
  const int R = 200;
  const double sigma = 0.02;
  Rng rng(9);
  std::vector<double> pes(kDrop + R * kN);
  for (double& v : pes) v = sigma * rng.gaussian();
  const PesMetrics m = pes_metrics(pes, kTs, kN, 0.010, 1.0);
  // N (R - 1) = 43780 degrees of freedom: relative std of the sigma estimate 0.34 %; tolerance 2 %.
  EXPECT_NEAR(m.nrpe_3sigma, 3.0 * sigma, 0.02 * 3.0 * sigma);
  EXPECT_NEAR(m.total_3sigma, 3.0 * sigma, 0.02 * 3.0 * sigma);
  EXPECT_NEAR(m.nrpe_3sigma_pct_tp, 100.0 * m.nrpe_3sigma, 1e-12);
  // RPE[n] ~ N(0, sigma^2 / R): the range of 220 such values is 5.4 sigma / sqrt(R) on average
  // (spread about 0.5); anything outside [3.5, 8] sigma / sqrt(R) means a wrong average.
  const double unit = sigma / std::sqrt(static_cast<double>(R));
  EXPECT_GT(m.rpe_pp, 3.5 * unit);
  EXPECT_LT(m.rpe_pp, 8.0 * unit);
}

TEST(PesMetrics, RroPlusNoiseSeparates) {
  const int R = 400;
  const double sigma = 0.01;
  Rng rng(2);
  std::vector<double> pes(kDrop + R * kN);
  for (size_t k = 0; k < pes.size(); ++k)
    pes[k] = rro(static_cast<int64_t>(k)) + sigma * rng.gaussian();
  double lo = 1e9, hi = -1e9;
  for (int n = 0; n < kN; ++n) lo = std::min(lo, rro(n)), hi = std::max(hi, rro(n));
  const PesMetrics m = pes_metrics(pes, kTs, kN, 0.010, 1.0);
  // RPE carries noise of sigma / sqrt(R) = 5e-4 per sector: the extremes move by at most a few of
  // those.
  EXPECT_NEAR(m.rpe_pp, hi - lo, 4.0 * 2.0 * sigma / std::sqrt(static_cast<double>(R)));
  EXPECT_NEAR(m.nrpe_3sigma, 3.0 * sigma, 0.02 * 3.0 * sigma);
}

TEST(PesMetrics, DropsTheFirstTenMillisecondsAndKeepsThePartialRevolutionForTotals) {
  const int R = 5;
  std::vector<double> tail(R * kN + 100);
  Rng rng(1);
  for (double& v : tail) v = rng.gaussian();
  std::vector<double> pes(kDrop, 1e3);  // a huge transient in the dropped part
  pes.insert(pes.end(), tail.begin(), tail.end());
  const PesMetrics a = pes_metrics(pes, kTs, kN, 0.010, 1.0);
  const PesMetrics b = pes_metrics(tail, kTs, kN, 0.0, 1.0);
  EXPECT_EQ(a.total_3sigma, b.total_3sigma);
  EXPECT_EQ(a.nrpe_3sigma, b.nrpe_3sigma);
  EXPECT_EQ(a.rpe_pp, b.rpe_pp);
  EXPECT_EQ(a.samples, R * kN + 100);
  EXPECT_EQ(a.revolutions, R);
}

TEST(PesMetrics, PercentOfTrackPitchForPesInMicrometres) {
  // PES in um with a 0.254 um track: 0.0254 um of RRO peak-to-peak is 10 % of the track.
  std::vector<double> pes(4 * kN);
  for (size_t k = 0; k < pes.size(); ++k) pes[k] = (k % kN == 0) ? 0.0254 : 0.0;
  const PesMetrics m = pes_metrics(pes, kTs, kN, 0.0, 0.254);
  EXPECT_NEAR(m.rpe_pp_pct_tp, 10.0, 1e-10);
}

TEST(PesMetrics, RefusesFewerThanTwoRevolutions) {
  const std::vector<double> pes(kDrop + kN + 10, 0.0);
  try {
    pes_metrics(pes, kTs, kN, 0.010, 1.0);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "need at least 2 whole revolutions (440 samples) after the drop, got 230"),
              std::string::npos)
        << e.what();
  }
}

// Two revolutions of three sectors by hand (T = 1 s, the first sample dropped, one partial sample
// kept):
//   pes = [100 | 1 2 6 | 3 0 2 | 5]
//   RPE = [(1+3)/2, (2+0)/2, (6+2)/2] = [2, 1, 4]             RPEpp = 4 - 1 = 3
//   var = [(1+1)/1, (1+1)/1, (4+4)/1] = [2, 2, 8] (R - 1 = 1)  NRPE 3sig = 3 sqrt(12/3) = 6
//   total over the 7 kept samples: sum 19, sum of squares 79, sum (x - 19/7)^2 = 79 - 361/7 =
//   192/7, 3 sigma = 3 sqrt(192/7/6) = 3 sqrt(32/7);  rms = sqrt(79/7).
// Track pitch 2: the % values are 50 times the values.
TEST(PesMetrics, TwoRevolutionsOfThreeSectorsByHand) {
  const std::vector<double> pes = {100.0, 1.0, 2.0, 6.0, 3.0, 0.0, 2.0, 5.0};
  const PesMetrics m = pes_metrics(pes, 1.0, 3, 1.0, 2.0);
  EXPECT_EQ(m.samples, 7);
  EXPECT_EQ(m.revolutions, 2);
  EXPECT_DOUBLE_EQ(m.rpe_pp, 3.0);
  EXPECT_DOUBLE_EQ(m.nrpe_3sigma, 6.0);
  EXPECT_NEAR(m.total_3sigma, 3.0 * std::sqrt(32.0 / 7.0), 1e-13 * 3.0 * std::sqrt(32.0 / 7.0));
  EXPECT_NEAR(m.rms, std::sqrt(79.0 / 7.0), 1e-13 * std::sqrt(79.0 / 7.0));
  EXPECT_DOUBLE_EQ(m.rpe_pp_pct_tp, 150.0);
  EXPECT_DOUBLE_EQ(m.nrpe_3sigma_pct_tp, 300.0);
  EXPECT_NEAR(m.total_3sigma_pct_tp, 150.0 * std::sqrt(32.0 / 7.0),
              1e-13 * 150.0 * std::sqrt(32.0 / 7.0));
  const std::vector<double> rpe = repeatable_pes(pes, 1.0, 3, 1.0);
  EXPECT_EQ(rpe, (std::vector<double>{2.0, 1.0, 4.0}));
}

// Three revolutions of two sectors, no drop, a non-zero mean (the total removes it, the rms does
// not):
//   pes = [1 4 | 3 4 | 5 10]: RPE = [3, 6], RPEpp = 3; var = [(4+0+4)/2, (4+4+16)/2] = [4, 12],
//   NRPE 3sig = 3 sqrt(8); mean 27/6 = 4.5, sum (x - 4.5)^2 = 12.25+0.25+2.25+0.25+0.25+30.25
//   = 45.5, 3 sigma = 3 sqrt(45.5/5) = 3 sqrt(9.1); rms = sqrt((1+16+9+16+25+100)/6) = sqrt(167/6).
TEST(PesMetrics, ThreeRevolutionsOfTwoSectorsByHand) {
  const std::vector<double> pes = {1.0, 4.0, 3.0, 4.0, 5.0, 10.0};
  const PesMetrics m = pes_metrics(pes, 0.5, 2, 0.0, 1.0);
  EXPECT_EQ(m.revolutions, 3);
  EXPECT_DOUBLE_EQ(m.rpe_pp, 3.0);
  EXPECT_NEAR(m.nrpe_3sigma, 3.0 * std::sqrt(8.0), 1e-13 * 3.0 * std::sqrt(8.0));
  EXPECT_NEAR(m.total_3sigma, 3.0 * std::sqrt(9.1), 1e-13 * 3.0 * std::sqrt(9.1));
  EXPECT_NEAR(m.rms, std::sqrt(167.0 / 6.0), 1e-13 * std::sqrt(167.0 / 6.0));
}

TEST(PesMetrics, ExactlyTwoRevolutionsAreEnoughOneSampleLessIsNot) {
  const std::vector<double> two = {1.0, 2.0, 3.0, 2.0, 4.0, 1.0};
  const PesMetrics m = pes_metrics(two, 1.0, 3, 0.0, 1.0);
  EXPECT_EQ(m.revolutions, 2);
  EXPECT_DOUBLE_EQ(m.rpe_pp, 3.0 - 1.5);  // RPE = [(1+2)/2, (2+4)/2, (3+1)/2] = [1.5, 3, 2]
  const std::vector<double> short_by_one(two.begin(), two.end() - 1);
  EXPECT_THROW(pes_metrics(short_by_one, 1.0, 3, 0.0, 1.0), std::invalid_argument);
  // The drop is rounded to the sample at or after drop_s: 2.0 s at T = 1 s drops exactly 2 samples,
  // so 8 samples leave 6 (two revolutions) and 7 leave 5 (refused).
  std::vector<double> dropped = {9.0, 9.0};
  dropped.insert(dropped.end(), two.begin(), two.end());
  EXPECT_EQ(pes_metrics(dropped, 1.0, 3, 2.0, 1.0).samples, 6);
  dropped.pop_back();
  EXPECT_THROW(pes_metrics(dropped, 1.0, 3, 2.0, 1.0), std::invalid_argument);
  // Bad arguments.
  EXPECT_THROW(pes_metrics(two, 0.0, 3, 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(pes_metrics(two, 1.0, 0, 0.0, 1.0), std::invalid_argument);
  EXPECT_THROW(pes_metrics(two, 1.0, 3, -1e-9, 1.0), std::invalid_argument);
  EXPECT_THROW(pes_metrics(two, 1.0, 3, 0.0, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace hddservo::monitor
