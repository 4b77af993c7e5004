#pragma once
// Line plots written as SVG: Bode plots, PES traces and spectra, seek profiles.
//
// Our own writer rather than gnuplot or matplotlib: reports must come out the same on a machine
// with nothing installed, byte for byte for the same data, and a line plot with axes, ticks, log
// scales and a legend is a page of code. Not used in any real-time path.
#include <optional>
#include <string>
#include <vector>

namespace hddservo {

// How a series is drawn. `impulses` draws a bar from the bottom of the panel to each y (histograms
// on a log count axis, cyclictest style); `vlines` draws a full-height line at each x (events on a
// timeline, a period marker) and ignores y for scaling.
enum class SeriesStyle { line, dashed, impulses, vlines };

struct Series {
  std::string label;
  std::vector<double> x, y;
  SeriesStyle style = SeriesStyle::line;
};

struct PlotSpec {
  std::string title, xlabel, ylabel;
  bool log_x = false, log_y = false;
  std::vector<Series> series;
  // Axis limits; unset: from the data. A log count axis wants y_min = 0.5 so a count of 1 shows.
  std::optional<double> x_min = std::nullopt, x_max = std::nullopt, y_min = std::nullopt,
                        y_max = std::nullopt;
};

// Figure size in SVG user units (pixels at 100 % zoom); `legend_width` is the room right of the
// plot.
struct PlotSize {
  double width = 900.0, panel_height = 300.0, legend_width = 170.0;
};

// `s` as XML/HTML character data or a quoted attribute value: < > & and " as entities.
std::string xml_escape(const std::string& s);

// The SVG text of several panels stacked vertically, for embedding in an HTML page (no XML prolog;
// the root element carries a viewBox so CSS can scale it). Deterministic: same data, same bytes.
std::string svg_panels(const std::string& title, const std::vector<PlotSpec>& panels,
                       const PlotSize& size = {});

// One panel. Throws std::runtime_error naming the file when it cannot be written.
void write_svg_plot(const std::string& path, const PlotSpec& spec);
// Several panels stacked vertically (e.g. position, input, rho against the same time axis).
void write_svg_panels(const std::string& path, const std::string& title,
                      const std::vector<PlotSpec>& panels);

}  // namespace hddservo
