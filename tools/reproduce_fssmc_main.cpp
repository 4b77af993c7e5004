// hddservo_reproduce_fssmc --out DIR [--repo DIR]: SMC vs FSSMC (Zheng, Chen & Tomizuka) under the three
// audio-vibration sets on ieej_v1, beside the paper's reductions; spectra, sensitivity, adaptive, variations.
#include <exception>
#include <iostream>
#include <string>

#include "scenario/fssmc_experiment.hpp"

int main(int argc, char** argv) {
  std::string out = "out/reproduce_fssmc", repo = ".";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) {
      out = argv[++i];
    } else if (a == "--repo" && i + 1 < argc) {
      repo = argv[++i];
    } else if (a == "-h" || a == "--help") {
      std::cout << "usage: hddservo_reproduce_fssmc [--out DIR] [--repo DIR]\n"
                   "  SMC vs FSSMC on ieej_v1 under audio vibrations 1-3 (Figs. 6-9), the adaptive FSSMC and the\n"
                   "  30 plant variations; writes DIR/reproduce_fssmc.json and SVG plots. --repo: the checkout holding\n"
                   "  config/ (default: .)\n";
      return 0;
    } else {
      std::cerr << "hddservo_reproduce_fssmc: unknown argument '" << a << "' (try --help)\n";
      return 2;
    }
  }
  try {
    hddservo::scenario::run_fssmc_experiment(repo, out, std::cout);
  } catch (const std::exception& e) {
    std::cerr << "hddservo_reproduce_fssmc: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
