// Notch design (Tustin, prewarped) and the notch cascade run in the loop.
#include "controller/notch.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>

namespace hddservo::controller {
namespace {

using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;
constexpr double kTu =
    60.0 / 7200.0 / 220.0 / 2.0;  // the IEEJ benchmark's control period Tu = Ts/2 [s]

cd at(const TransferFunction& tf, double f_hz, double T) {
  return evaluate(tf, std::exp(cd(0.0, 2.0 * kPi * f_hz * T)));
}

// Continuous N(s) at s = j w.
cd continuous_notch(const NotchSpec& s, double w) {
  const double wn = 2.0 * kPi * s.frequency_hz;
  const double zp = s.width_hz / (2.0 * s.frequency_hz),
               zz = zp * std::pow(10.0, -s.depth_db / 20.0);
  const cd j(0.0, w);
  return (j * j + 2.0 * zz * wn * j + wn * wn) / (j * j + 2.0 * zp * wn * j + wn * wn);
}

const std::vector<NotchSpec> kSpecs = {
    {4100, 18, 6000}, {5000, 6, 1500}, {8200, 12, 4000}, {12300, 6, 2500}, {20000, 40, 300}};

// Prewarping makes the depth exact at f: |N_d(e^{j w T})| = 10^(-depth/20) to rounding.
TEST(Notch, DepthIsExactAtTheNotchFrequency) {
  for (const NotchSpec& s : kSpecs) {
    const TransferFunction tf = design_notch(s, kTu);
    EXPECT_NEAR(std::abs(at(tf, s.frequency_hz, kTu)), std::pow(10.0, -s.depth_db / 20.0), 1e-10)
        << s.frequency_hz;
  }
}

// Unity gain far from f: exactly 1 at DC (z = 1) and at Nyquist (z = -1, the image of s =
// infinity); a decade below f, |N(j w_n/10)|^2 = (0.9801 + 0.04 zeta_z^2) / (0.9801 + 0.04
// zeta_p^2), so 1 - |N| <= 0.0205 zeta_p^2 (plus a little frequency warping, < 1e-4 there).
TEST(Notch, UnityGainFarFromTheNotch) {
  for (const NotchSpec& s : kSpecs) {
    const TransferFunction tf = design_notch(s, kTu);
    EXPECT_NEAR(std::abs(evaluate(tf, 1.0)), 1.0, 1e-12);
    EXPECT_NEAR(std::abs(evaluate(tf, -1.0)), 1.0, 1e-12);
    const double zp = s.width_hz / (2.0 * s.frequency_hz);
    const double f = s.frequency_hz / 10.0;
    EXPECT_NEAR(std::abs(at(tf, f, kTu)), 1.0, 0.0205 * zp * zp + 1e-4) << s.frequency_hz;
  }
}

// The whole response equals the continuous notch at the prewarped frequency: N_d(e^{jwT}) = N(j c
// tan(wT/2)), c = w_n / tan(w_n T / 2); 24 frequencies up to just below Nyquist, tolerance 1e-9.
TEST(Notch, ResponseIsTheContinuousNotchAtTheWarpedFrequency) {
  for (const NotchSpec& s : kSpecs) {
    const TransferFunction tf = design_notch(s, kTu);
    const double wn = 2.0 * kPi * s.frequency_hz, c = wn / std::tan(wn * kTu / 2.0);
    for (int i = 0; i < 24; ++i) {
      const double f = 10.0 * std::pow(0.99 * 0.5 / kTu / 10.0, i / 23.0);
      const double w = 2.0 * kPi * f;
      const cd expected = continuous_notch(s, c * std::tan(w * kTu / 2.0));
      EXPECT_LT(std::abs(at(tf, f, kTu) - expected), 1e-9) << s.frequency_hz << " at " << f;
    }
  }
}

// The -3 dB band: the continuous edges w_n (sqrt(1 + zeta_p^2) -/+ zeta_p), mapped by the inverse
// warping w_d = (2/T) atan(w_c / c), have |N_d|^2 = (1 + 10^(-depth/10)) / 2 (exactly 1/2 for an
// infinitely deep notch).
TEST(Notch, WidthIsTheMinus3dBBand) {
  const NotchSpec s{8200, 40, 2000};
  const TransferFunction tf = design_notch(s, kTu);
  const double wn = 2.0 * kPi * s.frequency_hz, c = wn / std::tan(wn * kTu / 2.0);
  const double zp = s.width_hz / (2.0 * s.frequency_hz);
  const double expected = std::sqrt((1.0 + std::pow(10.0, -s.depth_db / 10.0)) / 2.0);
  for (double sign : {-1.0, 1.0}) {
    const double wc = wn * (std::sqrt(1.0 + zp * zp) + sign * zp);
    const double wd = 2.0 / kTu * std::atan(wc / c);
    EXPECT_NEAR(std::abs(evaluate(tf, std::exp(cd(0.0, wd * kTu)))), expected, 1e-9);
  }
  // In continuous terms the band is 2 zeta_p w_n = width wide.
  EXPECT_NEAR(wn * 2.0 * zp / (2.0 * kPi), s.width_hz, 1e-9);
}

TEST(Notch, RefusesFrequenciesAtOrAboveNyquist) {
  const double nyquist = 0.5 / kTu;
  EXPECT_THROW(design_notch({nyquist, 20, 500}, kTu), std::invalid_argument);
  EXPECT_THROW(design_notch({30000, 20, 500}, kTu), std::invalid_argument);
  EXPECT_THROW(design_notch({4100, 0, 500}, kTu), std::invalid_argument);
  EXPECT_THROW(design_notch({4100, 20, 0}, kTu), std::invalid_argument);
  EXPECT_NO_THROW(design_notch({0.99 * nyquist, 20, 500}, kTu));
  try {
    design_notch({30000, 20, 500}, kTu);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("Nyquist"), std::string::npos);
  }
}

// The cascade's step() against an independent run of each section's difference equation
//   y_k = b0 v_k + b1 v_{k-1} + b2 v_{k-2} - a1 y_{k-1} - a2 y_{k-2}
// on a chirp-like input; and response() against freqresp of its own state-space model.
TEST(NotchChain, StepMatchesSectionDifferenceEquations) {
  NotchChain chain(std::vector<NotchSpec>(kSpecs.begin(), kSpecs.begin() + 4), kTu);
  ASSERT_EQ(chain.state_space().order(), 8);
  const auto& sections = chain.sections();
  std::vector<std::array<double, 4>> hist(sections.size(), {0, 0, 0, 0});  // v1, v2, y1, y2
  for (int k = 0; k < 3000; ++k) {
    const double t = k * kTu;
    const double u = std::sin(2 * kPi * (500.0 + 2e6 * t) * t) + (k == 0 ? 1.0 : 0.0);
    double v = u;
    for (size_t i = 0; i < sections.size(); ++i) {
      const auto& b = sections[i].num;
      const auto& a = sections[i].den;
      ASSERT_EQ(b.size(), 3u);
      ASSERT_EQ(a.size(), 3u);
      auto& h = hist[i];
      const double y = b[0] * v + b[1] * h[0] + b[2] * h[1] - a[1] * h[2] - a[2] * h[3];
      h = {v, h[0], y, h[2]};
      v = y;
    }
    EXPECT_NEAR(chain.step(u), v, 1e-10) << "k = " << k;
  }
  for (double f : {100.0, 3000.0, 4100.0, 5000.0, 8200.0, 12300.0, 20000.0}) {
    const double w = 2.0 * kPi * f;
    EXPECT_LT(std::abs(chain.response(w) - freqresp(chain.state_space(), w)), 1e-10) << f;
  }
  chain.reset();
  EXPECT_EQ(chain.state().norm(), 0.0);
}

// reset_to_constant(u): the chain then outputs u for a constant input u (unity DC gain, at rest).
TEST(NotchChain, ResetToConstantIsAtRest) {
  NotchChain chain(kSpecs, kTu);
  chain.reset_to_constant(0.37);
  for (int k = 0; k < 50; ++k) EXPECT_NEAR(chain.step(0.37), 0.37, 1e-12);
  NotchChain empty({}, kTu);
  EXPECT_EQ(empty.step(2.5), 2.5);
}

TEST(Notch, LoadNotchNamesFileAndKey) {
  auto message = [](const std::string& text) {
    try {
      load_notch(Config::parse(text, "notch.yaml"), 1.0 / 52800.0);
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("frequency_hz: 4100\ndepth_db: -3\nwidth_hz: 500\n")
                .find("notch.yaml:2: depth_db: expected"),
            std::string::npos);
  EXPECT_NE(message("frequency_hz: 4100\ndepth_db: 3\n").find("width_hz"), std::string::npos);
  EXPECT_NE(message("frequency_hz: 4100\ndepth_db: 3\nwidth_hz: 5\nwidht: 3\n").find("widht"),
            std::string::npos);
  const NotchSpec s = load_notch(
      Config::parse("frequency_hz: 4100\ndepth_db: 18\nwidth_hz: 6000\n", "x.yaml"), 1.0 / 52800.0);
  EXPECT_EQ(s.frequency_hz, 4100.0);
  EXPECT_EQ(s.depth_db, 18.0);
  EXPECT_EQ(s.width_hz, 6000.0);
}

// Amplitude gain of a sampled system at f [Hz], measured in the time domain: a unit sinusoid
// sin(2 pi f k T) stepped through `step` for 2 n samples, the output projected on sin and cos over
// the second n (after the transient). Leakage of the projection over a non-integer number of
// cycles: below 1 / (pi cycles) of the output amplitude (n = 40000 at 52.8 kHz: >= 3000 cycles
// above 4 kHz, < 1e-4).
template <typename Step>
double measured_gain(Step&& step, double f_hz, double T, int n = 40000) {
  const double w = 2.0 * kPi * f_hz * T;
  double ps = 0.0, pc = 0.0;
  for (int k = 0; k < 2 * n; ++k) {
    const double y = step(std::sin(w * k));
    if (k >= n) {
      ps += y * std::sin(w * k);
      pc += y * std::cos(w * k);
    }
  }
  return 2.0 / n * std::hypot(ps, pc);
}

// Hz, not rad/s, from the YAML key to the running filter: a notch loaded from `frequency_hz`,
// stepped as the law steps it, is deepest at that frequency in Hz (its depth there, measured in the
// time domain) and shallower 3 % either side; at f / (2 pi) and 2 pi f it passes nearly unity.
// NotchChain::response takes rad/s: at w = 2 pi f it equals the measured gain.
TEST(Notch, TheCentreMeasuredFromTheSteppedFilterIsTheConfiguredFrequencyInHz) {
  for (const char* yaml : {"frequency_hz: 4100\ndepth_db: 18\nwidth_hz: 1000\n",
                           "frequency_hz: 12300\ndepth_db: 30\nwidth_hz: 600\n"}) {
    const NotchSpec spec = load_notch(Config::parse(yaml, "notch.yaml"), kTu);
    NotchChain chain({spec}, kTu);
    auto gain = [&](double f) {
      chain.reset();
      return measured_gain([&](double u) { return chain.step(u); }, f, kTu);
    };
    const double f0 = spec.frequency_hz, depth = std::pow(10.0, -spec.depth_db / 20.0);
    const double at = gain(f0);
    EXPECT_NEAR(at, depth, 2e-3 * depth + 1e-4) << f0;
    EXPECT_NEAR(std::abs(chain.response(2.0 * kPi * f0)), at, 2e-3 * depth + 1e-4) << f0;
    EXPECT_GT(gain(0.97 * f0), 1.2 * at) << f0;
    EXPECT_GT(gain(1.03 * f0), 1.2 * at) << f0;
    EXPECT_GT(gain(f0 / (2.0 * kPi)), 0.99) << f0;
    if (2.0 * kPi * f0 < 0.5 / kTu) {
      EXPECT_GT(gain(2.0 * kPi * f0), 0.99) << f0;
    }
    for (const double f : {0.5 * f0, 0.9 * f0, 1.1 * f0, 1.6 * f0})
      EXPECT_NEAR(std::abs(chain.response(2.0 * kPi * f)), gain(f), 1e-3) << f0 << " at " << f;
  }
}

}  // namespace
}  // namespace hddservo::controller
