#include "controller/notch.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace hddservo::controller {

TransferFunction design_notch(const NotchSpec& spec, double T) {
  if (!(T > 0.0)) throw std::invalid_argument("notch: sample time must be positive");
  const double nyquist = 0.5 / T;
  if (!(spec.frequency_hz > 0.0) || !(spec.frequency_hz < nyquist))
    throw std::invalid_argument("notch: frequency " + std::to_string(spec.frequency_hz) +
                                " Hz must lie in (0, Nyquist = " + std::to_string(nyquist) + " Hz)");
  if (!(spec.depth_db > 0.0)) throw std::invalid_argument("notch: depth_db must be > 0");
  if (!(spec.width_hz > 0.0)) throw std::invalid_argument("notch: width_hz must be > 0");
  const double w = 2.0 * std::numbers::pi * spec.frequency_hz;
  const double zeta_p = spec.width_hz / (2.0 * spec.frequency_hz);
  const double zeta_z = zeta_p * std::pow(10.0, -spec.depth_db / 20.0);
  const TransferFunction continuous{{1.0, 2.0 * zeta_z * w, w * w}, {1.0, 2.0 * zeta_p * w, w * w}};
  return tustin(continuous, T, w);  // prewarped at w: exact depth at f
}

DiscreteStateSpace series(const DiscreteStateSpace& a, const DiscreteStateSpace& b) {
  // x = [x_a; x_b]:  x_a' = A_a x_a + B_a u,  v = C_a x_a + D_a u,
  //                  x_b' = A_b x_b + B_b v,  y = C_b x_b + D_b v.
  const int na = a.order(), nb = b.order(), n = na + nb;
  if (n > kMaxOrder) throw std::invalid_argument("series: order exceeds kMaxOrder");
  DiscreteStateSpace s;
  s.sample_time_s = a.sample_time_s;
  s.A = Mat::Zero(n, n);
  s.B = Vec::Zero(n);
  s.C = RowVec::Zero(n);
  s.A.topLeftCorner(na, na) = a.A;
  s.A.bottomLeftCorner(nb, na) = b.B * a.C;
  s.A.bottomRightCorner(nb, nb) = b.A;
  s.B.head(na) = a.B;
  s.B.tail(nb) = b.B * a.D;
  s.C.head(na) = b.D * a.C;
  s.C.tail(nb) = b.C;
  s.D = b.D * a.D;
  return s;
}

NotchChain::NotchChain(const std::vector<NotchSpec>& specs, double T) : specs_(specs) {
  ss_.sample_time_s = T;
  ss_.A = Mat::Zero(0, 0);
  ss_.B = Vec::Zero(0);
  ss_.C = RowVec::Zero(0);
  ss_.D = 1.0;  // an empty chain passes its input through
  for (const NotchSpec& spec : specs_) {
    sections_.push_back(design_notch(spec, T));
    ss_ = series(ss_, realize(sections_.back(), T));
  }
  const int n = ss_.order();
  x_ = Vec::Zero(n);
  scratch_ = Vec::Zero(n);
  preview_x_ = Vec::Zero(n);
  preview_next_ = Vec::Zero(n);
  // Fixed point of x = A x + B u for u = 1: x = (I - A)^{-1} B (a notch has no pole at z = 1).
  rest_unit_ = Vec::Zero(n);
  if (n > 0) {
    const Eigen::MatrixXd I_A = Eigen::MatrixXd::Identity(n, n) - Eigen::MatrixXd(ss_.A);
    rest_unit_ = I_A.partialPivLu().solve(Eigen::VectorXd(ss_.B));
  }
}

double NotchChain::step(double u) noexcept {
  const double y = ss_.output(x_, u);
  ss_.step(x_, u, scratch_);
  return y;
}

double NotchChain::preview_step(double u) noexcept {
  const double y = ss_.output(preview_x_, u);
  ss_.step(preview_x_, u, preview_next_);
  return y;
}

void NotchChain::reset() { x_.setZero(); }

void NotchChain::reset_to_constant(double u) { x_ = rest_unit_ * u; }

std::complex<double> NotchChain::response(double w) const {
  const std::complex<double> z = std::exp(std::complex<double>(0.0, w * ss_.sample_time_s));
  std::complex<double> r = 1.0;
  for (const TransferFunction& tf : sections_) r *= evaluate(tf, z);
  return r;
}

NotchSpec load_notch(const Config& c) {
  c.expect_only({"frequency_hz", "depth_db", "width_hz"});
  NotchSpec s;
  s.frequency_hz = c.number("frequency_hz", Range::positive());
  s.depth_db = c.number("depth_db", Range{0.0, 200.0, true});
  s.width_hz = c.number("width_hz", Range::positive());
  return s;
}

std::vector<NotchSpec> load_notch_list(const Config& law, double sample_time_s, int substeps) {
  std::vector<NotchSpec> out;
  const auto list = law.find("notches");
  if (!list) return out;
  if (!list->is_sequence()) list->fail("expected a list of {frequency_hz, depth_db, width_hz}");
  const double tu = sample_time_s / substeps;
  for (size_t i = 0; i < list->size(); ++i) {
    const Config item = list->at(i);
    NotchSpec s = load_notch(item);
    try {
      design_notch(s, tu);
    } catch (const std::invalid_argument& e) {
      item.fail("frequency_hz", std::string(e.what()) + " at Tu = T / " + std::to_string(substeps) + " = " +
                                    std::to_string(tu) + " s (Nyquist " + std::to_string(0.5 / tu) + " Hz)");
    }
    out.push_back(s);
  }
  return out;
}

}  // namespace hddservo::controller
