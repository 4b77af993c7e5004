#include "common/discretize.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace hddservo {
namespace {

// Double integrator y'' = K u: the exact ZOH answer is
//   Ad = [[1, T], [0, 1]],  Bd = K [T^2 / 2, T].
TEST(Zoh, DoubleIntegratorMatchesClosedForm) {
  const double K = 3.7449e9, T = 3.7879e-5;
  ContinuousStateSpace c{Eigen::MatrixXd{{0, 1}, {0, 0}}, Eigen::VectorXd{{0, K}},
                         Eigen::RowVectorXd{{1, 0}}, 0};
  const DiscreteStateSpace d = zoh(c, T);
  EXPECT_NEAR(d.A(0, 0), 1.0, 1e-15);
  EXPECT_NEAR(d.A(0, 1), T, 1e-15 * T);
  EXPECT_NEAR(d.A(1, 0), 0.0, 1e-15);
  EXPECT_NEAR(d.A(1, 1), 1.0, 1e-15);
  EXPECT_NEAR(d.B(0), K * T * T / 2.0, 1e-12 * K * T * T);
  EXPECT_NEAR(d.B(1), K * T, 1e-12 * K * T);
}

// First-order lag x' = -a x + a u: Ad = e^{-aT}, Bd = 1 - e^{-aT}.
TEST(Zoh, FirstOrderLagMatchesClosedForm) {
  const double a = 2.0 * std::numbers::pi * 1000.0, T = 1e-4;
  ContinuousStateSpace c{Eigen::MatrixXd{{-a}}, Eigen::VectorXd{{a}}, Eigen::RowVectorXd{{1}}, 0};
  const DiscreteStateSpace d = zoh(c, T);
  EXPECT_NEAR(d.A(0, 0), std::exp(-a * T), 1e-14);
  EXPECT_NEAR(d.B(0), 1.0 - std::exp(-a * T), 1e-14);
}

// A delay of half a sample on a first-order lag: x_{k+1} = e^{-aT} x_k + B1 u_{k-1} + B0 u_k with
// B0 = 1 - e^{-a T/2}, B1 = e^{-a T/2} (1 - e^{-a T/2}).
TEST(Zoh, FractionalInputDelayMatchesClosedForm) {
  const double a = 500.0, T = 1e-3, tau = 0.5e-3;
  ContinuousStateSpace c{Eigen::MatrixXd{{-a}}, Eigen::VectorXd{{a}}, Eigen::RowVectorXd{{1}}, 0};
  const DiscreteStateSpace d = zoh_with_input_delay(c, T, tau);
  ASSERT_EQ(d.order(), 2);
  const double h = std::exp(-a * T / 2.0);
  EXPECT_NEAR(d.A(0, 0), h * h, 1e-14);
  EXPECT_NEAR(d.A(0, 1), h * (1.0 - h), 1e-14);
  EXPECT_NEAR(d.B(0), 1.0 - h, 1e-14);
  EXPECT_NEAR(d.B(1), 1.0, 0.0);
  EXPECT_NEAR(d.A(1, 1), 0.0, 0.0);
}

// Whole-sample delays become a shift register: a unit step enters the output l samples later.
TEST(Zoh, WholeSampleDelayShiftsTheResponse) {
  const double a = 500.0, T = 1e-3;
  ContinuousStateSpace c{Eigen::MatrixXd{{-a}}, Eigen::VectorXd{{a}}, Eigen::RowVectorXd{{1}}, 0};
  const DiscreteStateSpace plain = zoh(c, T), delayed = zoh_with_input_delay(c, T, 2 * T);
  ASSERT_EQ(delayed.order(), 3);
  Vec x1 = Vec::Zero(1), x2 = Vec::Zero(3), s1(1), s2(3);
  std::vector<double> y1, y2;
  for (int k = 0; k < 10; ++k) {
    y1.push_back(plain.output(x1, 0));
    y2.push_back(delayed.output(x2, 0));
    plain.step(x1, 1.0, s1);
    delayed.step(x2, 1.0, s2);
  }
  for (int k = 2; k < 10; ++k) EXPECT_NEAR(y2[k], y1[k - 2], 1e-14) << "k=" << k;
}

// Asymmetric fractional delays (tau' = 0.3 T, 0.8 T, and 1.3 T, 2.7 T with whole samples) on a
// double integrator y'' = K u, against an independent piecewise-exact simulation: the controller's
// u_k is held on [kT, (k+1)T) and reaches the plant tau later, so the plant input is constant
// between the breakpoints {kT} and {kT + tau}; over each such piece of length h, y += v h + K u h^2
// / 2, v += K u h. A swap of B0 and B1 (invisible at tau' = T/2 on a symmetric input) or an
// off-by-one in the whole-sample count fails.
TEST(Zoh, AsymmetricFractionalDelaysMatchAPiecewiseExactSimulation) {
  const double K = 3.7449e9, T = 3.7879e-5;
  const ContinuousStateSpace c{Eigen::MatrixXd{{0, 1}, {0, 0}}, Eigen::VectorXd{{0, K}},
                               Eigen::RowVectorXd{{1, 0}}, 0};
  // An input sequence with no symmetry [A].
  const std::vector<double> u = {1.0, -0.4, 0.25, 0.9, -1.3, 0.0, 0.6, -0.2, 0.05, 0.7, -0.9, 0.3};
  for (double frac : {0.3, 0.8, 1.3, 2.7}) {
    const double tau = frac * T;
    const DiscreteStateSpace d = zoh_with_input_delay(c, T, tau);
    const int whole = static_cast<int>(std::floor(frac));
    ASSERT_EQ(d.order(), 2 + whole + 1) << frac;
    Vec x = Vec::Zero(d.order()), scratch(d.order());
    double y = 0.0, v = 0.0;  // the continuous plant, at t = kT
    for (size_t k = 0; k < u.size(); ++k) {
      EXPECT_NEAR(d.output(x, u[k]), y, 1e-9 * K * T * T) << "tau = " << frac << " T, k = " << k;
      d.step(x, u[k], scratch);
      // Plant input on [kT, (k+1)T): u_{k-whole-1} before kT + (tau - whole T), u_{k-whole} after.
      const double split = tau - whole * T;
      const long i_before = static_cast<long>(k) - whole - 1,
                 i_after = static_cast<long>(k) - whole;
      for (const auto& [h, i] : {std::pair<double, long>{split, i_before}, {T - split, i_after}}) {
        const double ui = i >= 0 ? u[static_cast<size_t>(i)] : 0.0;
        y += v * h + K * ui * h * h / 2.0;
        v += K * ui * h;
      }
    }
  }
}

// The same on a first-order lag at tau' = 0.2 T, in closed form:
//   B0 = 1 - e^{-a (T - tau')},  B1 = e^{-a (T - tau')} (1 - e^{-a tau'}).
TEST(Zoh, FractionalDelayAtOneFifthOfASampleMatchesClosedForm) {
  const double a = 500.0, T = 1e-3, tau = 0.2e-3;
  ContinuousStateSpace c{Eigen::MatrixXd{{-a}}, Eigen::VectorXd{{a}}, Eigen::RowVectorXd{{1}}, 0};
  const DiscreteStateSpace d = zoh_with_input_delay(c, T, tau);
  ASSERT_EQ(d.order(), 2);
  const double late = std::exp(-a * (T - tau));
  EXPECT_NEAR(d.A(0, 0), std::exp(-a * T), 1e-14);
  EXPECT_NEAR(d.B(0), 1.0 - late, 1e-14);
  EXPECT_NEAR(d.A(0, 1), late * (1.0 - std::exp(-a * tau)), 1e-14);
}

// Discrete frequency response of the ZOH model equals the continuous response times the ZOH and
// delay factor when the input is a sampled sinusoid... checked here for the lag at DC and its pole.
TEST(Freqresp, ContinuousLagAtCornerFrequency) {
  const double a = 1000.0;
  ContinuousStateSpace c{Eigen::MatrixXd{{-a}}, Eigen::VectorXd{{a}}, Eigen::RowVectorXd{{1}}, 0};
  const auto g = freqresp(c, a);
  EXPECT_NEAR(std::abs(g), 1.0 / std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(std::arg(g), -std::numbers::pi / 4.0, 1e-12);
}

// Tustin of an integrator 1/s is T/2 (z + 1)/(z - 1).
TEST(Tustin, IntegratorMatchesClosedForm) {
  const double T = 1e-4;
  const TransferFunction d = tustin({{1.0}, {1.0, 0.0}}, T);
  ASSERT_EQ(d.num.size(), 2u);
  ASSERT_EQ(d.den.size(), 2u);
  EXPECT_NEAR(d.num[0], T / 2.0, 1e-18);
  EXPECT_NEAR(d.num[1], T / 2.0, 1e-18);
  EXPECT_NEAR(d.den[0], 1.0, 0.0);
  EXPECT_NEAR(d.den[1], -1.0, 1e-15);
}

// With prewarping at w0 the discrete response equals the continuous one exactly at w0.
TEST(Tustin, PrewarpedResponseMatchesAtTheWarpFrequency) {
  const double T = 1.0 / 26400.0, w0 = 2.0 * std::numbers::pi * 5000.0, zeta = 0.05;
  const TransferFunction c{{1.0, 0.0, w0 * w0}, {1.0, 2 * zeta * w0, w0 * w0}};  // a notch
  const TransferFunction d = tustin(c, T, w0);
  const double w = 2.0 * std::numbers::pi * 5000.0;
  const auto gc = evaluate(c, std::complex<double>(0, w));
  const auto gd = evaluate(d, std::exp(std::complex<double>(0, w * T)));
  EXPECT_NEAR(std::abs(gd - gc), 0.0, 1e-9);
  // And at DC both are 1.
  EXPECT_NEAR(std::abs(evaluate(d, 1.0)), 1.0, 1e-12);
}

// A realisation reproduces the transfer function at arbitrary frequencies.
TEST(Realize, StateSpaceMatchesTransferFunction) {
  const TransferFunction tf{{72.0 / 1665, -141.95 / 1665, 70.0 / 1665}, {1.0, -1.0, 0.0}};
  const DiscreteStateSpace ss = realize(tf, 1.0 / 26400.0);
  for (double f : {10.0, 300.0, 2000.0, 9000.0}) {
    const double w = 2 * std::numbers::pi * f;
    const auto z = std::exp(std::complex<double>(0, w / 26400.0));
    EXPECT_NEAR(std::abs(freqresp(ss, w) - evaluate(tf, z)), 0.0, 1e-9 * std::abs(evaluate(tf, z)))
        << f;
  }
}

}  // namespace
}  // namespace hddservo
