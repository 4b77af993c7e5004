// hddservo_reproduce_shim: `servo reproduce shim [--out DIR]` -- Shim & Morris's closed-form
// time-optimal seek profiles on vcm_emf; prints our table and writes DIR/reproduce_shim.json and
// the figures. Exit 2 on a usage or configuration error (a scenario that is missing, not a regular
// file, malformed or not a shim seek scenario), named on stderr, with nothing written; 1 if the
// experiment fails on the way.
#include <CLI/CLI.hpp>
#include <iostream>
#include <stdexcept>

#include "common/config.hpp"
#include "experiments/shim_experiment.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Reproduce Shim & Morris (closed-form time-optimal seek profiles)"};
  std::string out_dir = "out/reproduce_shim", scenario = "config/scenarios/shim_seek.yaml";
  app.add_option("--out", out_dir, "output folder");
  // Not CLI::ExistingFile: the scenario loader names what is wrong with the file (missing, a
  // directory, a FIFO, too large) as every other tool does.
  app.add_option("--scenario", scenario, "scenario YAML (vcm_emf plant, shim refgen, two_dof law)");
  bool no_scan = false;
  app.add_flag("--no-scan", no_scan,
               "skip the PTOS and CNF design scans of the across-papers table");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    hddservo::experiments::run_shim_experiment(scenario, out_dir, std::cout, !no_scan);
  } catch (const hddservo::ConfigError& e) {
    std::cerr << "reproduce shim: " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "reproduce shim: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "reproduce shim: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
