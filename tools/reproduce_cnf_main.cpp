// hddservo_reproduce_cnf --out DIR [--repo DIR]: the CNF paper's Table I beside ours, gains, plots
// and sweeps.
#include <CLI/CLI.hpp>
#include <iostream>
#include <string>

#include "experiments/cnf_experiment.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "PTOS vs CNF (Venkataramanan et al. 2003): Table I, gains, Figs. 4-5, seek-length sweeps"};
  std::string out = "out/reproduce_cnf", repo = ".";
  app.add_option("--out", out, "output folder: reproduce_cnf.json and SVG plots");
  app.add_option("--repo", repo, "the checkout holding config/")->check(CLI::ExistingDirectory);
  CLI11_PARSE(app, argc, argv);
  try {
    hddservo::experiments::run_cnf_experiment(repo, out, std::cout);
  } catch (const std::exception& e) {
    std::cerr << "hddservo_reproduce_cnf: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
