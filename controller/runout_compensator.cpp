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

RunoutCompensator::RunoutCompensator(const RunoutCompensationParams& p,
                                     const HarmonicIdentificationParams& identification)
    : p_(p),
      table_(static_cast<size_t>(p.sectors), 0.0),
      raw_(static_cast<size_t>(p.sectors), 0.0),
      weights_(static_cast<size_t>(2 * p.filter_half_width + 1)),
      errors_(p.kernel.size(), 0.0),
      harmonics_(identification) {
  const int h = p.filter_half_width;
  const double norm = static_cast<double>(h + 1) * (h + 1);
  for (int i = -h; i <= h; ++i) weights_[static_cast<size_t>(i + h)] = (h + 1 - std::abs(i)) / norm;
}

void RunoutCompensator::reset() {
  std::fill(table_.begin(), table_.end(), 0.0);
  std::fill(raw_.begin(), raw_.end(), 0.0);
  std::fill(errors_.begin(), errors_.end(), 0.0);
  harmonics_.reset();
}

void RunoutCompensator::step(int64_t seq, double error) noexcept {
  const int64_t M = p_.newest(), h = p_.filter_half_width;
  const size_t taps = errors_.size();
  errors_[error_slot(seq)] = error;
  // (U1): sector s = seq - M gets gamma sum_t kappa_t e_{s + first + t}, the errors of the last
  // `taps` samples. The ring holds them from slot(oldest) to its end, then from its start: two
  // contiguous runs, summed in the order t = 0 .. taps - 1 (no index arithmetic per tap).
  const int64_t s = seq - M;
  const size_t first_slot = error_slot(s + p_.kernel_first), wrap = taps - first_slot;
  const double* kappa = p_.kernel.data();
  double correction = 0.0;
  for (size_t t = 0; t < wrap; ++t) correction += kappa[t] * errors_[first_slot + t];
  for (size_t t = wrap; t < taps; ++t) correction += kappa[t] * errors_[t - wrap];
  const size_t learned = sector(s);
  raw_[learned] = table_[learned] + p_.gain * correction;
  const int64_t centre = s - h;
  double sum = 0.0;  // (U2), taps in the order i = -h .. h
  for (int64_t i = -h; i <= h; ++i)
    sum += weights_[static_cast<size_t>(i + h)] * raw_[sector(centre + i)];
  table_[sector(centre)] = sum;
}

void RunoutCompensator::skip(int64_t seq) noexcept {
  // No PES for this sample: it counts as 0 in the (U1) sums that follow, and the sector it would
  // have taught gets no correction (raw = u_ff, what (U1) with no error gives), so the (U2) sums
  // that read it after the gap see its table value. (U2) is not run for its centre: that sector
  // keeps its value of the previous revolution.
  errors_[error_slot(seq)] = 0.0;
  const size_t untaught = sector(seq - p_.newest());
  raw_[untaught] = table_[untaught];
}

void RunoutCompensator::learn(int64_t seq, double error, int64_t skipped, bool teaches) noexcept {
  // Only the gap's last max(N, taps) samples leave a trace: their sectors are all the sectors there
  // are, and the error ring holds no older sample. So a gap of any length is skipped exactly, and
  // the answer after it costs at most 2 max(N, taps) stores on top of its own step (no sums).
  const int64_t reach = std::max<int64_t>(p_.sectors, static_cast<int64_t>(errors_.size()));
  const int64_t gap = std::min<int64_t>(std::max<int64_t>(skipped, 0), reach);
  for (int64_t j = seq - gap; j < seq; ++j) skip(j);
  step(seq, error);
  if (harmonics_.enabled())
    learn_harmonics(seq, error, std::min<int64_t>(gap, p_.sectors), teaches);
}

void RunoutCompensator::learn_harmonics(int64_t seq, double error, int64_t gap,
                                        bool teaches) noexcept {
  // The gap's samples drop their revolution; at most N of them (one revolution boundary).
  for (int64_t j = seq - gap; j < seq; ++j) harmonics_.skip(static_cast<int>(sector(j)));
  harmonics_.learn(static_cast<int>(sector(seq)), &error, teaches);
}

RunoutCompensatedLaw::RunoutCompensatedLaw(std::unique_ptr<ControlLaw> inner,
                                           const RunoutCompensationParams& p,
                                           const HarmonicIdentificationParams& identification)
    : inner_(std::move(inner)), compensator_(p, identification) {}

void RunoutCompensatedLaw::reset(double position) {
  inner_->reset(position);
  compensator_.reset();
}

