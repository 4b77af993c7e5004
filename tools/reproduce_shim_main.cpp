// hddservo_reproduce_shim: `servo reproduce shim [--out DIR]` -- Shim & Morris's closed-form time-optimal
// seek profiles on vcm_emf; prints our table and writes DIR/reproduce_shim.json and the figures.
#include <CLI/CLI.hpp>
#include <iostream>

#include "experiments/shim_experiment.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Reproduce Shim & Morris (closed-form time-optimal seek profiles)"};
  std::string out_dir = "out/reproduce_shim", scenario = "config/scenarios/shim_seek.yaml";
  app.add_option("--out", out_dir, "output folder");
  app.add_option("--scenario", scenario, "scenario YAML (vcm_emf plant, shim refgen, two_dof law)")->check(CLI::ExistingFile);
  bool no_scan = false;
  app.add_flag("--no-scan", no_scan, "skip the PTOS and CNF design scans of the across-papers table");
  CLI11_PARSE(app, argc, argv);
  try {
    hddservo::experiments::run_shim_experiment(scenario, out_dir, std::cout, !no_scan);
  } catch (const std::exception& e) {
    std::cerr << "reproduce shim: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
