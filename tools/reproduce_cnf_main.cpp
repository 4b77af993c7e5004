// hddservo_reproduce_cnf --out DIR [--repo DIR]: the CNF paper's Table I beside ours, gains, plots and sweeps.
#include <cstring>
#include <exception>
#include <iostream>
#include <string>

#include "scenario/cnf_experiment.hpp"

int main(int argc, char** argv) {
  std::string out = "out/reproduce_cnf", repo = ".";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) {
      out = argv[++i];
    } else if (a == "--repo" && i + 1 < argc) {
      repo = argv[++i];
    } else if (a == "-h" || a == "--help") {
      std::cout << "usage: hddservo_reproduce_cnf [--out DIR] [--repo DIR]\n"
                   "  PTOS vs CNF (Venkataramanan et al. 2003): Table I, gains, Figs. 4-5, seek-length sweeps;\n"
                   "  writes DIR/reproduce_cnf.json and SVG plots. --repo: the checkout holding config/ (default: .)\n";
      return 0;
    } else {
      std::cerr << "hddservo_reproduce_cnf: unknown argument '" << a << "' (try --help)\n";
      return 2;
    }
  }
  try {
    hddservo::scenario::run_cnf_experiment(repo, out, std::cout);
  } catch (const std::exception& e) {
    std::cerr << "hddservo_reproduce_cnf: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
