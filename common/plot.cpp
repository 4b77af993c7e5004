#include "common/plot.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace hddservo {
namespace {

constexpr double kLeft = 80.0, kTop = 30.0, kBottom = 45.0;
const char* const kColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                "#9467bd", "#8c564b", "#e377c2", "#17becf"};

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

struct Axis {
  double lo = 0, hi = 1;
  bool log = false;
  double map(double v, double p0, double p1) const {
    const double a = log ? std::log10(lo) : lo, b = log ? std::log10(hi) : hi;
    const double t = ((log ? std::log10(v) : v) - a) / (b - a);
    return p0 + t * (p1 - p0);
  }
  std::vector<double> ticks() const {
    std::vector<double> t;
    if (log) {
      for (double d = std::floor(std::log10(lo)); d <= std::ceil(std::log10(hi)); d += 1.0) {
        const double v = std::pow(10.0, d);
        if (v >= lo * 0.999 && v <= hi * 1.001) t.push_back(v);
      }
      return t;
    }
    const double span = hi - lo;
    const double raw = span / 6.0;
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    double step = mag;
    for (double m : {1.0, 2.0, 5.0, 10.0})
      if (raw <= m * mag) {
        step = m * mag;
        break;
      }
    for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * span; v += step)
      t.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
    return t;
  }
};

Axis make_axis(const PlotSpec& spec, bool x_axis) {
  Axis a;
  a.log = x_axis ? spec.log_x : spec.log_y;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& s : spec.series) {
    if (!x_axis && s.style == SeriesStyle::vlines)
      continue;  // vertical lines span whatever y range there is
    for (double v : x_axis ? s.x : s.y) {
      if (!std::isfinite(v) || (a.log && v <= 0.0)) continue;
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  const std::optional<double> fixed_lo = x_axis ? spec.x_min : spec.y_min,
                              fixed_hi = x_axis ? spec.x_max : spec.y_max;
  if (fixed_lo) lo = *fixed_lo;
  if (fixed_hi) hi = *fixed_hi;
  if (!std::isfinite(lo)) lo = a.log ? 1.0 : 0.0, hi = a.log ? 10.0 : 1.0;
  if (hi <= lo) {
    const double pad = a.log ? 0.0 : std::max(std::abs(lo) * 0.1, 1e-12);
    if (a.log)
      hi = lo * 10.0, lo /= 10.0;
    else
      lo -= pad, hi += pad;
  }
  if (a.log) {
    if (!fixed_lo) lo = std::pow(10.0, std::floor(std::log10(lo)));
    if (!fixed_hi) hi = std::pow(10.0, std::ceil(std::log10(hi)));
  } else if (!x_axis && !fixed_lo && !fixed_hi) {
    const double pad = 0.05 * (hi - lo);
    lo -= pad;
    hi += pad;
  }
  a.lo = lo;
  a.hi = hi;
  return a;
}

void panel(std::ostream& os, const PlotSpec& spec, double y0, const PlotSize& size) {
  const Axis ax = make_axis(spec, true), ay = make_axis(spec, false);
  const double px0 = kLeft, px1 = size.width - size.legend_width,
               py0 = y0 + size.panel_height - kBottom, py1 = y0 + kTop;
  os << "<text x='" << (px0 + px1) / 2 << "' y='" << y0 + 18
     << "' text-anchor='middle' font-weight='bold'>" << xml_escape(spec.title) << "</text>\n";
  os << "<rect x='" << px0 << "' y='" << py1 << "' width='" << px1 - px0 << "' height='"
     << py0 - py1 << "' fill='none' stroke='#000'/>\n";
  for (double t : ax.ticks()) {
    const double x = ax.map(t, px0, px1);
    os << "<line x1='" << x << "' y1='" << py1 << "' x2='" << x << "' y2='" << py0
       << "' stroke='#ddd'/>"
       << "<text x='" << x << "' y='" << py0 + 15 << "' text-anchor='middle' font-size='11'>"
       << num(t) << "</text>\n";
  }
  for (double t : ay.ticks()) {
    const double y = ay.map(t, py0, py1);
    os << "<line x1='" << px0 << "' y1='" << y << "' x2='" << px1 << "' y2='" << y
       << "' stroke='#ddd'/>"
       << "<text x='" << px0 - 5 << "' y='" << y + 4 << "' text-anchor='end' font-size='11'>"
       << num(t) << "</text>\n";
  }
  os << "<text x='" << (px0 + px1) / 2 << "' y='" << py0 + 35
     << "' text-anchor='middle' font-size='12'>" << xml_escape(spec.xlabel) << "</text>\n";
  os << "<text transform='translate(" << 18 << "," << (py0 + py1) / 2
     << ") rotate(-90)' text-anchor='middle' font-size='12'>" << xml_escape(spec.ylabel)
     << "</text>\n";
  for (size_t i = 0; i < spec.series.size(); ++i) {
    const Series& s = spec.series[i];
    const char* colour = kColours[i % (sizeof kColours / sizeof kColours[0])];
    const size_t n = std::min(s.x.size(), s.y.size());
    if (s.style == SeriesStyle::impulses || s.style == SeriesStyle::vlines) {
      // One path of vertical strokes: a bar per finite point inside the axes.
      os << "<path fill='none' stroke='" << colour << "' stroke-width='"
         << (s.style == SeriesStyle::vlines ? 1.0 : 1.5) << "' d='";
      const size_t m = s.style == SeriesStyle::vlines ? s.x.size() : n;
      for (size_t k = 0; k < m; ++k) {
        const double xv = s.x[k];
        if (!std::isfinite(xv) || xv < ax.lo || xv > ax.hi || (ax.log && xv <= 0)) continue;
        double top = py1;
        if (s.style == SeriesStyle::impulses) {
          const double yv = s.y[k];
          if (!std::isfinite(yv) || yv <= ay.lo) continue;
          top = ay.map(std::min(yv, ay.hi), py0, py1);
        }
        const std::string xs = num(ax.map(xv, px0, px1));
        os << "M" << xs << "," << num(py0) << "V" << num(top);
      }
      os << "'/>\n";
    } else {
      // A non-finite y (or an x outside the axis) ends a segment: gaps in a trace stay gaps.
      std::vector<std::string> segments(1);
      auto point = [&](size_t k) {
        const double xv = s.x[k], yv = s.y[k];
        if (!std::isfinite(xv) || !std::isfinite(yv) || xv < ax.lo || xv > ax.hi ||
            (ax.log && xv <= 0) || (ay.log && yv <= 0)) {
          if (!segments.back().empty()) segments.emplace_back();
          return;
        }
        segments.back() += num(ax.map(xv, px0, px1)) + "," +
                           num(ay.map(std::clamp(yv, ay.lo, ay.hi), py0, py1)) + " ";
      };
      // Long traces are decimated to min/max pairs per pixel column so the file stays small and
      // peaks survive.
      const size_t columns = static_cast<size_t>(px1 - px0) * 2;
      if (n > 4 * columns && !ax.log) {
        const size_t per = n / columns + 1;
        for (size_t c = 0; c * per < n; ++c) {
          size_t lo = c * per, hi = std::min(n, lo + per), imin = lo, imax = lo;
          bool gap = false;
          for (size_t k = lo; k < hi; ++k) {
            if (!std::isfinite(s.y[k]))
              gap = true;
            else if (!std::isfinite(s.y[imin]) || s.y[k] < s.y[imin])
              imin = k;
            if (std::isfinite(s.y[k]) && (!std::isfinite(s.y[imax]) || s.y[k] > s.y[imax]))
              imax = k;
          }
          for (size_t k : {std::min(imin, imax), std::max(imin, imax)}) point(k);
          if (gap && !segments.back().empty()) segments.emplace_back();
        }
      } else {
        for (size_t k = 0; k < n; ++k) point(k);
      }
      for (const std::string& pts : segments)
        if (!pts.empty())
          os << "<polyline fill='none' stroke='" << colour << "' stroke-width='1.2'"
             << (s.style == SeriesStyle::dashed ? " stroke-dasharray='5,3'" : "") << " points='"
             << pts << "'/>\n";
    }
    const double ly = py1 + 15 + 16 * static_cast<double>(i);
    os << "<line x1='" << px1 + 10 << "' y1='" << ly << "' x2='" << px1 + 30 << "' y2='" << ly
       << "' stroke='" << colour << "' stroke-width='2'/><text x='" << px1 + 35 << "' y='" << ly + 4
       << "' font-size='11'>" << xml_escape(s.label) << "</text>\n";
  }
}

void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  if (!out)
    throw std::runtime_error(path + ": cannot write the plot (" + std::strerror(errno) + ")");
  out << text;
  if (!out) throw std::runtime_error(path + ": write failed");
}

}  // namespace

