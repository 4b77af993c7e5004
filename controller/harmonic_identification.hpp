#pragma once
// Run-out learning with the drive's own process sensitivity, identified online per harmonic
// (docs/runout_compensation.md, "Identified harmonics").
//
// Where the cases' resonances move the phase of the process sensitivity PS (u_ff -> y) by more
// than 90 degrees against the nominal loop, no fixed learning filter converges on every drive. So
// on the harmonics n of `identified_bands_hz` each drive learns its own PS_n from the table's
// effect on its PES, and learns with the inverse of that estimate: adaptive feedforward
// cancellation per harmonic (Bodson, Sacks and Khosla, IEEE TAC 39(9), 1994; its equivalence to an
// internal model: Guo and Bodson, Int. J. Adapt. Control Signal Process. 24, 2010) with the plant's
// response identified next to an unknown periodic disturbance (the disturbance as an unknown offset
// of the fit, as in Goodzeit and Phan, J. Guid. Control Dyn. 23(2), 2000).
//
// Per identified harmonic n (w_n = 2 pi n / N, 1 <= n < N / 2) the feedforward is
//   u_s = 2 Re(A_n e^{j w_n s})  [input unit],  s the sector,
// A_n constant over a revolution j (A_{n,j}). The PES harmonic of revolution j is
//   E_{n,j} = (1 / N) sum_{s=0..N-1} e_{jN+s} e^{-j w_n s}  [output unit]
// and, in steady state, E_{n,j} = E0_n - PS_n A_{n,j} + v_{n,j}: E0_n the run-out's harmonic
// without feedforward, v the NRRO's harmonic in that revolution. A_{n,j} is fixed before the
// revolution's NRRO, so the least-squares fit of E on x = -A with an unknown offset E0 is
// unbiased (a difference fit, dE / dA, is not: dA_j is computed from v_j). With weights
// lambda^{J-j} (lambda = 1: every revolution weighs the same):
//   S0 = sum 1, Sx = sum x, Sxx = sum |x|^2, SE = sum E, SEx = sum E conj(x)
//   C = SEx - SE conj(Sx) / S0,  V = Sxx - |Sx|^2 / S0
//   PS_hat = (C + mu PS_nom) / (V + mu),  mu = (epsilon / |PS_nom|)^2  [input unit^2]
// the prior: the nominal counts as one revolution of excitation that moved the PES harmonic by
// epsilon [output unit] (identification_prior_pes),
// then |PS_hat| >= phi |PS_nom| (phi = kMinimumRatio: a step g E / PS_hat stays bounded when the
// fit is still noise), and the learning
//   A_{n,j+1} = A_{n,j} + g E_{n,j} / PS_hat_{n,j}.
// Convergence: E_{j+1} - E* = (1 - g PS / PS_hat) (E_j - E*) per harmonic, and for 0 < g <= 1
//   |1 - g PS / PS_hat| <= (1 - g) + g |1 - PS / PS_hat| < 1  whenever |1 - PS / PS_hat| < 1,
// i.e. the estimate's relative error (PS_hat - PS) / PS_hat must stay below 1 in magnitude; the
// fixed point is A* = E0 / PS (E* = 0), whatever the estimate. Before any data (V = 0) PS_hat is
// the nominal; the first learning step then excites the harmonic by g |E0| / |PS_nom|, which is
// what the fit needs, so a harmonic whose nominal phase is wrong by more than 90 degrees moves the
// wrong way for one revolution only.
//
// A revolution in which some sample had no PES or must not teach (a gap, a seek) is dropped whole:
// no fit data, no learning step (its E is not the harmonic of a revolution at constant A).
//
// The arithmetic is one template for L lanes (one drive per lane; [harmonic][lane] arrays), so the
// compensator (L = 1) and the fast IEEJ batch (experiments/ieej_batch.cpp, L = 32) compute the
// same numbers per lane. Work per sample: 2 H multiply-adds for the feedforward, 2 H for the
// harmonic's accumulation (H identified harmonics); once a revolution about 40 H operations for
// the fit and the step. Everything is allocated at construction.
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <vector>

