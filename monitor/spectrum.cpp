#include "monitor/spectrum.hpp"

#include <unsupported/Eigen/FFT>

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>
#include <string>

namespace hddservo::monitor {

Spectrum welch_spectrum(const std::vector<double>& x, double sample_time_s, int L) {
  if (!(sample_time_s > 0.0))
    throw std::invalid_argument("welch_spectrum: sample time must be > 0");
  if (L < 4) throw std::invalid_argument("welch_spectrum: segment length must be >= 4");
  if (x.size() < static_cast<size_t>(L))
    throw std::invalid_argument("welch_spectrum: " + std::to_string(x.size()) +
                                " samples, fewer than one segment of " + std::to_string(L));
  const double fs = 1.0 / sample_time_s;
  std::vector<double> w(L);
  double U = 0.0;
  for (int n = 0; n < L; ++n) {
    w[n] = 0.5 - 0.5 * std::cos(2.0 * std::numbers::pi * n / L);
    U += w[n] * w[n];
  }
  const int bins = L / 2 + 1;
  std::vector<double> acc(bins, 0.0), seg(L);
  std::vector<std::complex<double>> X;
  Eigen::FFT<double> fft;
  const size_t hop = static_cast<size_t>(L / 2);
  int segments = 0;
  for (size_t start = 0; start + L <= x.size(); start += hop) {
    double mean = 0.0;
    for (int n = 0; n < L; ++n) mean += x[start + n];
    mean /= L;
    for (int n = 0; n < L; ++n) seg[n] = (x[start + n] - mean) * w[n];
    fft.fwd(X, seg);
    for (int k = 0; k < bins; ++k) acc[k] += std::norm(X[k]);
    ++segments;
  }
  Spectrum s;
  s.resolution_hz = fs / L;
  s.segments = segments;
  s.frequency_hz.resize(bins);
  s.amplitude.resize(bins);
  s.cumulative_3sigma.resize(bins);
  double cum = 0.0;
  for (int k = 0; k < bins; ++k) {
    const bool edge = k == 0 || (L % 2 == 0 && k == L / 2);
    const double P = (edge ? 1.0 : 2.0) * acc[k] / segments / (fs * U);
    cum += P * s.resolution_hz;
    s.frequency_hz[k] = k * s.resolution_hz;
    s.amplitude[k] = std::sqrt(P);
    s.cumulative_3sigma[k] = 3.0 * std::sqrt(cum);
  }
  return s;
}

double band_amplitude(const Spectrum& s, double f_lo, double f_hi) {
  double best = -1.0;
  for (size_t k = 0; k < s.frequency_hz.size(); ++k)
    if (s.frequency_hz[k] >= f_lo && s.frequency_hz[k] <= f_hi)
      best = std::max(best, s.amplitude[k]);
  if (best < 0.0)
    throw std::invalid_argument("band_amplitude: no bin in [" + std::to_string(f_lo) + ", " +
                                std::to_string(f_hi) + "] Hz");
  return best;
}

double band_3sigma(const Spectrum& s, double f_lo, double f_hi) {
  double power = 0.0;
  bool any = false;
  for (size_t k = 0; k < s.frequency_hz.size(); ++k)
    if (s.frequency_hz[k] >= f_lo && s.frequency_hz[k] <= f_hi) {
      power += s.amplitude[k] * s.amplitude[k] * s.resolution_hz;
      any = true;
    }
  if (!any)
    throw std::invalid_argument("band_3sigma: no bin in [" + std::to_string(f_lo) + ", " +
                                std::to_string(f_hi) + "] Hz");
  return 3.0 * std::sqrt(power);
}

std::vector<SpectralPeak> dominant_peaks(const Spectrum& s, int n, double f_min) {
  std::vector<size_t> maxima;
  for (size_t k = 1; k + 1 < s.amplitude.size(); ++k)
    if (s.frequency_hz[k] >= f_min && s.amplitude[k] > s.amplitude[k - 1] &&
        s.amplitude[k] >= s.amplitude[k + 1])
      maxima.push_back(k);
  std::sort(maxima.begin(), maxima.end(),
            [&](size_t a, size_t b) { return s.amplitude[a] > s.amplitude[b]; });
  std::vector<SpectralPeak> out;
  const double df = s.resolution_hz;
  for (size_t k : maxima) {
    if (static_cast<int>(out.size()) >= n) break;
    const double f = s.frequency_hz[k];
    // A maximum within the +-2-bin band of a larger one is part of that peak (a Hann window's main
    // lobe).
    bool separate = true;
    for (const SpectralPeak& p : out)
      separate = separate && std::abs(p.frequency_hz - f) > 2.5 * df;
    if (separate) out.push_back({f, band_3sigma(s, f - 2.0 * df, f + 2.0 * df)});
  }
  return out;
}

}  // namespace hddservo::monitor