std::string xml_escape(const std::string& s) {
  std::string r;
  r.reserve(s.size());
  for (char c : s) {
    if (c == '<')
      r += "&lt;";
    else if (c == '>')
      r += "&gt;";
    else if (c == '&')
      r += "&amp;";
    else if (c == '"')
      r += "&quot;";
    else
      r += c;
  }
  return r;
}

std::string svg_panels(const std::string& title, const std::vector<PlotSpec>& panels,
                       const PlotSize& size) {
  std::ostringstream os;
  const double top = title.empty() ? 0.0 : 30.0;
  const double height = top + size.panel_height * static_cast<double>(panels.size());
  os << "<svg xmlns='http://www.w3.org/2000/svg' width='" << size.width << "' height='" << height
     << "' viewBox='0 0 " << size.width << " " << height
     << "' font-family='sans-serif'>\n<rect width='100%' height='100%' fill='white'/>\n";
  if (!title.empty())
    os << "<text x='" << size.width / 2
       << "' y='20' text-anchor='middle' font-size='15' font-weight='bold'>" << xml_escape(title)
       << "</text>\n";
  for (size_t i = 0; i < panels.size(); ++i)
    panel(os, panels[i], top + size.panel_height * static_cast<double>(i), size);
  os << "</svg>\n";
  return os.str();
}

void write_svg_panels(const std::string& path, const std::string& title,
                      const std::vector<PlotSpec>& panels) {
  write_file(path, svg_panels(title, panels));
}

void write_svg_plot(const std::string& path, const PlotSpec& spec) {
  write_svg_panels(path, "", {spec});
}

}  // namespace hddservo
