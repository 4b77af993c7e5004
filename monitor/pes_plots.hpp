#pragma once
// PES plots for reports (`--plots`): the time trace and the Welch spectrum with its cumulative
// 3-sigma (as the FSSMC paper's Figs. 6-8), SVG through common/plot.hpp. Offline; throws on I/O
// errors.
#include <optional>
#include <string>
#include <vector>

#include "common/plot.hpp"

namespace hddservo::monitor {

// Writes `<dir>/<prefix>_pes_trace.svg` (PES [output unit] vs time [s]) and
// `<dir>/<prefix>_pes_spectrum.svg` (two panels: amplitude spectral density [unit/sqrt(Hz)], log
// scale, and cumulative 3-sigma [unit], both vs frequency [Hz]). The spectrum uses Welch segments
// of min(4096, largest power of 2 <= n) samples (6.4 Hz resolution at 26.4 kHz); with fewer than 64
// samples only the trace is written. `unit` labels the axes ("track", "um"). Returns the paths
// written.
std::vector<std::string> write_pes_plots(const std::string& dir, const std::string& prefix,
                                         const std::vector<double>& pes, double sample_time_s,
                                         const std::string& unit = "track");

// The spectrum figure write_pes_plots writes (title and its two panels), for the run report;
// nullopt with fewer than 64 samples.
struct Figure {
  std::string title;
  std::vector<PlotSpec> panels;
};
std::optional<Figure> pes_spectrum_figure(const std::vector<double>& pes, double sample_time_s,
                                          const std::string& unit);

}  // namespace hddservo::monitor
