// hddservo_reproduce_ieej --out DIR [--repo DIR] [--duration S] [--phase-sets N] [--jobs N]
// [--no-v2]: the IEEJ NSS HDD benchmark scored as its authors score it (example1/evperf.m): NRPE
// 3-sigma, RPEpp and total 3-sigma over the 30 plant variations for the benchmark's example
// controller and every law that tracks on ieej_v1.
#include <CLI/CLI.hpp>
#include <iostream>
#include <optional>
#include <string>

#include "experiments/ieej_experiment.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "IEEJ benchmark score table (evperf.m): 30 cases, example controller and every ieej_v1 law"};
  std::string out = "out/reproduce_ieej", repo = ".";
  std::optional<double> duration;
  hddservo::experiments::IeejExperimentOptions options;
  app.add_option("--out", out, "output folder: reproduce_ieej.json and SVG plots");
  app.add_option("--repo", repo, "the checkout holding config/")->check(CLI::ExistingDirectory);
  app.add_option("--duration", duration,
                 "seconds per case (default: the scenario's 1001 revolutions)")
      ->check(CLI::PositiveNumber);
  app.add_option("--phase-sets", options.phase_sets,
                 "random RRO phase sets for the spread (0: skip)")
      ->check(CLI::Range(0, 1000));
  app.add_option("--jobs", options.threads,
                 "threads for the cases of the laws run case by case (SMC, FSSMC, 2-DOF); the "
                 "numbers do not change")
      ->check(CLI::Range(1, 64));
  bool no_v2 = false;
  app.add_flag("--no-v2", no_v2, "score on ieej_v1 only (skip the Ver.2 plant's 54 cases)");
  CLI11_PARSE(app, argc, argv);
  options.plant_v2 = !no_v2;
  options.duration_s = duration;
  try {
    hddservo::experiments::run_ieej_experiment(repo, out, std::cout, options);
  } catch (const std::exception& e) {
    std::cerr << "hddservo_reproduce_ieej: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