namespace hddservo::controller {

struct HarmonicIdentificationParams {
  int sectors = 0;                              // N
  std::vector<int> harmonics;                   // n, 1 <= n < N / 2, increasing
  std::vector<std::complex<double>> nominal;    // PS_nom at each harmonic [output / input unit]
  double gain = 0.5;                            // g, 0 < g <= 1
  double prior_pes = 0.0;                       // epsilon [output unit] (header)
  double forgetting = 1.0;                      // lambda, 0 < lambda <= 1
  static constexpr double kMinimumRatio = 0.1;  // phi
  bool enabled() const { return !harmonics.empty(); }
};

template <int L>
class HarmonicLearner {
 public:
  HarmonicLearner() = default;
  explicit HarmonicLearner(const HarmonicIdentificationParams& p)
      : p_(p),
        H_(static_cast<int>(p.harmonics.size())),
        cos_(static_cast<size_t>(p.sectors)),
        sin_(static_cast<size_t>(p.sectors)),
        a_re_(size()),
        a_im_(size()),
        acc_re_(size()),
        acc_im_(size()),
        sx_re_(size()),
        sx_im_(size()),
        sxx_(size()),
        se_re_(size()),
        se_im_(size()),
        sex_re_(size()),
        sex_im_(size()),
        ps_re_(size()),
        ps_im_(size()),
        mu_(p.harmonics.size()) {
    const int N = p.sectors;
    for (size_t h = 0; h < mu_.size(); ++h) {
      const double e = p.prior_pes / std::abs(p.nominal[h]);
      mu_[h] = e * e;  // mu = (epsilon / |PS_nom|)^2
    }
    for (int m = 0; m < N; ++m) {
      // cos / sin of 2 pi m / N; the angle of harmonic n at sector s is index (n s) mod N, exact.
      const double w = 2.0 * 3.14159265358979323846 * m / N;
      cos_[static_cast<size_t>(m)] = std::cos(w);
      sin_[static_cast<size_t>(m)] = std::sin(w);
    }
    reset();
  }

  void reset() {
    for (auto* v : {&a_re_, &a_im_, &acc_re_, &acc_im_, &sx_re_, &sx_im_, &sxx_, &se_re_, &se_im_,
                    &sex_re_, &sex_im_})
      for (double& x : *v) x = 0.0;
    for (int h = 0; h < H_; ++h)
      for (int l = 0; l < L; ++l) {
        ps_re_[at(h, l)] = p_.nominal[static_cast<size_t>(h)].real();
        ps_im_[at(h, l)] = p_.nominal[static_cast<size_t>(h)].imag();
      }
    s0_ = 0.0;
    complete_ = false;  // the first revolution may start mid-way and holds the start's transient
  }

  bool enabled() const { return H_ > 0; }

  // out[l] += sum_n 2 Re(A_n e^{j w_n s}) for sector s (0 .. N - 1).
  void add_feedforward(int sector, double* out) const noexcept {
    for (int h = 0; h < H_; ++h) {
      const size_t m = angle(h, sector);
      const double c = 2.0 * cos_[m], s = 2.0 * sin_[m];
      const double* ar = &a_re_[at(h, 0)];
      const double* ai = &a_im_[at(h, 0)];
      for (int l = 0; l < L; ++l) out[l] += c * ar[l] - s * ai[l];
    }
  }

  // The PES e[l] of sector s; `teaches` false: the revolution is dropped (header). At the last
  // sector the revolution's fit and learning step run.
  void learn(int sector, const double* e, bool teaches) noexcept {
    if (!teaches) complete_ = false;
    for (int h = 0; h < H_; ++h) {
      const size_t m = angle(h, sector);
      const double c = cos_[m], s = sin_[m];
      double* re = &acc_re_[at(h, 0)];
      double* im = &acc_im_[at(h, 0)];
      for (int l = 0; l < L; ++l) re[l] += e[l] * c, im[l] -= e[l] * s;
    }
    if (sector == p_.sectors - 1) finish_revolution();
  }

  // A gap of samples without PES at `sector` (one call per missing sample): drops the revolution.
  void skip(int sector) noexcept {
    complete_ = false;
    if (sector == p_.sectors - 1) finish_revolution();
  }

