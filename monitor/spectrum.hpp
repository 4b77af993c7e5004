#pragma once
// PES spectra as the FSSMC paper plots them (Figs. 6-8): amplitude spectrum and the cumulative
// 3-sigma vs frequency, by Welch's method (Hann window, 50 % overlap).
//
// With L the segment length, fs = 1/T, w[n] = 0.5 - 0.5 cos(2 pi n / L) (periodic Hann), U = sum
// w^2, and X_m[k] the DFT of segment m after removing its mean and windowing (segments start every
// L/2):
//   P[k] = c_k mean_m |X_m[k]|^2 / (fs U),  c_k = 2 except c_0 = c_{L/2} = 1   one-sided PSD
//   [unit^2/Hz] amplitude[k] = sqrt(P[k])                                                  ASD
//   [unit/sqrt(Hz)] cumulative_3sigma[k] = 3 sqrt(sum_{j<=k} P[j] df),  df = fs / L [unit]
// at f_k = k fs / L, k = 0 .. L/2. Parseval: the cumulative 3-sigma at Nyquist is 3 times the
// (Hann-weighted) rms of the mean-removed segments, i.e. 3 std(x) for a stationary signal.
// A sinusoid of amplitude a exactly on a bin shows P = (a^2/2) / ENBW, ENBW = 1.5 fs / L, i.e.
// amplitude = a sqrt(L / (3 fs)); its power lands in the 3 bins of the Hann main lobe.
// Offline analysis: allocates; throws std::invalid_argument when x is shorter than one segment.
#include <vector>

namespace hddservo::monitor {

struct Spectrum {
  std::vector<double> frequency_hz;       // f_k [Hz], 0 .. Nyquist
  std::vector<double> amplitude;          // one-sided amplitude spectral density [unit / sqrt(Hz)]
  std::vector<double> cumulative_3sigma;  // 3 sqrt(integral of the PSD from 0 to f_k) [unit]
  double resolution_hz = 0.0;             // df = fs / L
  int segments = 0;                       // segments averaged
};

Spectrum welch_spectrum(const std::vector<double>& x, double sample_time_s, int segment_length);

// Peak amplitude (ASD) over the bins with f_lo <= f <= f_hi [unit / sqrt(Hz)].
double band_amplitude(const Spectrum& s, double f_lo, double f_hi);

// 3 sqrt(integral of the PSD over f_lo <= f <= f_hi) [unit]: the 3-sigma contributed by a band.
double band_3sigma(const Spectrum& s, double f_lo, double f_hi);

// The n largest local maxima of the ASD at or above f_min [Hz], largest first, each with the
// 3-sigma of the band of +-2 bins around it (band_3sigma): what the PES is made of, for the live
// monitor.
struct SpectralPeak {
  double frequency_hz = 0.0;
  double band_3sigma = 0.0;  // [unit]
};
std::vector<SpectralPeak> dominant_peaks(const Spectrum& s, int n, double f_min);

}  // namespace hddservo::monitor
