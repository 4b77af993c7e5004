#pragma once
// The run report: one self-contained HTML page (inline SVG and CSS; no script, no font, no image or
// style fetched from anywhere) built from what a run directory holds, so `servo report DIR` reads
// the output of `servo launch`, `servo sim` and `servo replay` alike:
//   summary.json   required: verdict, criteria, seeks, PES statistics, timing histograms, events
//   trace.csv      optional: the timeline, seek traces, PES spectrum and RPE (sections say when
//   absent) scenario.yaml  optional: the scenario as run (scenario::write_run_record writes it)
//   machine.json   optional: kernel, CPUs, RT settings of the machine that ran it (machine_info())
//   loop.json      optional: the loop's frequency response and margins (scenario/loop.hpp, `servo
//   loop`);
//                  its numbers are marked <span class="nl" data-key="JSON pointer into loop.json">
// Every number on the page that comes from summary.json is marked
//   <span class="n" data-key="JSON pointer" data-scale="s">value * s</span>
// so a test can check each against the summary (tests/scenario/report_test.cpp). Offline;
// allocates.
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "common/plot.hpp"
#include "monitor/trace.hpp"

namespace hddservo::report {

// The section ids, in page order (the browser test checks each is rendered).
inline constexpr const char* kReportSections[] = {"verdict", "timing", "timeline", "seeks",
                                                  "pes",     "events", "cases",    "scenario",
                                                  "loop",    "machine"};

struct RunDirectory {
  std::string dir;
  nlohmann::json summary;               // summary.json
  std::optional<monitor::Trace> trace;  // trace.csv (sample time from the summary)
  std::optional<std::string> scenario_yaml;
  std::optional<nlohmann::json> machine;
  std::optional<nlohmann::json>
      loop;  // loop.json (scenario/loop.hpp): the loop's frequency response
};

// Reads DIR; throws std::runtime_error naming the file and what is wrong with it.
RunDirectory read_run_directory(const std::string& dir);

// Parses trace.csv as scenario::write_trace_csv writes it (columns found by their header names).
monitor::Trace read_trace_csv(const std::string& path, double sample_time_s);

std::string render_report(const RunDirectory& run);

// The loop section's three panels from loop.json: |L| [dB], arg L [deg] (unwrapped), |S| and |T|
// [dB], all against frequency [Hz] on a log axis. `servo loop` writes the same panels as SVG files.
std::vector<PlotSpec> loop_panels(const nlohmann::json& loop);

// Writes DIR/report.html and returns its path.
std::string write_report(const std::string& dir);

// The machine a run ran on: kernel (uname), online CPUs, CPU model, PREEMPT_RT, RT throttling
// (sched_rt_runtime_us / sched_rt_period_us), the UTC time of writing.
nlohmann::json machine_info();

}  // namespace hddservo::report
