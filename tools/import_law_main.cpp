// servo import-law FILE.mat [--var NAME] [--out LAW.yaml] [--inputs S,..] [--allow-unstable]:
// tools/import_law.hpp.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <fstream>
#include <iostream>

#include "tools/import_law.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "Import a discrete state-space controller from a MATLAB .mat file (v5, v7, v7.3) as a law: "
      "state_space file"};
  std::string file, var, out;
  std::vector<std::string> inputs;
  bool allow_unstable = false;
  app.add_option("file", file, "the .mat file")->required();
  app.add_option(
      "--var", var,
      "a struct with fields A, B, C, D, Ts, or the prefix of plain variables (NAME_A or NAMEA); "
      "none: plain A, B, C, D, Ts");
  app.add_option("--out", out, "the law file to write (default: standard output)");
  app.add_option("--inputs", inputs,
                 "B's columns in order: error, reference, measurement, feedforward (default error)")
      ->delimiter(',');
  app.add_flag("--allow-unstable", allow_unstable,
               "write allow_unstable: true (a design with an integrator)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  try {
    const hddservo::tools::ImportedLaw law = hddservo::tools::read_mat_law(file, var);
    const std::string yaml = hddservo::tools::law_yaml(law, inputs, allow_unstable);
    if (out.empty()) {
      std::cout << yaml;
    } else {
      std::ofstream f(out);
      f << yaml;
      if (!f) {
        std::fprintf(stderr, "import-law: cannot write %s\n", out.c_str());
        return 2;
      }
      std::fprintf(
          stderr, "import-law: %s (%s): %ld states, %ld inputs, %ld outputs, Ts = %.9g s -> %s\n",
          file.c_str(), law.where.c_str(), static_cast<long>(law.A.rows()),
          static_cast<long>(law.B.cols()), static_cast<long>(law.C.rows()), law.Ts, out.c_str());
    }
  } catch (const hddservo::tools::ImportError& e) {
    std::fprintf(stderr, "import-law: %s\n", e.what());
    return 2;
  }
  return 0;
}
