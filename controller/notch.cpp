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
                                " Hz must lie in (0, Nyquist = " + std::to_string(nyquist) +
                                " Hz)");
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
    if (spec.given) {
      if (std::abs(spec.given->sample_time_s / T - 1.0) > 1e-9)
        throw std::invalid_argument("notch chain: section " + spec.name + " is given at " +
                                    std::to_string(spec.given->sample_time_s) +
                                    " s, the chain runs at " + std::to_string(T) + " s");
      section_models_.push_back(*spec.given);
      section_models_.back().sample_time_s = T;
      designed_.push_back(false);
    } else {
      sections_.push_back(design_notch(spec, T));
      section_models_.push_back(realize(sections_.back(), T));
      designed_.push_back(true);
    }
    ss_ = series(ss_, section_models_.back());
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
  size_t designed = 0;
  for (size_t i = 0; i < section_models_.size(); ++i)
    r *= designed_[i] ? evaluate(sections_[designed++], z) : freqresp(section_models_[i], w);
  return r;
}

namespace {

// A given section's matrices (load_notch). Order n = rows of a.
NotchSpec load_given_section(const Config& c, double run_at_s) {
  c.expect_only({"name", "sample_time_s", "a", "b", "c", "d"});
  NotchSpec s;
  s.name = c.string("name", "");
  const double ts = c.number("sample_time_s", Range::positive());
  if (std::abs(ts / run_at_s - 1.0) > 1e-9)
    c.fail("sample_time_s",
           "expected the rate the filters run at, Tu = " + std::to_string(run_at_s) +
               " s (the plant's sample time / control_substeps), got " + std::to_string(ts) + " s");
  const Config a = c.at("a");
  const size_t n = a.size();
  if (!a.is_sequence() || n == 0 || n > 8)
    c.fail("a", "expected a square matrix as a list of 1 to 8 rows");
  DiscreteStateSpace ss;
  ss.sample_time_s = ts;
  ss.A = Mat::Zero(n, n);
  for (size_t i = 0; i < n; ++i) {
    const Config row = a.at(i);
    if (!row.is_sequence() || row.size() != n)
      row.fail("expected a row of " + std::to_string(n) + " numbers (a is " + std::to_string(n) +
               " x " + std::to_string(n) + ")");
    for (size_t j = 0; j < n; ++j) ss.A(i, j) = row.at(j).as_number();
  }
  const std::vector<double> b = c.numbers("b"), cr = c.numbers("c");
  if (b.size() != n)
    c.fail("b", "expected " + std::to_string(n) + " numbers (one per row of a), got " +
                    std::to_string(b.size()));
  if (cr.size() != n)
    c.fail("c", "expected " + std::to_string(n) + " numbers (one per column of a), got " +
                    std::to_string(cr.size()));
  ss.B = Vec::Zero(n);
  ss.C = RowVec::Zero(n);
  for (size_t i = 0; i < n; ++i) ss.B(i) = b[i], ss.C(i) = cr[i];
  ss.D = c.number("d");
  const double radius = Eigen::MatrixXd(ss.A).eigenvalues().cwiseAbs().maxCoeff();
  if (!(radius < 1.0))
    c.fail("a", "the section is not stable: its largest pole has |z| = " + std::to_string(radius));
  s.given = ss;
  return s;
}

}  // namespace

NotchSpec load_notch(const Config& c, double run_at_s) {
  if (c.has("a")) return load_given_section(c, run_at_s);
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
  if (!list->is_sequence())
    list->fail(
        "expected a list of {frequency_hz, depth_db, width_hz} or {sample_time_s, a, b, c, d}");
  const double tu = sample_time_s / substeps;
  for (size_t i = 0; i < list->size(); ++i) {
    const Config item = list->at(i);
    if (!item.is_map())
      item.fail(
          "expected a mapping {frequency_hz, depth_db, width_hz} or {sample_time_s, a, b, c, d}");
    NotchSpec s = load_notch(item, tu);
    if (!s.given) {
      try {
        design_notch(s, tu);
      } catch (const std::invalid_argument& e) {
        item.fail("frequency_hz", std::string(e.what()) + " at Tu = T / " +
                                      std::to_string(substeps) + " = " + std::to_string(tu) +
                                      " s (Nyquist " + std::to_string(0.5 / tu) + " Hz)");
      }
    }
    out.push_back(s);
  }
  return out;
}

}  // namespace hddservo::controller