  std::complex<double> amplitude(int h, int lane) const {
    return {a_re_[at(h, lane)], a_im_[at(h, lane)]};
  }
  std::complex<double> estimate(int h, int lane) const {
    return {ps_re_[at(h, lane)], ps_im_[at(h, lane)]};
  }
  const HarmonicIdentificationParams& params() const { return p_; }

 private:
  size_t size() const { return p_.harmonics.size() * static_cast<size_t>(L); }
  static size_t at(int h, int l) { return static_cast<size_t>(h) * L + static_cast<size_t>(l); }
  size_t angle(int h, int sector) const noexcept {
    return static_cast<size_t>(
        (static_cast<int64_t>(p_.harmonics[static_cast<size_t>(h)]) * sector) % p_.sectors);
  }

  void finish_revolution() noexcept {
    const bool use = complete_;
    complete_ = true;
    const double lambda = p_.forgetting, inv_n = 1.0 / p_.sectors;
    if (use) s0_ = lambda * s0_ + 1.0;
    for (int h = 0; h < H_; ++h) {
      const double mu = mu_[static_cast<size_t>(h)];
      const double nr = p_.nominal[static_cast<size_t>(h)].real(),
                   ni = p_.nominal[static_cast<size_t>(h)].imag();
      const double floor = HarmonicIdentificationParams::kMinimumRatio * std::hypot(nr, ni);
      for (int l = 0; l < L; ++l) {
        const size_t i = at(h, l);
        const double er = acc_re_[i] * inv_n, ei = acc_im_[i] * inv_n;
        acc_re_[i] = 0.0, acc_im_[i] = 0.0;
        if (!use) continue;
        // The fit's sums with x = -A (header).
        const double xr = -a_re_[i], xi = -a_im_[i];
        sx_re_[i] = lambda * sx_re_[i] + xr;
        sx_im_[i] = lambda * sx_im_[i] + xi;
        sxx_[i] = lambda * sxx_[i] + (xr * xr + xi * xi);
        se_re_[i] = lambda * se_re_[i] + er;
        se_im_[i] = lambda * se_im_[i] + ei;
        sex_re_[i] = lambda * sex_re_[i] + (er * xr + ei * xi);  // E conj(x)
        sex_im_[i] = lambda * sex_im_[i] + (ei * xr - er * xi);
        // C = SEx - SE conj(Sx) / S0, V = Sxx - |Sx|^2 / S0.
        const double cr = sex_re_[i] - (se_re_[i] * sx_re_[i] + se_im_[i] * sx_im_[i]) / s0_;
        const double ci = sex_im_[i] - (se_im_[i] * sx_re_[i] - se_re_[i] * sx_im_[i]) / s0_;
        const double v =
            std::max(sxx_[i] - (sx_re_[i] * sx_re_[i] + sx_im_[i] * sx_im_[i]) / s0_, 0.0);
        double pr = (cr + mu * nr) / (v + mu), pi = (ci + mu * ni) / (v + mu);
        const double magnitude = std::hypot(pr, pi);
        if (!(magnitude >= floor)) {
          // Keep the phase, raise the magnitude to phi |PS_nom| (the nominal's phase if 0 or NaN).
          if (magnitude > 0.0 && std::isfinite(magnitude))
            pr *= floor / magnitude, pi *= floor / magnitude;
          else
            pr = HarmonicIdentificationParams::kMinimumRatio * nr,
            pi = HarmonicIdentificationParams::kMinimumRatio * ni;
        }
        ps_re_[i] = pr, ps_im_[i] = pi;
        // A += g E / PS_hat, E / P = E conj(P) / |P|^2.
        const double d = p_.gain / (pr * pr + pi * pi);
        a_re_[i] += d * (er * pr + ei * pi);
        a_im_[i] += d * (ei * pr - er * pi);
      }
    }
  }

  HarmonicIdentificationParams p_;
  int H_ = 0;
  std::vector<double> cos_, sin_;
  std::vector<double> a_re_, a_im_, acc_re_, acc_im_, sx_re_, sx_im_, sxx_, se_re_, se_im_, sex_re_,
      sex_im_, ps_re_, ps_im_;
  std::vector<double> mu_;  // the prior weight per harmonic [input unit^2]
  double s0_ = 0.0;
  bool complete_ = true;
};

}  // namespace hddservo::controller
