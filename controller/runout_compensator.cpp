#include "controller/runout_compensator.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "controller/loop_model.hpp"

namespace hddservo::controller {

double learning_filter_response(int h, double omega) {
  // Q(w) = sum_i q_i e^{-j w i} = (1 / (h + 1)^2) |sum_{i=0..h} e^{-j w i}|^2 (the triangle is a
  // box convolved with itself), real and non-negative: zero phase.
  const double s = std::sin(0.5 * omega);
  if (std::abs(s) < 1e-15) return 1.0;
  const double r = std::sin(0.5 * (h + 1) * omega) / ((h + 1) * s);
  return r * r;
}

LearningCheck check_learning(const RunoutCompensationParams& p,
                             const std::function<std::complex<double>(int)>& ps) {
  LearningCheck c;
  const int N = p.sectors;
  for (int n = 0; n <= N / 2; ++n) {
    const double w = 2.0 * std::numbers::pi * n / N;
    const std::complex<double> g = ps(n);
    if (n == 0 && (!std::isfinite(std::abs(g)) || std::abs(g) == 0.0)) {
      c.dc_learned = false;
      c.rho.push_back(1.0);
      continue;
    }
    std::complex<double> k = 0.0;  // K(e^{jw}) = sum_t kappa_t e^{j w (first + t)}
    for (size_t t = 0; t < p.kernel.size(); ++t)
      k += p.kernel[t] * std::polar(1.0, w * (p.kernel_first + static_cast<double>(t)));
    if (std::abs(p.gain * k * g) <
        1e-9) {  // K is 0 here (outside the learning band, or DC): not learned
      if (n == 0) c.dc_learned = false;
      c.rho.push_back(1.0);
      continue;
    }
    const double rho =
        learning_filter_response(p.filter_half_width, w) * std::abs(1.0 - p.gain * k * g);
    c.rho.push_back(rho);
    if (!(rho <= c.worst_rho) || c.worst_harmonic < 0) c.worst_rho = rho, c.worst_harmonic = n;
  }
  return c;
}

RunoutCompensator::RunoutCompensator(const RunoutCompensationParams& p)
    : p_(p),
      table_(static_cast<size_t>(p.sectors), 0.0),
      raw_(static_cast<size_t>(p.sectors), 0.0),
      weights_(static_cast<size_t>(2 * p.filter_half_width + 1)),
      errors_(p.kernel.size(), 0.0) {
  const int h = p.filter_half_width;
  const double norm = static_cast<double>(h + 1) * (h + 1);
  for (int i = -h; i <= h; ++i) weights_[static_cast<size_t>(i + h)] = (h + 1 - std::abs(i)) / norm;
}

void RunoutCompensator::reset() {
  std::fill(table_.begin(), table_.end(), 0.0);
  std::fill(raw_.begin(), raw_.end(), 0.0);
  std::fill(errors_.begin(), errors_.end(), 0.0);
}

void RunoutCompensator::step(int64_t seq, double error) noexcept {
  const int64_t M = p_.newest(), h = p_.filter_half_width,
                taps = static_cast<int64_t>(errors_.size());
  auto slot = [taps](int64_t q) {
    const int64_t r = q % taps;
    return static_cast<size_t>(r < 0 ? r + taps : r);
  };
  errors_[slot(seq)] = error;
  // (U1): sector s = seq - M gets gamma sum_t kappa_t e_{s + first + t}, the errors of the last
  // `taps` samples.
  const int64_t s = seq - M, oldest = s + p_.kernel_first;
  double correction = 0.0;
  for (int64_t t = 0; t < taps; ++t)
    correction += p_.kernel[static_cast<size_t>(t)] * errors_[slot(oldest + t)];
  const size_t learned = sector(s);
  raw_[learned] = table_[learned] + p_.gain * correction;
  const int64_t centre = s - h;
  double sum = 0.0;  // (U2), taps in the order i = -h .. h
  for (int64_t i = -h; i <= h; ++i)
    sum += weights_[static_cast<size_t>(i + h)] * raw_[sector(centre + i)];
  table_[sector(centre)] = sum;
}

void RunoutCompensator::learn(int64_t seq, double error, int64_t skipped) noexcept {
  const int64_t gap = std::min<int64_t>(std::max<int64_t>(skipped, 0), p_.sectors);
  for (int64_t j = seq - gap; j < seq; ++j) step(j, 0.0);
  step(seq, error);
}

RunoutCompensatedLaw::RunoutCompensatedLaw(std::unique_ptr<ControlLaw> inner,
                                           const RunoutCompensationParams& p)
    : inner_(std::move(inner)), compensator_(p) {}

void RunoutCompensatedLaw::reset(double position) {
  inner_->reset(position);
  compensator_.reset();
}

UpdateStatus RunoutCompensatedLaw::update(const ControlInput& in, ControlOutput& out) noexcept {
  const UpdateStatus status = inner_->update(in, out);
  // The feedforward of this revolution, read before the learning rewrites any sector (header).
  const double ff = compensator_.feedforward(in.seq);
  const int n_u = std::clamp(out.n_u, 0, kMaxSubsteps);
  for (int i = 0; i < n_u; ++i) out.u[i] += ff;
  const int n_ahead = std::clamp(out.n_ahead, 0, kMaxAhead);
  for (int h = 0; h < n_ahead; ++h) {
    const double ahead = compensator_.feedforward(in.seq + 1 + h);
    for (int i = 0; i < n_u; ++i) out.u_ahead[h][i] += ahead;
  }
  const double error = in.reference.position - in.measured;
  const bool following = status == UpdateStatus::ok && out.mode == LawMode::follow &&
                         !in.reference.seeking && std::isfinite(error);
  compensator_.learn(in.seq, following ? error : 0.0, in.skipped);
  return status;
}

const ControlLaw& feedback_law(const ControlLaw& law) {
  if (const auto* c = dynamic_cast<const RunoutCompensatedLaw*>(&law)) return c->inner();
  return law;
}

RunoutCompensationParams load_runout_compensation(const Config& c, const ControlLaw& inner,
                                                  const LawContext& ctx, LearningCheck* out_check) {
  if (!c.is_map())
    c.fail(
        "expected a mapping {sectors, learning, gain, filter_half_width, lead_samples, bands_hz}");
  c.expect_only({"sectors", "learning", "gain", "filter_half_width", "lead_samples", "bands_hz"});
  RunoutCompensationParams p;
  p.sectors = static_cast<int>(c.integer("sectors", 1, 100000));
  const bool inverse = c.enumerated("learning", RunoutLearning::lead, runout_learning_names()) ==
                       RunoutLearning::inverse;
  p.gain = c.number("gain", Range::positive());
  p.filter_half_width =
      static_cast<int>(c.integer("filter_half_width", 0, 0, std::max(p.sectors / 4, 0)));
  const int lead =
      static_cast<int>(c.integer("lead_samples", inverse ? p.sectors / 2 : 0, 0, p.sectors / 2));
  if (!inverse && c.has("bands_hz")) c.fail("bands_hz", "only with learning: inverse");
  std::string why_not;
  const auto law_model = linear_law_model(inner, &why_not);
  if (!law_model)
    c.fail("the learning's convergence is checked on the law's linear loop model, and " + why_not);
  // Designed and checked on the nominal plant (LawContext::nominal), the same for every variation
  // case.
  const PlantDesignModel& design = ctx.nominal != nullptr ? *ctx.nominal : ctx.model;
  const LiftedPlant plant = lift_plant(design.discrete, design.info.control_substeps);
  const double T = plant.sample_time_s;
  const int N = p.sectors;
  std::vector<std::complex<double>> ps(static_cast<size_t>(N / 2 + 1));
  for (int n = 0; n <= N / 2; ++n)
    ps[static_cast<size_t>(n)] = process_sensitivity(plant, *law_model, n / (N * T));
  if (!inverse) {
    p.kernel = {1.0};
    p.kernel_first = lead;
  } else {
    // kappa_i = (1/N) sum_{n=0}^{N-1} G_n e^{-j w_n i}, G_n = W_n / PS_n, G_{N-n} = conj(G_n), i =
    // M - N + 1 .. M. The learning bands [lo, hi] [Hz]: the harmonics where the nominal inverse is
    // trusted.
    const Config bands = c.at("bands_hz");
    if (!bands.is_sequence() || bands.size() == 0)
      c.fail("bands_hz", "expected a list of [lo, hi] pairs [Hz]");
    std::vector<std::pair<double, double>> band_list;
    for (size_t b = 0; b < bands.size(); ++b) {
      const Config pair = bands.at(b);
      if (!pair.is_sequence() || pair.size() != 2) pair.fail("expected [lo, hi] [Hz]");
      const double lo = pair.at(0).as_number(Range{0.0, 0.5 / T, false}),
                   hi = pair.at(1).as_number(Range{0.0, 0.5 / T, false});
      if (!(lo < hi))
        pair.fail("expected lo < hi, got [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
      band_list.emplace_back(lo, hi);
    }
    std::vector<std::complex<double>> G(static_cast<size_t>(N / 2 + 1), 0.0);
    for (int n = 1; n <= N / 2; ++n) {
      const double f = n / (N * T);
      bool in_band = false;
      for (const auto& [lo, hi] : band_list)
        in_band = in_band || (f >= lo * (1.0 - 1e-12) && f <= hi * (1.0 + 1e-12));
      if (!in_band) continue;
      const std::complex<double> g = 1.0 / ps[static_cast<size_t>(n)];
      if (!std::isfinite(std::abs(g)))
        c.fail("bands_hz", "the loop's process sensitivity is 0 at harmonic " + std::to_string(n));
      G[static_cast<size_t>(n)] = (2 * n == N) ? std::complex<double>(g.real(), 0.0) : g;
    }
    p.kernel_first = lead - N + 1;
    p.kernel.assign(static_cast<size_t>(N), 0.0);
    for (int t = 0; t < N; ++t) {
      const double i = p.kernel_first + t;
      double sum = G[0].real();
      for (int n = 1; n <= N / 2; ++n) {
        const double part = std::real(G[static_cast<size_t>(n)] *
                                      std::polar(1.0, -2.0 * std::numbers::pi * n * i / N));
        sum += (2 * n == N) ? part : 2.0 * part;
      }
      p.kernel[static_cast<size_t>(t)] = sum / N;
    }
  }
  const LearningCheck check = check_learning(p, [&](int n) { return ps[static_cast<size_t>(n)]; });
  if (out_check != nullptr) *out_check = check;
  if (!check.converges()) {
    const int n = check.worst_harmonic;
    c.fail("gain", "the learning does not converge: |Q| |1 - gain e^{j w m} PS| = " +
                       std::to_string(check.worst_rho) + " >= 1 at harmonic " + std::to_string(n) +
                       " (" + std::to_string(n / (p.sectors * T)) +
                       " Hz) of the loop's process sensitivity PS on the design model; lower the "
                       "gain, change " +
                       "lead_samples or widen filter_half_width");
  }
  return p;
}

}  // namespace hddservo::controller
