// Peak filters (20), (26), (27), (30): Tustin coefficients, peak gain b/a, unity far from the peak,
// and the series realization (4) against the product of the sections.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "common/discretize.hpp"
#include "controller/peak_filter.hpp"

namespace hddservo::controller {
namespace {

constexpr double kT = 3.7879e-5;  // [s], the paper's sample time
constexpr double kPi = std::numbers::pi;

// A normalised biquad against the (normalised) Tustin image from common/discretize, to 1e-12.
void expect_coefficients_equal(const Biquad& q, const TransferFunction& d) {
  EXPECT_NEAR(q.b0, d.num[0], 1e-12);
  EXPECT_NEAR(q.b1, d.num[1], 1e-12);
  EXPECT_NEAR(q.b2, d.num[2], 1e-12);
  EXPECT_NEAR(q.a1, d.den[1], 1e-12);
  EXPECT_NEAR(q.a2, d.den[2], 1e-12);
}

TEST(PeakFilter, ContinuousPeakGainIsBOverAAndUnityFarAway) {
  const PeakSpec pk{900.0, 0.03, 3.0};
  const double wd = 2 * kPi * 900.0;
  // |Q(j w_d)| = (2 b w_d^2) / (2 a w_d^2) = b / a, and the phase is 0 there.
  EXPECT_NEAR(std::abs(peak_response_continuous(pk, wd)), 100.0, 1e-10);
  EXPECT_NEAR(std::arg(peak_response_continuous(pk, wd)), 0.0, 1e-12);
  // Far below and above: |Q| -> 1. At w = wd/1000: Q = (1 + 2jb r - r^2)/(1 + 2ja r - r^2), |Q|^2 -
  // 1 ~ 4 (b^2 - a^2) r^2.
  const double r = 1e-3;
  EXPECT_NEAR(std::abs(peak_response_continuous(pk, wd * r)),
              std::sqrt(1 + 4 * (9.0 - 0.0009) * r * r), 1e-8);
  EXPECT_NEAR(std::abs(peak_response_continuous(pk, wd / r)),
              std::sqrt(1 + 4 * (9.0 - 0.0009) * r * r), 1e-8);
}

TEST(PeakFilter, Eq26MatchesTheGenericTustinTransform) {
  // Independent computation: the bilinear transform of (20) by common/discretize.
  for (double f : {900.0, 1170.0, 2500.0}) {
    const PeakSpec pk{f, 0.03, 3.0};
    const double wd = 2 * kPi * f;
    const TransferFunction c{{1.0, 2 * pk.b * wd, wd * wd}, {1.0, 2 * pk.a * wd, wd * wd}};
    const TransferFunction d = tustin(c, kT);
    const Biquad q = tustin_peak(pk, kT, false);
    expect_coefficients_equal(q, d);
  }
}

TEST(PeakFilter, DiscretePeakGainAndUnityAtDcAndNyquist) {
  const PeakSpec pk{2500.0, 0.03, 3.0};
  const double wd = 2 * kPi * pk.frequency_hz;
  PeakFilter pre, plain;
  pre.design(&pk, 1, kT, true);
  plain.design(&pk, 1, kT, false);
  // Prewarped: the discrete response equals the continuous one exactly at w_d: b / a.
  EXPECT_NEAR(std::abs(pre.response(wd)), pk.b / pk.a, 1e-8);
  // Plain Tustin: the peak b/a sits at the warped frequency (2/T) atan(w_d T / 2) ...
  const double warped = 2.0 / kT * std::atan(wd * kT / 2.0);
  EXPECT_NEAR(std::abs(plain.response(warped)), pk.b / pk.a, 1e-8);
  // ... and at w_d the gain is the continuous one at (2/T) tan(w_d T / 2).
  EXPECT_NEAR(std::abs(plain.response(wd)),
              std::abs(peak_response_continuous(pk, 2.0 / kT * std::tan(wd * kT / 2.0))), 1e-9);
  // Unity far from the peak: exactly 1 at z = 1 (DC) and z = -1 (Nyquist): B_d(+-1) = A_d(+-1).
  EXPECT_NEAR(std::abs(plain.response(0.0)), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(plain.response(kPi / kT)), 1.0, 1e-12);
  // 10 Hz: within 0.1 % of 1 (continuous estimate |Q| - 1 ~ 2 (b^2 - a^2) r^2 = 2.9e-4 with r =
  // 1/250).
  EXPECT_NEAR(std::abs(plain.response(2 * kPi * 10.0)), 1.0, 1e-3);
}

TEST(PeakFilter, PhaseRotatedPeakIs1PlusTheRotatedResonanceAtTheLineAndEq20AtZero) {
  // Q(j w_d) = 1 + (b/a - 1) e^{j psi} (peak_filter.hpp), continuous and prewarped discrete.
  for (double psi_deg : {-150.0, -60.0, 0.0, 45.0, 120.0, 180.0}) {
    const PeakSpec pk{2500.0, 0.1, 0.6, psi_deg};
    const double wd = 2 * kPi * pk.frequency_hz;
    const std::complex<double> expected =
        1.0 + (pk.b / pk.a - 1.0) * std::polar(1.0, psi_deg * kPi / 180.0);
    EXPECT_NEAR(std::abs(peak_response_continuous(pk, wd) - expected), 0.0, 1e-10) << psi_deg;
    PeakFilter pre;
    pre.design(&pk, 1, kT, true);
    EXPECT_NEAR(std::abs(pre.response(wd) - expected), 0.0, 1e-8) << psi_deg;
    // Independent computation: Tustin of the rotated (20) by common/discretize.
    const double psi = psi_deg * kPi / 180.0;
    const TransferFunction c{{1.0, 2 * wd * (pk.a + (pk.b - pk.a) * std::cos(psi)),
                              wd * wd * (1.0 - 2.0 * (pk.b - pk.a) * std::sin(psi))},
                             {1.0, 2 * pk.a * wd, wd * wd}};
    const TransferFunction d = tustin(c, kT);
    const Biquad q = tustin_peak(pk, kT, false);
    expect_coefficients_equal(q, d);
    // Unity at Nyquist (z = -1) whatever the phase; at DC Q(0) = 1 - 2 (b - a) sin(psi).
    PeakFilter plain;
    plain.design(&pk, 1, kT, false);
    EXPECT_NEAR(std::abs(plain.response(kPi / kT) - 1.0), 0.0, 1e-12);
    EXPECT_NEAR(std::abs(plain.response(0.0) - (1.0 - 2.0 * (pk.b - pk.a) * std::sin(psi))), 0.0,
                1e-12);
  }
}

// Independent of the code's expanded polynomials: eq. (20) in the paper's form, and its rotation
// written as unity plus the rotated resonant part (peak_filter.hpp), evaluated directly at p = j W.
std::complex<double> eq20(const PeakSpec& pk, double W) {
  const double wd = 2 * kPi * pk.frequency_hz;
  const std::complex<double> p(0.0, W);
  return (p * p + 2.0 * pk.b * wd * p + wd * wd) / (p * p + 2.0 * pk.a * wd * p + wd * wd);
}
std::complex<double> rotated_resonance(const PeakSpec& pk, double W) {
  const double wd = 2 * kPi * pk.frequency_hz, psi = pk.phase_deg * kPi / 180.0;
  const std::complex<double> p(0.0, W);
  return 1.0 + 2.0 * (pk.b - pk.a) * wd * (p * std::cos(psi) - wd * std::sin(psi)) /
                   (p * p + 2.0 * pk.a * wd * p + wd * wd);
}
// Eq. (26) as printed, B_d(z)/A_d(z) in factored form, at z = e^{j w T}.
std::complex<double> eq26(const PeakSpec& pk, double w) {
  const double wd = 2 * kPi * pk.frequency_hz;
  const std::complex<double> z = std::polar(1.0, w * kT);
  auto poly = [&](double c) {
    return 4.0 * (z - 1.0) * (z - 1.0) + 4.0 * kT * c * wd * (z - 1.0) * (z + 1.0) +
           kT * kT * wd * wd * (z + 1.0) * (z + 1.0);
  };
  return poly(pk.b) / poly(pk.a);
}

TEST(PeakFilter, ResponseEqualsEq20AndTheRotatedFormAtEveryFrequency) {
  // Tustin maps z = e^{j w T} to p = j (2/T) tan(w T / 2) exactly, so the plain discrete response
  // at w is the continuous one at the warped frequency, at every w, not only at the peak.
  const double freqs_hz[] = {37.0, 410.0, 1000.0, 1300.0, 2400.0, 2500.0, 2650.0, 7000.0, 12500.0};
  for (double psi_deg : {0.0, -150.0, -60.0, 30.0, 120.0, 180.0}) {
    const PeakSpec pk{2500.0, 0.07, 0.45, psi_deg};
    PeakFilter plain;
    plain.design(&pk, 1, kT, false);
    const Biquad q = tustin_peak(pk, kT, false);
    for (double hz : freqs_hz) {
      const double w = 2 * kPi * hz, W = 2.0 / kT * std::tan(w * kT / 2.0);
      const std::complex<double> expected = rotated_resonance(pk, W);
      EXPECT_LT(std::abs(peak_response_continuous(pk, W) - expected), 1e-11 * std::abs(expected))
          << psi_deg << " deg, " << hz << " Hz";
      EXPECT_LT(std::abs(plain.response(w) - expected), 1e-9 * std::abs(expected))
          << psi_deg << " deg, " << hz << " Hz";
      EXPECT_LT(std::abs(q.response(std::polar(1.0, w * kT)) - expected), 1e-9 * std::abs(expected))
          << psi_deg << " deg, " << hz << " Hz";
      if (psi_deg == 0.0) {
        // psi = 0 is the paper's (20) and (26): their printed forms, not the code's expansion.
        EXPECT_LT(std::abs(expected - eq20(pk, W)), 1e-12 * std::abs(expected)) << hz << " Hz";
        EXPECT_LT(std::abs(plain.response(w) - eq26(pk, w)), 1e-9 * std::abs(expected))
            << hz << " Hz";
        EXPECT_LT(std::abs(peak_response_continuous(pk, W) - eq20(pk, W)),
                  1e-11 * std::abs(expected))
            << hz << " Hz";
      }
    }
    // The phase at w_d of the prewarped filter is psi itself (mod 360) when b/a - 1 dominates:
    // arg(1 + 5.4 e^{j psi}).
    PeakFilter pre;
    pre.design(&pk, 1, kT, true);
    const std::complex<double> at_peak = pre.response(2 * kPi * pk.frequency_hz);
    const double psi = psi_deg * kPi / 180.0, g = pk.b / pk.a - 1.0;
    EXPECT_NEAR(std::arg(at_peak), std::atan2(g * std::sin(psi), 1.0 + g * std::cos(psi)), 1e-8)
        << psi_deg;
  }
}

TEST(PeakFilter, MultiPeakRealizationEqualsTheProductOfSections) {
  const PeakSpec peaks[3] = {{900.0, 0.03, 3.0}, {1170.0, 0.03, 3.0}, {2500.0, 0.03, 3.0}};
  PeakFilter f;
  f.design(peaks, 3, kT, false);
  ASSERT_EQ(f.order(), 6);
  const DiscreteStateSpace& ss = f.realization();
  for (double hz : {50.0, 600.0, 900.0, 1000.0, 1170.0, 2000.0, 2500.0, 6000.0, 12000.0}) {
    const double w = 2 * kPi * hz;
    std::complex<double> prod = 1.0;
    for (const auto& pk : peaks)
      prod *= tustin_peak(pk, kT, false).response(std::polar(1.0, w * kT));
    const std::complex<double> h = freqresp(ss, w);
    EXPECT_NEAR(std::abs(h - prod) / std::abs(prod), 0.0, 1e-9) << hz << " Hz";
    EXPECT_NEAR(std::abs(f.response(w) - prod) / std::abs(prod), 0.0, 1e-12) << hz << " Hz";
    // The polynomial products B_d / A_d of eq. (30).
    const std::complex<double> z = std::polar(1.0, w * kT);
    std::complex<double> num = 0.0, den = 0.0;
    for (int i = 0; i <= 6; ++i) {
      num = num * z + f.numerator()[i];
      den = den * z + f.denominator()[i];
    }
    EXPECT_NEAR(std::abs(num / den - prod) / std::abs(prod), 0.0, 1e-9) << hz << " Hz";
  }
}

TEST(PeakFilter, TimeDomainSinusoidAtThePeakIsAmplifiedByTheResponse) {
  // Simulate the realization (4) with a sinusoid at the (warped) peak of a single section; after
  // the transient (pole radius ~ 1 - a w T: time constant ~ 1/(a w) = 2 ms) the amplitude is |Q| =
  // b/a.
  const PeakSpec pk{1200.0, 0.03, 3.0};
  PeakFilter f;
  f.design(&pk, 1, kT, true);
  const auto& ss = f.realization();
  Vec x = Vec::Zero(2), scratch = Vec::Zero(2);
  const double w = 2 * kPi * pk.frequency_hz;
  // Amplitude by projection on sin and cos over the second half (10^4 samples: leakage ~ 1e-4).
  double ps = 0.0, pc = 0.0;
  const int n = 20000;  // 0.76 s
  for (int k = 0; k < n; ++k) {
    const double u = std::sin(w * k * kT);
    const double y = ss.output(x, u);
    ss.step(x, u, scratch);
    if (k >= n / 2) {
      ps += y * std::sin(w * k * kT);
      pc += y * std::cos(w * k * kT);
    }
  }
  const double amplitude = 2.0 / (n / 2) * std::hypot(ps, pc);
  EXPECT_NEAR(amplitude / (pk.b / pk.a), 1.0, 1e-3);
}

TEST(PeakFilter, NoPeaksIsTheIdentity) {
  PeakFilter f;
  f.design(nullptr, 0, kT, false);
  EXPECT_EQ(f.order(), 0);
  EXPECT_DOUBLE_EQ(f.realization().D, 1.0);
  EXPECT_DOUBLE_EQ(std::abs(f.response(1000.0)), 1.0);
}

// Hz, not rad/s: a prewarped peak designed at frequency_hz, stepped through its realization (4),
// has its largest time-domain gain at that frequency in Hz: b / a there, less 3 % either side, and
// nearly unity at f / (2 pi); PeakFilter::response takes rad/s and equals the measured gain at w =
// 2 pi f.
TEST(PeakFilter, TheCentreMeasuredFromTheSteppedFilterIsTheConfiguredFrequencyInHz) {
  for (const double f0 : {700.0, 2500.0}) {
    const PeakSpec pk{f0, 0.03, 3.0};
    PeakFilter f;
    f.design(&pk, 1, kT, true);
    const auto& ss = f.realization();
    auto gain = [&](double hz) {
      Vec x = Vec::Zero(2), scratch = Vec::Zero(2);
      const double w = 2.0 * kPi * hz * kT;
      const int n = 60000;
      double ps = 0.0, pc = 0.0;
      for (int k = 0; k < 2 * n; ++k) {
        const double u = std::sin(w * k);
        const double y = ss.output(x, u);
        ss.step(x, u, scratch);
        if (k >= n) {
          ps += y * std::sin(w * k);
          pc += y * std::cos(w * k);
        }
      }
      return 2.0 / n * std::hypot(ps, pc);
    };
    const double at = gain(f0);
    EXPECT_NEAR(at, pk.b / pk.a, 2e-3 * pk.b / pk.a) << f0;
    EXPECT_NEAR(std::abs(f.response(2.0 * kPi * f0)), at, 2e-3 * at) << f0;
    EXPECT_LT(gain(0.97 * f0), 0.8 * at) << f0;
    EXPECT_LT(gain(1.03 * f0), 0.8 * at) << f0;
    EXPECT_LT(gain(f0 / (2.0 * kPi)), 1.5) << f0;
  }
}

}  // namespace
}  // namespace hddservo::controller
