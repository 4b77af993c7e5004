// Welch spectrum: a sinusoid's bin and amplitude, white-noise level, Parseval.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/rng.hpp"
#include "monitor/pes_plots.hpp"
#include "monitor/spectrum.hpp"

namespace hddservo::monitor {
namespace {

constexpr double kTs = 60.0 / 7200.0 / 220.0;  // 1/26400 s
constexpr double kPi = std::numbers::pi;

double std_of(const std::vector<double>& x) {
  double m = 0.0;
  for (double v : x) m += v;
  m /= x.size();
  double s = 0.0;
  for (double v : x) s += (v - m) * (v - m);
  return std::sqrt(s / (x.size() - 1));
}

TEST(Welch, SinusoidOnABinHasTheAnalyticAmplitudeAndAllItsPower) {
  const int L = 4096, k0 = 186;  // f0 = 186 * 26400 / 4096 = 1198.8 Hz
  const double fs = 1.0 / kTs, f0 = k0 * fs / L, a = 0.1;
  std::vector<double> x(16 * L);
  for (size_t k = 0; k < x.size(); ++k) x[k] = a * std::sin(2.0 * kPi * f0 * k * kTs + 0.7);
  const Spectrum s = welch_spectrum(x, kTs, L);
  ASSERT_EQ(s.frequency_hz.size(), static_cast<size_t>(L / 2 + 1));
  EXPECT_EQ(s.segments, 31);
  EXPECT_NEAR(s.frequency_hz[k0], f0, 1e-9);
  size_t peak = 0;
  for (size_t k = 0; k < s.amplitude.size(); ++k)
    if (s.amplitude[k] > s.amplitude[peak]) peak = k;
  EXPECT_EQ(peak, static_cast<size_t>(k0));
  // Hann, on a bin: PSD = (a^2/2)/ENBW with ENBW = 1.5 fs / L; the neighbours carry a quarter of
  // it.
  EXPECT_NEAR(s.amplitude[k0], a * std::sqrt(L / (3.0 * fs)), 1e-9 * a * std::sqrt(L / (3.0 * fs)));
  EXPECT_NEAR(s.amplitude[k0 + 1] / s.amplitude[k0], 0.5, 1e-9);
  EXPECT_LT(s.amplitude[k0 + 3] / s.amplitude[k0], 1e-9);
  // Parseval, exactly for a sinusoid on a bin: 3 sigma = 3 a / sqrt(2).
  EXPECT_NEAR(s.cumulative_3sigma.back(), 3.0 * a / std::sqrt(2.0), 1e-10);
  EXPECT_NEAR(band_3sigma(s, f0 - 2 * s.resolution_hz, f0 + 2 * s.resolution_hz),
              3.0 * a / std::sqrt(2.0), 1e-10);
  EXPECT_NEAR(band_amplitude(s, 1000.0, 1400.0), s.amplitude[k0], 0.0);
  EXPECT_LT(band_amplitude(s, 2000.0, 3000.0), 1e-9 * s.amplitude[k0]);
}

TEST(Welch, WhiteNoiseLevelAndParseval) {
  const double sigma = 0.015;
  Rng rng(5);
  std::vector<double> x(1 << 20);
  for (double& v : x) v = sigma * rng.gaussian();
  const int L = 2048;
  const Spectrum s = welch_spectrum(x, kTs, L);
  // One-sided white PSD 2 sigma^2 T; its mean over 1023 bins of ~1000 segments: tolerance 1 %.
  double mean_p = 0.0;
  for (int k = 1; k < L / 2; ++k) mean_p += s.amplitude[k] * s.amplitude[k];
  mean_p /= (L / 2 - 1);
  EXPECT_NEAR(mean_p, 2.0 * sigma * sigma * kTs, 0.01 * 2.0 * sigma * sigma * kTs);
  // Parseval: cumulative 3-sigma at Nyquist = 3 std(x). Both estimates have relative std below
  // 0.1 % here (2^20 samples); tolerance 0.5 %.
  EXPECT_NEAR(s.cumulative_3sigma.back(), 3.0 * std_of(x), 0.005 * 3.0 * std_of(x));
  // Cumulative 3-sigma is non-decreasing and starts near zero.
  for (size_t k = 1; k < s.cumulative_3sigma.size(); ++k)
    ASSERT_GE(s.cumulative_3sigma[k], s.cumulative_3sigma[k - 1]);
  EXPECT_LT(s.cumulative_3sigma.front(), 0.05 * s.cumulative_3sigma.back());
}

TEST(Welch, ParsevalForNarrowBandNoiseOffTheBins) {
  // AR(2) resonance at 1234.5 Hz (not on a bin), pole radius 0.995, plus a DC offset the segments
  // remove.
  const double w = 2.0 * kPi * 1234.5 * kTs, r = 0.995;
  Rng rng(8);
  std::vector<double> x(1 << 20);
  double y1 = 0.0, y2 = 0.0;
  for (double& v : x) {
    const double y = 2.0 * r * std::cos(w) * y1 - r * r * y2 + 0.01 * rng.gaussian();
    y2 = y1;
    y1 = y;
    v = y + 0.5;
  }
  const Spectrum s = welch_spectrum(x, kTs, 4096);
  // The narrow band raises the estimators' spread (correlation time 1/(1-r) = 200 samples): 2 %.
  EXPECT_NEAR(s.cumulative_3sigma.back(), 3.0 * std_of(x), 0.02 * 3.0 * std_of(x));
  size_t peak = 1;
  for (size_t k = 1; k < s.amplitude.size(); ++k)
    if (s.amplitude[k] > s.amplitude[peak]) peak = k;
  EXPECT_NEAR(s.frequency_hz[peak], 1234.5, s.resolution_hz);
}

TEST(Welch, RefusesShortInputAndEmptyBands) {
  const std::vector<double> x(100, 0.0);
  EXPECT_THROW(welch_spectrum(x, kTs, 256), std::invalid_argument);
  const Spectrum s = welch_spectrum(std::vector<double>(512, 1.0), kTs, 256);
  EXPECT_THROW(band_amplitude(s, 20000.0, 30000.0), std::invalid_argument);
}

// The live monitor's peak list: two sines (0.1 track at 1200 Hz, 0.05 at 2500 Hz) in white noise
// (0.01 track): found largest first within one bin, each band's 3-sigma that of its sine, 3 A /
// sqrt(2), within 5 %; a third, weaker maximum is noise, and no peak is reported twice for one
// sine's main lobe.
TEST(DominantPeaks, TwoSinesInNoiseAreFoundWithTheirThreeSigma) {
  Rng rng(3);
  std::vector<double> x(26400);
  for (size_t k = 0; k < x.size(); ++k) {
    const double t = static_cast<double>(k) * kTs;
    x[k] = 0.1 * std::sin(2 * kPi * 1200.0 * t) + 0.05 * std::sin(2 * kPi * 2500.0 * t + 0.3) +
           0.01 * rng.gaussian();
  }
  const Spectrum s = welch_spectrum(x, kTs, 1024);
  const std::vector<SpectralPeak> p = dominant_peaks(s, 3, 50.0);
  ASSERT_EQ(p.size(), 3u);
  EXPECT_NEAR(p[0].frequency_hz, 1200.0, s.resolution_hz);
  EXPECT_NEAR(p[1].frequency_hz, 2500.0, s.resolution_hz);
  EXPECT_NEAR(p[0].band_3sigma, 3 * 0.1 / std::sqrt(2.0), 0.05 * 3 * 0.1 / std::sqrt(2.0));
  EXPECT_NEAR(p[1].band_3sigma, 3 * 0.05 / std::sqrt(2.0), 0.05 * 3 * 0.05 / std::sqrt(2.0));
  EXPECT_GT(std::abs(p[2].frequency_hz - 1200.0), 2.5 * s.resolution_hz);
  EXPECT_GT(std::abs(p[2].frequency_hz - 2500.0), 2.5 * s.resolution_hz);
  EXPECT_LT(p[2].band_3sigma, 0.1 * p[1].band_3sigma);
}

TEST(PesPlots, WritesTheTraceAndTheSpectrumWithItsThreeSigma) {
  Rng rng(3);
  std::vector<double> pes(8192);
  for (double& v : pes) v = 0.01 * rng.gaussian();
  const auto dir = (std::filesystem::path(::testing::TempDir()) / "hddservo_pes_plots").string();
  const auto paths = write_pes_plots(dir, "nominal", pes, kTs);
  ASSERT_EQ(paths.size(), 2u);
  EXPECT_EQ(paths[0], dir + "/nominal_pes_trace.svg");
  EXPECT_EQ(paths[1], dir + "/nominal_pes_spectrum.svg");
  std::stringstream text;
  text << std::ifstream(paths[1]).rdbuf();
  EXPECT_NE(text.str().find("<svg"), std::string::npos);
  EXPECT_NE(text.str().find("4096-point segments"), std::string::npos);
  EXPECT_NE(text.str().find("cumulative 3-sigma"), std::string::npos);
}

}  // namespace
}  // namespace hddservo::monitor
