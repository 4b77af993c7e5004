#pragma once
// Line plots written as SVG: Bode plots, PES traces and spectra, seek profiles.
//
// Our own writer rather than gnuplot or matplotlib: reports must come out the same on a machine with
// nothing installed, byte for byte for the same data, and a line plot with axes, ticks, log scales and
// a legend is a page of code. Not used in any real-time path.
#include <string>
#include <vector>

namespace hddservo {

struct Series {
  std::string label;
  std::vector<double> x, y;
};

struct PlotSpec {
  std::string title, xlabel, ylabel;
  bool log_x = false, log_y = false;
  std::vector<Series> series;
};

// One panel. Throws std::runtime_error naming the file when it cannot be written.
void write_svg_plot(const std::string& path, const PlotSpec& spec);
// Several panels stacked vertically (e.g. position, input, rho against the same time axis).
void write_svg_panels(const std::string& path, const std::string& title, const std::vector<PlotSpec>& panels);

}  // namespace hddservo
