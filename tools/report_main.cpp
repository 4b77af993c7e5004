// hddservo_report: `servo report DIR` -- writes DIR/report.html, one self-contained page (inline
// SVG and CSS, nothing fetched) from what the run directory holds: summary.json (required),
// trace.csv, scenario.yaml, machine.json (report/report.hpp). Works on the output of launch, sim
// and replay.
#include <CLI/CLI.hpp>
#include <iostream>

#include "common/log.hpp"
#include "report/report.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Write the run report (DIR/report.html) of a launch, sim or replay directory"};
  std::string dir;
  app.add_option("dir", dir, "run directory (holds summary.json)")
      ->required()
      ->check(CLI::ExistingDirectory);
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "log level")
      ->check(CLI::IsMember(hddservo::log::level_names()));
  CLI11_PARSE(app, argc, argv);
  hddservo::log::setup("report", log_level);
  try {
    spdlog::info("wrote {}", hddservo::report::write_report(dir));
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("servo report: {}", e.what());
    return 2;
  }
}
