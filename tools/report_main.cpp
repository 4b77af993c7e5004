// hddservo_report: `servo report DIR` -- writes DIR/report.html, one self-contained page (inline SVG and
// CSS, nothing fetched) from what the run directory holds: summary.json (required), trace.csv,
// scenario.yaml, machine.json (monitor/report.hpp). Works on the output of launch, sim and replay.
#include <CLI/CLI.hpp>
#include <iostream>

#include "monitor/report.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Write the run report (DIR/report.html) of a launch, sim or replay directory"};
  std::string dir;
  app.add_option("dir", dir, "run directory (holds summary.json)")->required()->check(CLI::ExistingDirectory);
  CLI11_PARSE(app, argc, argv);
  try {
    std::cout << hddservo::monitor::write_report(dir) << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "servo report: " << e.what() << "\n";
    return 2;
  }
}