UpdateStatus RunoutCompensatedLaw::update(const ControlInput& in, ControlOutput& out) noexcept {
  const UpdateStatus status = inner_->update(in, out);
  // The feedforward of this revolution, read before the learning rewrites any sector (header).
  const double ff = compensator_.feedforward(in.seq);
  const int n_u = std::clamp(out.n_u, 0, kMaxSubsteps);
  int n_ahead = std::clamp(out.n_ahead, 0, kMaxAhead);
  // The periods of the plan that get their own sector's feedforward: all of an inner law's own
  // predictions; of the plan made here, all but the last.
  int n_fed = n_ahead;
  if (n_ahead == 0 && in.predictions_wanted && n_u > 0) {
    // A law that plans nothing leaves a late answer's periods to the plant's hold of u_k, which
    // would carry sector k's feedforward into the following sectors' periods: through a run of
    // late answers, a step of up to the table's peak current, held. Planned here instead: the
    // law's own u_k held as the plant would hold it, plus each period's own sector; the last
    // period, which the plant holds past the plan, without feedforward (the table's mean is not
    // learned: DC is left to the law), so a longer run of late answers holds u_k alone, as it
    // would without compensation.
    for (int h = 0; h < kHeldPlan; ++h)
      for (int i = 0; i < n_u; ++i) out.u_ahead[h][i] = out.u[i];
    out.n_ahead = n_ahead = kHeldPlan;
    n_fed = kHeldPlan - 1;
  }
  for (int i = 0; i < n_u; ++i) out.u[i] += ff;
  for (int h = 0; h < n_fed; ++h) {
    const double ahead = compensator_.feedforward(in.seq + 1 + h);
    for (int i = 0; i < n_u; ++i) out.u_ahead[h][i] += ahead;
  }
  const double error = in.reference.position - in.measured;
  const bool following = status == UpdateStatus::ok && out.mode == LawMode::follow &&
                         !in.reference.seeking && std::isfinite(error);
  compensator_.learn(in.seq, following ? error : 0.0, in.skipped, following);
  return status;
}

const ControlLaw& feedback_law(const ControlLaw& law) {
  if (const auto* c = dynamic_cast<const RunoutCompensatedLaw*>(&law)) return c->inner();
  return law;
}

RunoutCompensationParams load_runout_compensation(
    const Config& c, const ControlLaw& inner, const LawContext& ctx, LearningCheck* out_check,
    HarmonicIdentificationParams* out_identification) {
  if (!c.is_map())
    c.fail(
        "expected a mapping {sectors, learning, gain, filter_half_width, lead_samples, bands_hz, "
        "identified_bands_hz, identified_gain, identification_prior_pes, "
        "identification_forgetting}");
  c.expect_only({"sectors", "learning", "gain", "filter_half_width", "lead_samples", "bands_hz",
                 "identified_bands_hz", "identified_gain", "identification_prior_pes",
                 "identification_forgetting"});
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
  for (const char* key : {"identified_bands_hz", "identified_gain", "identification_prior_pes",
                          "identification_forgetting"})
    if (!inverse && c.has(key)) c.fail(key, "only with learning: inverse");
  if (!c.has("identified_bands_hz"))
    for (const char* key :
         {"identified_gain", "identification_prior_pes", "identification_forgetting"})
      if (c.has(key)) c.fail(key, "only with identified_bands_hz");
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
    auto read_bands = [&](const char* key) {
      const Config bands = c.at(key);
      if (!bands.is_sequence() || bands.size() == 0)
        c.fail(key, "expected a list of [lo, hi] pairs [Hz]");
      std::vector<std::pair<double, double>> band_list;
      for (size_t b = 0; b < bands.size(); ++b) {
        const Config pair = bands.at(b);
        if (!pair.is_sequence() || pair.size() != 2) pair.fail("expected [lo, hi] [Hz]");
        const double lo = pair.at(0).as_number(Range{0.0, 0.5 / T, false}),
                     hi = pair.at(1).as_number(Range{0.0, 0.5 / T, false});
        if (!(lo < hi))
          pair.fail("expected lo < hi, got [" + std::to_string(lo) + ", " + std::to_string(hi) +
                    "]");
        band_list.emplace_back(lo, hi);
      }
      return band_list;
    };
    auto in_bands = [&](const std::vector<std::pair<double, double>>& band_list, int n) {
      const double f = n / (N * T);
      bool in_band = false;
      for (const auto& [lo, hi] : band_list)
        in_band = in_band || (f >= lo * (1.0 - 1e-12) && f <= hi * (1.0 + 1e-12));
      return in_band;
    };
    const auto band_list = read_bands("bands_hz");
    if (c.has("identified_bands_hz")) {
      // The harmonics learned with the drive's own PS (controller/harmonic_identification.hpp):
      // 1 <= n < N / 2, none of them in bands_hz.
      const auto identified = read_bands("identified_bands_hz");
      HarmonicIdentificationParams id;
      id.sectors = N;
      id.gain = c.number("identified_gain", 0.5, Range{0.0, 1.0, true});
      id.prior_pes = c.number("identification_prior_pes", Range::positive());
      id.forgetting = c.number("identification_forgetting", 1.0, Range{0.0, 1.0, true});
      for (int n = 1; 2 * n < N; ++n) {
        if (!in_bands(identified, n)) continue;
        if (in_bands(band_list, n))
          c.fail("identified_bands_hz", "harmonic " + std::to_string(n) + " (" +
                                            std::to_string(n / (N * T)) +
                                            " Hz) is also in bands_hz");
        const std::complex<double> g = ps[static_cast<size_t>(n)];
        if (!std::isfinite(std::abs(g)) || std::abs(g) == 0.0)
          c.fail("identified_bands_hz",
                 "the loop's process sensitivity is 0 at harmonic " + std::to_string(n));
        id.harmonics.push_back(n);
        id.nominal.push_back(g);
      }
      if (id.harmonics.empty())
        c.fail("identified_bands_hz", "expected at least one harmonic n, 1 <= n < N / 2");
      if (out_identification != nullptr) *out_identification = id;
    }
    std::vector<std::complex<double>> G(static_cast<size_t>(N / 2 + 1), 0.0);
    for (int n = 1; n <= N / 2; ++n) {
      if (!in_bands(band_list, n)) continue;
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
