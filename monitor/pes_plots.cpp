#include "monitor/pes_plots.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "common/plot.hpp"
#include "monitor/spectrum.hpp"

namespace hddservo::monitor {

std::vector<std::string> write_pes_plots(const std::string& dir, const std::string& prefix,
                                         const std::vector<double>& pes, double sample_time_s,
                                         const std::string& unit) {
  if (!(sample_time_s > 0.0))
    throw std::invalid_argument("write_pes_plots: sample time must be > 0");
  if (pes.empty()) throw std::invalid_argument("write_pes_plots: no PES samples");
  std::filesystem::create_directories(dir);
  std::vector<std::string> written;

  Series trace{"PES", {}, pes};
  trace.x.resize(pes.size());
  for (size_t k = 0; k < pes.size(); ++k) trace.x[k] = static_cast<double>(k) * sample_time_s;
  double mean = 0.0, var = 0.0;
  for (double v : pes) mean += v;
  mean /= static_cast<double>(pes.size());
  for (double v : pes) var += (v - mean) * (v - mean);
  char trace_title[120];
  std::snprintf(trace_title, sizeof trace_title, "PES time trace: 3-sigma = %.5g %s (%zu samples)",
                3.0 * std::sqrt(var / static_cast<double>(std::max<size_t>(pes.size() - 1, 1))),
                unit.c_str(), pes.size());
  PlotSpec t{trace_title, "time [s]", "PES [" + unit + "]", false, false, {std::move(trace)}};
  const std::string trace_path =
      (std::filesystem::path(dir) / (prefix + "_pes_trace.svg")).string();
  write_svg_plot(trace_path, t);
  written.push_back(trace_path);

  const std::optional<Figure> f = pes_spectrum_figure(pes, sample_time_s, unit);
  if (!f) return written;
  const std::string spectrum_path =
      (std::filesystem::path(dir) / (prefix + "_pes_spectrum.svg")).string();
  write_svg_panels(spectrum_path, f->title, f->panels);
  written.push_back(spectrum_path);
  return written;
}

std::optional<Figure> pes_spectrum_figure(const std::vector<double>& pes, double sample_time_s,
                                          const std::string& unit) {
  if (pes.size() < 64) return std::nullopt;
  int L = 64;
  while (L * 2 <= 4096 && static_cast<size_t>(L) * 2 <= pes.size()) L *= 2;
  const Spectrum s = welch_spectrum(pes, sample_time_s, L);
  // Bin 0 is removed by the segment-mean detrend; start at bin 1.
  Series amp{"PES ASD",
             {s.frequency_hz.begin() + 1, s.frequency_hz.end()},
             {s.amplitude.begin() + 1, s.amplitude.end()}};
  Series cum{"cumulative 3-sigma",
             {s.frequency_hz.begin(), s.frequency_hz.end()},
             {s.cumulative_3sigma.begin(), s.cumulative_3sigma.end()}};
  char title[160];
  std::snprintf(
      title, sizeof title,
      "PES spectrum (Welch, Hann, %d-point segments, df = %.2f Hz, %d averages): 3-sigma = %.5g %s",
      L, s.resolution_hz, s.segments, s.cumulative_3sigma.back(), unit.c_str());
  PlotSpec a{"amplitude spectral density",
             "frequency [Hz]",
             "PES [" + unit + "/sqrt(Hz)]",
             false,
             true,
             {std::move(amp)}};
  PlotSpec c{"cumulative 3-sigma", "frequency [Hz]", "3-sigma [" + unit + "]", false, false,
             {std::move(cum)}};
  return Figure{title, {a, c}};
}

}  // namespace hddservo::monitor
