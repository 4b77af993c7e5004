// hddservo_reproduce_fssmc --out DIR [--repo DIR]: SMC vs FSSMC (Zheng, Chen & Tomizuka) under the
// three audio-vibration sets on ieej_v1, beside the paper's reductions; spectra, sensitivity,
// adaptive, variations.
#include <CLI/CLI.hpp>
#include <iostream>
#include <string>

#include "experiments/fssmc_experiment.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "SMC vs FSSMC on ieej_v1 under audio vibrations 1-3 (Figs. 6-9), adaptive FSSMC, 30 plant "
      "variations"};
  std::string out = "out/reproduce_fssmc", repo = ".";
  app.add_option("--out", out, "output folder: reproduce_fssmc.json and SVG plots");
  app.add_option("--repo", repo, "the checkout holding config/")->check(CLI::ExistingDirectory);
  CLI11_PARSE(app, argc, argv);
  try {
    hddservo::experiments::run_fssmc_experiment(repo, out, std::cout);
  } catch (const std::exception& e) {
    std::cerr << "hddservo_reproduce_fssmc: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
