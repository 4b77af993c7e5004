#include "report/report.hpp"

#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "common/plot.hpp"
#include "monitor/pes_metrics.hpp"
#include "monitor/pes_plots.hpp"
#include "monitor/summary.hpp"

namespace hddservo::report {
// The report reads what the monitor's statistics produce (trace, seeks, PES metrics, summary
// schema).
using namespace hddservo::monitor;

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string fmt(double v, int digits = 6) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::optional<std::string> read_text(const fs::path& p) {
  std::ifstream in(p);
  if (!in) return std::nullopt;
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A number from the summary at JSON pointer `key`, shown as value * scale (e.g. 1e-3 for ns -> us),
// marked so the test can find it. Integers at scale 1 are shown exactly; others to 6 significant
// digits.
std::string num(const json& summary, const std::string& key, double scale = 1.0) {
  const json::json_pointer ptr(key);
  const std::string attrs = "class='n' data-key='" + key + "' data-scale='" + fmt(scale, 17) + "'";
  if (!summary.contains(ptr) || summary.at(ptr).is_null())
    return "<span " + attrs + " data-null='1'>&mdash;</span>";
  const json& v = summary.at(ptr);
  if (v.is_boolean()) return "<span " + attrs + ">" + (v.get<bool>() ? "yes" : "no") + "</span>";
  if (!v.is_number()) return "<span " + attrs + ">" + xml_escape(v.dump()) + "</span>";
  if (v.is_number_integer() && scale == 1.0)
    return "<span " + attrs + ">" + std::to_string(v.get<int64_t>()) + "</span>";
  return "<span " + attrs + ">" + fmt(v.get<double>() * scale) + "</span>";
}

std::string str(const json& j, const char* key, const std::string& fallback = "") {
  return j.contains(key) && j[key].is_string() ? j[key].get<std::string>() : fallback;
}

// Inline SVG: the xmlns URL is not needed inside HTML, and the page must carry no URL at all.
std::string inline_svg(const std::string& title, const std::vector<PlotSpec>& panels,
                       const PlotSize& size = {}) {
  std::string svg = svg_panels(title, panels, size);
  const std::string ns = " xmlns='http://www.w3.org/2000/svg'";
  if (const auto at = svg.find(ns); at != std::string::npos) svg.erase(at, ns.size());
  return "<figure>" + svg + "</figure>\n";
}

std::vector<SeekRecord> seek_records(const json& summary) {
  std::vector<SeekRecord> v;
  for (const auto& s : summary.value("seeks", json::array()))
    v.push_back({s.at("id").get<int64_t>(), s.at("start_seq").get<int64_t>(),
                 s.at("from").get<double>(), s.at("target").get<double>()});
  return v;
}

RunInfo info_from_summary(const json& s) {
  RunInfo r;
  r.scenario = str(s, "scenario");
  r.mode = str(s, "mode");
  r.settle_band = s.value("settle_band", 0.1);
  r.settle_window_s = s.value("settle_window_s", 0.02);
  r.output_unit = s.contains("plant") ? str(s["plant"], "output_unit", "track") : "track";
  r.input_unit = s.contains("plant") ? str(s["plant"], "input_unit", "A") : "A";
  return r;
}

std::vector<double> times(size_t n, double T, double scale = 1.0) {
  std::vector<double> t(n);
  for (size_t k = 0; k < n; ++k) t[k] = static_cast<double>(k) * T * scale;
  return t;
}

const char* const kCss = R"(
body{font-family:sans-serif;margin:0 auto;max-width:1240px;padding:0 16px 40px;color:#222;background:#fff}
header{border-bottom:2px solid #444;margin-bottom:8px}
h1{font-size:22px;margin:14px 0 4px}
h2{font-size:18px;border-bottom:1px solid #bbb;padding-bottom:3px;margin-top:28px}
h3{font-size:15px;margin:14px 0 4px}
nav a{margin-right:12px;color:#1f4e8c;text-decoration:none}
table{border-collapse:collapse;margin:6px 0;font-size:13px}
th,td{border:1px solid #ccc;padding:3px 8px;text-align:right}
th{background:#f0f0f0}
td.l,th.l{text-align:left}
.verdict{display:inline-block;font-size:20px;font-weight:bold;padding:6px 16px;border-radius:4px;color:#fff}
.pass{background:#2a7d2a}.fail{background:#b02020}
.ok{color:#2a7d2a;font-weight:bold}.bad{color:#b02020;font-weight:bold}
.note{color:#555;font-size:13px}
.row{display:flex;flex-wrap:wrap;gap:8px}
figure{margin:6px 0}
figure svg{max-width:100%;height:auto;border:1px solid #e4e4e4}
pre{background:#f6f6f6;border:1px solid #ddd;padding:8px;font-size:12px;overflow:auto;max-height:520px}
)";

// ---------------------------------------------------------------- sections

void verdict_section(std::ostream& os, const json& s) {
  const bool passed = s.value("passed", false);
  os << "<section id='verdict'><h2>Verdict</h2>\n<div class='verdict "
     << (passed ? "pass'>PASSED" : "fail'>FAILED") << "</div>\n";
  os << "<table><tr><th "
        "class='l'>criterion</th><th>bound</th><th>measured</th><th>held</th></tr>\n";
  const json crit = s.value("criteria", json::array());
  static const std::map<std::string, std::pair<std::string, double>> shown = {
      {"settle_time_max_s", {"slowest seek settling time [ms]", 1e3}},
      {"pes_3sigma_max",
       {"track-following PES 3&sigma; [" +
            str(s.value("plant", json::object()), "output_unit", "unit") + "]",
        1.0}},
      {"deadline_misses_max", {"deadline misses, worst process", 1.0}},
      {"skipped_samples_fraction_max", {"fraction of the samples the plant skipped", 1.0}},
      {"rt_loop_allocations", {"heap allocations in real-time loops", 1.0}}};
  for (size_t i = 0; i < crit.size(); ++i) {
    const std::string name = crit[i].value("name", "");
    const auto it = shown.find(name);
    const std::string label = it != shown.end() ? it->second.first : xml_escape(name);
    const double scale = it != shown.end() ? it->second.second : 1.0;
    const std::string base = "/criteria/" + std::to_string(i);
    const bool ok = crit[i].value("passed", false);
    os << "<tr><td class='l'>" << label << "</td><td>" << num(s, base + "/bound", scale)
       << "</td><td>" << num(s, base + "/measured", scale) << "</td><td class='"
       << (ok ? "ok'>yes" : "bad'>no") << "</td></tr>\n";
  }
  os << "</table>\n";
  if (crit.empty())
    os << "<p class='note'>summary.json lists no criteria (written by an older version).</p>\n";
  const json failures = s.value("failures", json::array());
  if (!failures.empty()) {
    os << "<h3>Failures</h3><ul>\n";
    for (const auto& f : failures)
      os << "<li>" << xml_escape(f.is_string() ? f.get<std::string>() : f.dump()) << "</li>\n";
    os << "</ul>\n";
  }
  os << "</section>\n";
}

// One latency histogram: log count axis over linear microseconds (cyclictest's picture), with the
// period and the maximum marked.
std::string histogram_svg(const json& h, const std::string& what, double period_us) {
  const double bin_us = h.value("bin_ns", 1000) / 1e3;
  Series bars{"samples", {}, {}, SeriesStyle::impulses};
  double top = 1.0, x_hi = 0.0;
  for (const auto& b : h.value("bins", json::array())) {
    bars.x.push_back((b[0].get<double>() + 0.5) * bin_us);
    bars.y.push_back(b[1].get<double>());
    top = std::max(top, b[1].get<double>());
    x_hi = std::max(x_hi, (b[0].get<double>() + 1.0) * bin_us);
  }
  const double max_us = h.value("max", int64_t{0}) / 1e3;
  const int64_t overflow = h.value("overflow", int64_t{0});
  if (overflow > 0) {  // the overflow count drawn at the exact maximum
    bars.x.push_back(max_us);
    bars.y.push_back(static_cast<double>(overflow));
    top = std::max(top, static_cast<double>(overflow));
  }
  x_hi = std::max({x_hi, max_us, period_us}) * 1.05;
  std::vector<Series> series{bars};
  if (period_us > 0)
    series.push_back({"period " + fmt(period_us, 4) + " us", {period_us}, {}, SeriesStyle::vlines});
  series.push_back({"max " + fmt(max_us, 4) + " us", {max_us}, {}, SeriesStyle::vlines});
  PlotSpec p{what, "[us]", "samples (log)", false, true, series};
  p.x_min = 0.0;
  p.x_max = x_hi > 0 ? x_hi : 1.0;
  p.y_min = 0.5;
  p.y_max = std::pow(10.0, std::ceil(std::log10(top * 1.5)));
  return inline_svg("", {p}, {600.0, 260.0, 150.0});
}

// summary.json's `rate`: the rate the loop achieved beside the two ways a sample can be late, which
// count differently (docs/timing.md, "Controller misses and emulator stalls"): a controller miss
// leaves the rate alone (the world ran on), an emulator stall lowers it (the world waited).
void rate_table(std::ostream& os, const json& s) {
  if (!s.contains("rate") || !s["rate"].is_object()) return;
  os << "<table id='rate'><tr><th>nominal rate [Hz]</th><th>effective rate [Hz]</th><th>effective "
        "/ nominal</th>"
        "<th>samples</th><th>loop wall [s]</th><th>controller misses</th><th>emulator stalls</th>"
        "<th>stall wall [s]</th></tr>\n<tr>";
  for (const char* k :
       {"nominal_hz", "effective_hz", "effective_over_nominal", "loop_samples", "loop_wall_s",
        "control_misses", "emulator_stalls", "emulator_stall_wall_s"})
    os << "<td>" << num(s, std::string("/rate/") + k) << "</td>";
  os << "</tr></table>\n";
}

void timing_section(std::ostream& os, const json& s) {
  os << "<section id='timing'><h2>Real-time loops</h2>\n";
  const json timing = s.value("timing", json::object());
  if (timing.empty()) {
    os << "<p class='note'>No loop timing in this run (mode " << xml_escape(str(s, "mode"))
       << "): a <code>servo sim</code> runs every part in one process, in lockstep, with no clock. "
          "Launch and replay "
          "runs show each process's cycles, misses and latency histograms here.</p></section>\n";
    return;
  }
  rate_table(os, s);
  os << "<p class='note'>Wake latency: wake time minus the time the loop asked for (for the "
        "controller: reception "
        "minus the plant's publication). Exec: one iteration's work. Histograms: 1-bin bars on a "
        "log count axis; a "
        "bar at the maximum holds the overflow count. p-values in &micro;s.</p>\n";
  os << "<table><tr><th class='l'>process</th><th>RT</th><th>period "
        "[&micro;s]</th><th>cycles</th><th>deadline "
        "misses</th>"
        "<th>overruns</th><th>missing inputs</th><th>allocations</th>"
        "<th>wake p50</th><th>p99</th><th>p99.9</th><th>max</th><th>exec "
        "p50</th><th>p99</th><th>p99.9</th><th>max</th></tr>\n";
  for (const auto& [name, t] : timing.items()) {
    const std::string b = "/timing/" + name;
    os << "<tr><td class='l'>" << xml_escape(name) << "</td><td>" << num(s, b + "/realtime")
       << "</td><td>" << num(s, b + "/period_ns", 1e-3) << "</td>";
    for (const char* k : {"cycles", "deadline_misses", "overruns", "missing_inputs", "allocations"})
      os << "<td>" << num(s, b + "/" + k) << "</td>";
    for (const char* h : {"wake_latency_ns", "exec_time_ns"})
      for (const char* q : {"p50", "p99", "p999", "max"})
        os << "<td>" << num(s, b + "/" + h + "/" + q, 1e-3) << "</td>";
    os << "</tr>\n";
  }
  os << "</table>\n";
  for (const auto& [name, t] : timing.items()) {
    const double period_us = t.value("period_ns", int64_t{0}) / 1e3;
    os << "<h3>" << xml_escape(name) << "</h3><div class='row'>\n"
       << histogram_svg(t.value("wake_latency_ns", json::object()), name + " wake latency",
                        period_us)
       << histogram_svg(t.value("exec_time_ns", json::object()), name + " exec time", period_us)
       << "</div>\n";
  }
  if (s.contains("messages")) {
    os << "<h3>Messages received by the monitor</h3><table><tr>";
    for (const auto& [k, v] : s["messages"].items()) os << "<th>" << xml_escape(k) << "</th>";
    os << "</tr><tr>";
    for (const auto& [k, v] : s["messages"].items())
      os << "<td>" << num(s, "/messages/" + k) << "</td>";
    os << "</tr></table>\n";
  }
  os << "</section>\n";
}

void timeline_section(std::ostream& os, const json& s, const std::optional<Trace>& trace) {
  os << "<section id='timeline'><h2>Timeline</h2>\n";
  os << "<p class='note'>Control misses (the plant held its input) " << num(s, "/control_misses")
     << "; samples with no position at the monitor (the plant's overruns, or messages the monitor "
        "lost) "
     << num(s, "/skipped_samples") << ". Thin vertical lines mark seek commands.</p>\n";
  if (!trace || trace->size() == 0) {
    os << "<p class='note'>trace.csv not found: no timeline.</p></section>\n";
    return;
  }
  const Trace& t = *trace;
  const size_t n = t.size();
  const std::vector<double> time = times(n, t.sample_time_s);
  const std::vector<SeekRecord> seeks = seek_records(s);
  const RunInfo info = info_from_summary(s);
  const std::string unit = info.output_unit;
  Series seek_marks{"seek command", {}, {}, SeriesStyle::vlines};
  for (const auto& k : seeks)
    seek_marks.x.push_back(static_cast<double>(k.start_seq) * t.sample_time_s);
  PlotSpec position{
      "position", "time [s]",
      unit,       false,
      false,      {{"measured", time, t.measured}, {"reference", time, t.reference}, seek_marks}};
  // PES where the summary judges it (track-following windows), gaps elsewhere.
  std::vector<double> pes(n, std::nan(""));
  const auto window = static_cast<int64_t>(std::llround(info.settle_window_s / t.sample_time_s));
  for (const PesWindow& w : track_following_windows(t, seeks, info.settle_band, window))
    for (int64_t k = w.begin; k < w.end; ++k)
      pes[static_cast<size_t>(k)] =
          t.measured[static_cast<size_t>(k)] - t.target[static_cast<size_t>(k)];
  PlotSpec pes_panel{"track-following PES (measured - target)", "time [s]", unit, false, false,
                     {{"PES", time, pes}, seek_marks}};
  // Misses and overruns counted per time bin, so thousands of them stay readable.
  const size_t bins = std::min<size_t>(300, n);
  const double bin_s = static_cast<double>(n) * t.sample_time_s / static_cast<double>(bins);
  std::vector<double> centre(bins), misses(bins, 0.0), overruns(bins, 0.0);
  for (size_t b = 0; b < bins; ++b) centre[b] = (static_cast<double>(b) + 0.5) * bin_s;
  auto bin_of = [&](int64_t k) {
    return std::min(bins - 1,
                    static_cast<size_t>(static_cast<double>(k) * t.sample_time_s / bin_s));
  };
  for (size_t k = 0; k < n; ++k)
    if (t.control_missed[k]) misses[bin_of(static_cast<int64_t>(k))] += 1.0;
  for (const auto& run : s.value("skipped_runs", json::array()))
    for (int64_t k = run[0].get<int64_t>();
         k < run[0].get<int64_t>() + run[1].get<int64_t>() && k < static_cast<int64_t>(n); ++k)
      overruns[bin_of(k)] += 1.0;
  PlotSpec counts{"control misses and missing samples per " + fmt(bin_s * 1e3, 3) + " ms",
                  "time [s]",
                  "samples",
                  false,
                  false,
                  {{"control misses", centre, misses, SeriesStyle::impulses},
                   {"no position at monitor", centre, overruns, SeriesStyle::impulses}}};
  counts.y_min = 0.0;
  counts.y_max = std::max(1.0, std::max(*std::max_element(misses.begin(), misses.end()),
                                        *std::max_element(overruns.begin(), overruns.end()))) *
                 1.1;
  for (PlotSpec* p : {&position, &pes_panel, &counts}) {
    p->x_min = 0.0;
    p->x_max = static_cast<double>(n) * t.sample_time_s;
  }
  os << inline_svg("", {position, pes_panel, counts}, {1200.0, 240.0, 170.0}) << "</section>\n";
}

void seeks_section(std::ostream& os, const json& s, const std::optional<Trace>& trace) {
  os << "<section id='seeks'><h2>Seeks</h2>\n";
  const json rows = s.value("seeks", json::array());
  const RunInfo info = info_from_summary(s);
  os << "<p class='note'>Settling: from the seek command until |true position - target| stays "
        "within the band "
     << num(s, "/settle_band") << " " << xml_escape(info.output_unit)
     << " to the end of the window " << num(s, "/settle_window_s", 1e3)
     << " ms (or the next seek). Overshoot: past the target in the direction of motion.</p>\n";
  if (rows.empty()) {
    os << "<p class='note'>No seeks in this run.</p></section>\n";
    return;
  }
  os << "<table><tr><th>id</th><th>start "
        "sample</th><th>from</th><th>target</th><th>length</th><th>settled</th>"
        "<th>settling time [ms]</th><th>overshoot</th><th>peak |u| ["
     << xml_escape(info.input_unit) << "]</th></tr>\n";
  for (size_t i = 0; i < rows.size(); ++i) {
    const std::string b = "/seeks/" + std::to_string(i);
    os << "<tr><td>" << num(s, b + "/id") << "</td><td>" << num(s, b + "/start_seq") << "</td><td>"
       << num(s, b + "/from") << "</td><td>" << num(s, b + "/target") << "</td><td>"
       << num(s, b + "/length") << "</td><td>" << num(s, b + "/settled") << "</td><td>"
       << num(s, b + "/settling_time_s", 1e3) << "</td><td>" << num(s, b + "/overshoot")
       << "</td><td>" << num(s, b + "/peak_abs_u") << "</td></tr>\n";
  }
  os << "</table>\n";
  if (!trace || trace->size() == 0) {
    os << "<p class='note'>trace.csv not found: no seek traces.</p></section>\n";
    return;
  }
  // Error to the target in the direction of motion (positive = past the target), against time since
  // the command, every seek overlaid; the lower panel zooms on the settle band.
  const Trace& t = *trace;
  const std::vector<SeekRecord> seeks = seek_records(s);
  const size_t shown = std::min<size_t>(seeks.size(), 8);
  const double window_ms = info.settle_window_s * 1e3;
  std::vector<Series> full, zoom;
  for (size_t i = 0; i < shown; ++i) {
    const SeekRecord& k = seeks[i];
    const double dir = k.target >= k.from ? 1.0 : -1.0;
    const int64_t end = std::min<int64_t>(
        static_cast<int64_t>(t.size()),
        std::min(i + 1 < seeks.size() ? seeks[i + 1].start_seq : INT64_MAX,
                 k.start_seq + static_cast<int64_t>(
                                   std::llround(1.5 * info.settle_window_s / t.sample_time_s))));
    Series e{"seek " + std::to_string(k.id) + ": " + fmt(k.from) + " -> " + fmt(k.target), {}, {}};
    for (int64_t j = k.start_seq; j < end; ++j) {
      e.x.push_back(static_cast<double>(j - k.start_seq) * t.sample_time_s * 1e3);
      e.y.push_back(dir * (t.true_position[static_cast<size_t>(j)] - k.target));
    }
    full.push_back(e);
    zoom.push_back(e);
  }
  const double band = info.settle_band;
  // Both band edges in one series (one colour), split by a gap.
  zoom.push_back({"+/- settle band",
                  {0.0, 1.5 * window_ms, 0.0, 0.0, 1.5 * window_ms},
                  {band, band, std::nan(""), -band, -band},
                  SeriesStyle::dashed});
  zoom.push_back({"settle window end", {window_ms}, {}, SeriesStyle::vlines});
  PlotSpec a{"position - target, in the direction of motion",
             "time since the seek command [ms]",
             info.output_unit,
             false,
             false,
             full};
  PlotSpec z{"zoom on the settle band",
             "time since the seek command [ms]",
             info.output_unit,
             false,
             false,
             zoom};
  a.x_min = z.x_min = 0.0;
  a.x_max = z.x_max = 1.5 * window_ms;
  z.y_min = -4.0 * band;
  z.y_max = 4.0 * band;
  os << inline_svg("", {a, z}, {1200.0, 300.0, 230.0});
  if (shown < seeks.size())
    os << "<p class='note'>The first " << shown << " of " << seeks.size()
       << " seeks are drawn.</p>\n";
  os << "</section>\n";
}

void pes_section(std::ostream& os, const json& s, const std::optional<Trace>& trace) {
  const RunInfo info = info_from_summary(s);
  const std::string unit = xml_escape(info.output_unit);
  os << "<section id='pes'><h2>Position error (track following)</h2>\n";
  os << "<table><tr><th>samples</th><th>mean [" << unit << "]</th><th>rms [" << unit
     << "]</th><th>total 3&sigma; [" << unit << "]</th>";
  const bool bench = s.contains("pes") && s["pes"].contains("benchmark");
  if (bench)
    os << "<th>total 3&sigma; [% TP]</th><th>NRPE 3&sigma; [% TP]</th><th>RPEpp [% "
          "TP]</th><th>revolutions</th>";
  os << "</tr><tr><td>" << num(s, "/pes/samples") << "</td><td>" << num(s, "/pes/mean")
     << "</td><td>" << num(s, "/pes/rms") << "</td><td>" << num(s, "/pes/total_3sigma") << "</td>";
  if (bench)
    os << "<td>" << num(s, "/pes/total_3sigma_pct_tp") << "</td><td>"
       << num(s, "/pes/nrpe_3sigma_pct_tp") << "</td><td>" << num(s, "/pes/rpe_pp_pct_tp")
       << "</td><td>" << num(s, "/pes/benchmark/revolutions") << "</td>";
  os << "</tr></table>\n";
  if (!bench) os << "<p class='note'>The plant has no servo sectors: no RPE/NRPE split.</p>\n";
  if (!trace || trace->size() == 0) {
    os << "<p class='note'>trace.csv not found: no spectrum.</p></section>\n";
    return;
  }
  const std::vector<double> pes = following_pes(*trace, seek_records(s), info);
  if (const auto f = pes_spectrum_figure(pes, trace->sample_time_s, info.output_unit))
    os << inline_svg(f->title, f->panels, {1200.0, 280.0, 170.0});
  else
    os << "<p class='note'>Fewer than 64 track-following samples: no spectrum.</p>\n";
  if (bench) {
    // The same cut as the summary's benchmark metrics (monitor/summary.cpp): the longest following
    // window from a sector-0 boundary, the first drop_s dropped.
    const json& b = s["pes"]["benchmark"];
    const int64_t first = b.value("first_sample", int64_t{0}),
                  end = b.value("end_sample", int64_t{0});
    const int S = b.value("sectors_per_revolution", 0);
    if (S > 0 && end > first && end <= static_cast<int64_t>(trace->size())) {
      std::vector<double> e;
      for (int64_t k = first; k < end; ++k)
        e.push_back(trace->measured[static_cast<size_t>(k)] -
                    trace->target[static_cast<size_t>(k)]);
      const std::vector<double> rpe =
          repeatable_pes(e, trace->sample_time_s, S, b.value("drop_s", 0.01));
      std::vector<double> sector(rpe.size());
      for (size_t i = 0; i < sector.size(); ++i) sector[i] = static_cast<double>(i);
      PlotSpec p{"repeatable PES over one revolution (mean over " +
                     std::to_string(b.value("revolutions", 0)) + " revolutions)",
                 "servo sector",
                 info.output_unit,
                 false,
                 false,
                 {{"RPE", sector, rpe}}};
      os << inline_svg("", {p}, {1200.0, 260.0, 170.0});
    }
  }
  os << "</section>\n";
}

void events_section(std::ostream& os, const json& s, double T) {
  os << "<section id='events'><h2>Events</h2>\n";
  const json ev = s.value("events", json::array());
  if (ev.empty()) {
    os << "<p class='note'>No events recorded (a sim has none; launch and replay list start-ups, "
          "seeks accepted or "
          "refused, faults and stops).</p></section>\n";
    return;
  }
  os << "<p class='note'>In the order the monitor received them.</p>\n<table><tr><th>#</th><th "
        "class='l'>process</th>"
        "<th class='l'>kind</th><th>sample</th><th>t [s]</th><th class='l'>text</th></tr>\n";
  for (size_t i = 0; i < ev.size(); ++i) {
    const int64_t seq = ev[i].value("seq", int64_t{-1});
    os << "<tr><td>" << i + 1 << "</td><td class='l'>" << xml_escape(str(ev[i], "process"))
       << "</td><td class='l'>" << xml_escape(str(ev[i], "kind")) << "</td><td>"
       << num(s, "/events/" + std::to_string(i) + "/seq") << "</td><td>"
       << (seq >= 0 ? fmt(static_cast<double>(seq) * T) : "") << "</td><td class='l'>"
       << xml_escape(str(ev[i], "text")) << "</td></tr>\n";
  }
  os << "</table></section>\n";
}

void cases_section(std::ostream& os, const json& s) {
  os << "<section id='cases'><h2>Plant variations</h2>\n";
  if (!s.contains("cases")) {
    os << "<p class='note'>One plant (<code>servo sim --cases all</code> adds the IEEJ benchmark's "
          "30 variations "
          "here).</p></section>\n";
    return;
  }
  const std::vector<std::pair<std::string, std::string>> cols = {
      {"total_3sigma_pct_tp", "total 3&sigma; [% TP]"},
      {"nrpe_3sigma_pct_tp", "NRPE 3&sigma; [% TP]"},
      {"rpe_pp_pct_tp", "RPEpp [% TP]"}};
  os << "<table><tr><th>case</th><th class='l'>variation</th>";
  for (const auto& c : cols) os << "<th>" << c.second << "</th>";
  os << "<th>passed</th></tr>\n";
  for (size_t i = 0; i < s["cases"].size(); ++i) {
    const std::string b = "/cases/" + std::to_string(i);
    os << "<tr><td>" << num(s, b + "/case") << "</td><td class='l'>"
       << xml_escape(str(s["cases"][i], "label")) << "</td>";
    for (const auto& c : cols) os << "<td>" << num(s, b + "/" + c.first) << "</td>";
    os << "<td>" << num(s, b + "/passed") << "</td></tr>\n";
  }
  for (const char* agg : {"cases_mean", "cases_worst"}) {
    os << "<tr><th colspan='2' class='l'>" << (std::string(agg) == "cases_mean" ? "mean" : "worst")
       << "</th>";
    for (const auto& c : cols)
      os << "<th>" << num(s, std::string("/") + agg + "/" + c.first) << "</th>";
    os << "<th></th></tr>\n";
  }
  os << "</table></section>\n";
}

void scenario_section(std::ostream& os, const RunDirectory& run) {
  os << "<section id='scenario'><h2>Scenario as run</h2>\n";
  if (run.scenario_yaml)
    os << "<p class='note'>scenario.yaml: every file it named inlined, the overrides applied. "
          "<code>servo sim "
       << xml_escape(run.dir) << "/scenario.yaml</code> runs it again.</p><pre>"
       << xml_escape(*run.scenario_yaml) << "</pre>\n";
  else
    os << "<p class='note'>scenario.yaml not found in the run directory (written by launch and sim "
          "since the report "
          "was added; a replay copies it when it sits next to the log).</p>\n";
  os << "</section>\n";
}

void machine_section(std::ostream& os, const RunDirectory& run) {
  const json& s = run.summary;
  os << "<section id='machine'><h2>Machine</h2>\n<table>";
  if (s.value("timing", json::object()).empty())
    os << "<tr><th class='l'>every loop SCHED_FIFO and mlockall</th><td class='l'>no real-time "
          "loops ("
       << xml_escape(str(s, "mode")) << ")</td></tr>\n";
  else
    os << "<tr><th class='l'>every loop SCHED_FIFO and mlockall</th><td>" << num(s, "/rt")
       << "</td></tr>\n";
  if (run.machine) {
    const json& m = *run.machine;
    for (const auto& [k, v] : m.items())
      os << "<tr><th class='l'>" << xml_escape(k) << "</th><td class='l'>"
         << xml_escape(v.is_string() ? v.get<std::string>() : v.dump()) << "</td></tr>\n";
  } else {
    os << "<tr><td colspan='2' class='note'>machine.json not found in the run "
          "directory.</td></tr>\n";
  }
  os << "</table></section>\n";
}

// A number from loop.json at JSON pointer `key` (relative to the file), marked like num() but with
// class 'nl' so the test checks it against loop.json and `servo loop`
// (tests/scenario/loop_test.cpp).
std::string loop_num(const json& loop, const std::string& key) {
  const json::json_pointer ptr(key);
  const std::string attrs = "class='nl' data-key='" + key + "'";
  if (!loop.contains(ptr) || loop.at(ptr).is_null())
    return "<span " + attrs + " data-null='1'>&mdash;</span>";
  const json& v = loop.at(ptr);
  if (v.is_boolean()) return "<span " + attrs + ">" + (v.get<bool>() ? "yes" : "no") + "</span>";
  if (v.is_number_integer())
    return "<span " + attrs + ">" + std::to_string(v.get<int64_t>()) + "</span>";
  return "<span " + attrs + ">" + fmt(v.get<double>()) + "</span>";
}

void loop_section(std::ostream& os, const std::optional<json>& loop) {
  os << "<section id='loop'><h2>Loop frequency response</h2>\n";
  if (!loop) {
    os << "<p class='note'>loop.json not found (a replay knows no plant model): no loop analysis. "
          "<code>servo loop SCENARIO.yaml</code> computes it.</p></section>\n";
    return;
  }
  const json& j = *loop;
  if (!j.value("linear", false)) {
    os << "<p class='note'>No loop analysis: " << xml_escape(j.value("why_not", std::string()))
       << ".</p></section>\n";
    return;
  }
  os << "<p>Law <b>" << xml_escape(j.value("law", std::string())) << "</b> on plant <b>"
     << xml_escape(j.value("plant", std::string()))
     << "</b>, loop broken at the measurement, at the sample rate (" << loop_num(j, "/substeps")
     << " plant input update(s) per sample, the input delay included). Linear model "
     << xml_escape(j.value("validity", std::string()))
     << ". L is the open loop, S = 1/(1+L) the sensitivity "
     << "(output disturbance to PES), T = L/(1+L) the complementary sensitivity (sensor noise to "
        "position).</p>\n";
  os << "<table><tr><th>closed loop stable</th><th>spectral radius</th><th>crossover [Hz]</th>"
        "<th>phase margin [deg]</th><th>at [Hz]</th><th>gain margin [dB]</th><th>at [Hz]</th>"
        "<th>lower gain margin [dB]</th><th>at [Hz]</th><th>max |S| [dB]</th><th>at [Hz]</th>"
        "<th>max |T| [dB]</th><th>at [Hz]</th></tr><tr>";
  for (const char* k : {"stable", "spectral_radius", "crossover_hz", "gain_crossovers",
                        "phase_margin_deg", "phase_margin_hz", "gain_margin_db", "gain_margin_hz",
                        "lower_gain_margin_db", "lower_gain_margin_hz", "peak_sensitivity_db",
                        "peak_sensitivity_hz", "peak_complementary_db", "peak_complementary_hz"})
    os << "<td>" << loop_num(j, std::string("/margins/") + k) << "</td>";
  os << "</tr></table>\n";
  const std::vector<PlotSpec> panels = loop_panels(j);
  os << inline_svg("", panels, {1200.0, 240.0, 170.0});
  os << "<p class='note'>Read it: the crossover is where |L| falls through 0 dB; the phase margin "
        "is arg L + 180 deg "
        "there; the gain margin is how much the loop gain may grow where arg L = -180 deg (the "
        "lower one, how much it "
        "may shrink). max |S| is the worst amplification of a disturbance (6 dB or less is the "
        "usual aim); below the "
        "crossover |S| &lt; 0 dB says how much the loop rejects.</p></section>\n";
}

}  // namespace

std::vector<PlotSpec> loop_panels(const json& j) {
  const json& c = j.at("curves");
  const auto f = c.at("frequency_hz").get<std::vector<double>>();
  PlotSpec gain{"open loop |L|",
                "frequency [Hz]",
                "dB",
                true,
                false,
                {{"|L|", f, c.at("open_loop_db").get<std::vector<double>>()},
                 {"0 dB", {f.front(), f.back()}, {0.0, 0.0}, SeriesStyle::dashed}}};
  PlotSpec phase{"open loop arg L",
                 "frequency [Hz]",
                 "deg",
                 true,
                 false,
                 {{"arg L", f, c.at("open_loop_deg").get<std::vector<double>>()}}};
  // -180 deg, shifted by the turns the unwrapped phase has made at its crossover (a line to read PM
  // on).
  if (!phase.series[0].y.empty()) {
    const double turns = std::round((phase.series[0].y.front() + 180.0) / 360.0);
    phase.series.push_back({"-180 deg",
                            {f.front(), f.back()},
                            {-180.0 + 360.0 * turns, -180.0 + 360.0 * turns},
                            SeriesStyle::dashed});
  }
  PlotSpec sens{
      "sensitivity |S| and complementary |T|",
      "frequency [Hz]",
      "dB",
      true,
      false,
      {{"|S|", f, c.at("sensitivity_db").get<std::vector<double>>()},
       {"|T|", f, c.at("complementary_db").get<std::vector<double>>(), SeriesStyle::dashed}}};
  for (PlotSpec* p :
       {&gain, &phase, &sens}) {  // the analysed band, f_lo .. Nyquist, not the next decade
    p->x_min = f.front();
    p->x_max = f.back();
  }
  return {gain, phase, sens};
}

Trace read_trace_csv(const std::string& path, double sample_time_s) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read (" + std::strerror(errno) + ")");
  std::string header;
  if (!std::getline(in, header))
    throw std::runtime_error(path + ": empty file, expected a header line");
  std::vector<std::string> names;
  {
    std::istringstream h(header);
    for (std::string c; std::getline(h, c, ',');) names.push_back(c);
  }
  auto column = [&](const std::string& name) {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end())
      throw std::runtime_error(path + ":1: expected a column '" + name + "' in the header");
    return static_cast<size_t>(it - names.begin());
  };
  const size_t c_measured = column("measured"), c_true = column("true_position"),
               c_ref = column("reference"), c_target = column("target"), c_u = column("u"),
               c_applied = column("applied_u"), c_ff = column("feedforward"),
               c_seeking = column("seeking"), c_missed = column("control_missed");
  Trace t;
  t.sample_time_s = sample_time_s;
  std::string line;
  std::vector<double> v(names.size());
  size_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    const char* p = line.c_str();
    for (size_t i = 0; i < names.size(); ++i) {
      char* end = nullptr;
      v[i] = std::strtod(p, &end);
      if (end == p)
        throw std::runtime_error(path + ":" + std::to_string(line_no) + ": column " + names[i] +
                                 ": expected a number");
      p = *end == ',' ? end + 1 : end;
    }
    t.measured.push_back(v[c_measured]);
    t.true_position.push_back(v[c_true]);
    t.reference.push_back(v[c_ref]);
    t.target.push_back(v[c_target]);
    t.u.push_back(v[c_u]);
    t.applied_u.push_back(v[c_applied]);
    t.feedforward.push_back(v[c_ff]);
    t.seeking.push_back(static_cast<int8_t>(v[c_seeking]));
    t.control_missed.push_back(static_cast<int8_t>(v[c_missed]));
  }
  const size_t n = t.measured.size();
  t.velocity.assign(n, 0.0);
  t.output_disturbance.assign(n, 0.0);
  t.mode.assign(n, 0);
  t.saturated.assign(n, 0);
  t.status.assign(n, 0);
  t.seek_id.assign(n, 0);
  return t;
}

RunDirectory read_run_directory(const std::string& dir) {
  RunDirectory r;
  r.dir = dir;
  const fs::path base(dir);
  const fs::path summary_path = base / "summary.json";
  const auto text = read_text(summary_path);
  if (!text)
    throw std::runtime_error(summary_path.string() + ": cannot read (is " + dir +
                             " a run directory?)");
  try {
    r.summary = json::parse(*text);
  } catch (const std::exception& e) {
    throw std::runtime_error(summary_path.string() + ": not valid JSON: " + e.what());
  }
  if (!r.summary.is_object() || !r.summary.contains("sample_time_s") ||
      !r.summary["sample_time_s"].is_number())
    throw std::runtime_error(summary_path.string() +
                             ": sample_time_s: expected a number (not a summary.json?)");
  // Every key the page reads is one of the record's (monitor/summary_record.hpp): a file that is
  // not one is refused here, naming the key, rather than drawn with holes.
  (void)monitor::summary_from_json(r.summary, summary_path.string());
  if (fs::exists(base / "trace.csv"))
    r.trace =
        read_trace_csv((base / "trace.csv").string(), r.summary["sample_time_s"].get<double>());
  r.scenario_yaml = read_text(base / "scenario.yaml");
  if (const auto m = read_text(base / "machine.json")) {
    try {
      r.machine = json::parse(*m);
    } catch (const std::exception& e) {
      throw std::runtime_error((base / "machine.json").string() + ": not valid JSON: " + e.what());
    }
  }
  if (const auto l = read_text(base / "loop.json")) {
    try {
      r.loop = json::parse(*l);
    } catch (const std::exception& e) {
      throw std::runtime_error((base / "loop.json").string() + ": not valid JSON: " + e.what());
    }
    if (r.loop->value("linear", false) &&
        !(r.loop->contains("curves") && r.loop->contains("margins")))
      throw std::runtime_error((base / "loop.json").string() +
                               ": curves, margins: expected both for a linear law");
  }
  return r;
}

std::string render_report(const RunDirectory& run) {
  const json& s = run.summary;
  std::ostringstream os;
  const std::string title =
      "hddservo run report: " + str(s, "scenario") + " (" + str(s, "mode") + ")";
  // The Content-Security-Policy makes the browser refuse any fetch the page might still attempt;
  // the browser test sees a refusal as a console error.
  os << "<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>\n"
        "<meta http-equiv='Content-Security-Policy' content=\"default-src 'none'; style-src "
        "'unsafe-inline'\">\n"
        "<title>"
     << xml_escape(title) << "</title>\n<style>" << kCss << "</style></head><body>\n";
  const json plant = s.value("plant", json::object());
  os << "<header><h1>" << xml_escape(title) << "</h1><p>plant <b>" << xml_escape(str(plant, "name"))
     << "</b>, law <b>" << xml_escape(str(s, "law")) << "</b>, " << num(s, "/samples")
     << " samples of " << num(s, "/sample_time_s", 1e6) << " &micro;s (" << num(s, "/duration_s")
     << " s model time, time scale " << num(s, "/time_scale") << "), digest <code>"
     << xml_escape(str(s, "digest")) << "</code>";
  if (run.machine && run.machine->contains("written_utc"))
    os << ", run at " << xml_escape(str(*run.machine, "written_utc"));
  os << "</p>\n<nav>";
  for (const char* id : kReportSections) os << "<a href='#" << id << "'>" << id << "</a>";
  os << "</nav></header>\n";
  verdict_section(os, s);
  timing_section(os, s);
  timeline_section(os, s, run.trace);
  seeks_section(os, s, run.trace);
  pes_section(os, s, run.trace);
  events_section(os, s, s.value("sample_time_s", 0.0));
  cases_section(os, s);
  scenario_section(os, run);
  loop_section(os, run.loop);
  machine_section(os, run);
  os << "<footer class='note'><p>Written by <code>servo report</code> from " << xml_escape(run.dir)
     << " (summary.json" << (run.trace ? ", trace.csv" : "")
     << (run.scenario_yaml ? ", scenario.yaml" : "") << (run.machine ? ", machine.json" : "")
     << (run.loop ? ", loop.json" : "") << ").</p></footer>\n</body></html>\n";
  return os.str();
}

std::string write_report(const std::string& dir) {
  const std::string html = render_report(read_run_directory(dir));
  const std::string path = (fs::path(dir) / "report.html").string();
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot write (" + std::strerror(errno) + ")");
  errno = 0;
  out << html << std::flush;
  if (!out)
    throw std::runtime_error(path + ": cannot write (" + std::strerror(errno != 0 ? errno : EIO) +
                             ")");
  return path;
}

json machine_info() {
  json m;
  utsname u{};
  if (uname(&u) == 0) {
    m["kernel"] = std::string(u.sysname) + " " + u.release;
    m["kernel_version"] = u.version;
    m["architecture"] = u.machine;
  }
  m["cpus_online"] = sysconf(_SC_NPROCESSORS_ONLN);
  if (const auto info = read_text("/proc/cpuinfo")) {
    const auto at = info->find("model name");
    if (at != std::string::npos) {
      const auto colon = info->find(':', at), eol = info->find('\n', at);
      if (colon != std::string::npos && colon < eol)
        m["cpu_model"] = info->substr(colon + 2, eol - colon - 2);
    }
  }
  const auto rt_flag = read_text("/sys/kernel/realtime");
  m["preempt_rt"] = rt_flag && !rt_flag->empty() && (*rt_flag)[0] == '1';
  for (const char* k : {"sched_rt_runtime_us", "sched_rt_period_us"})
    if (const auto v = read_text(std::string("/proc/sys/kernel/") + k))
      m[k] = std::strtoll(v->c_str(), nullptr, 10);
  char when[32];
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", &tm);
  m["written_utc"] = when;
  return m;
}

}  // namespace hddservo::report
