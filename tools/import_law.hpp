#pragma once
// `servo import-law FILE.mat [--var NAME] [--out LAW.yaml]`: a discrete state-space controller
// saved from MATLAB, Octave or Python (MATLAB v5 / v7 and v7.3 HDF5 files, read with matio) into a
// `law: state_space` file (controller/state_space.hpp). Where the matrices are found, for --var
// NAME:
//   - a struct variable NAME with fields A, B, C, D, Ts (MATLAB: S = struct('A', sys.A, ..., 'Ts',
//   sys.Ts);
//     an `ss` object itself is a class object no reader but MATLAB's can open);
//   - else plain variables NAME_A, .., NAME_Ts, or NAMEA, .., NAMETs (a prefix);
//   - without --var: plain variables A, B, C, D, Ts.
// Checked (ImportError, the file and the variable named): every matrix present, real double,
// finite; A n x n, B n x m, C p x n, D p x m; Ts a positive scalar (Ts = 0 is a continuous system:
// discretize first). Entries are written with 17 significant digits, so the law file reads back the
// very doubles of the file.
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Dense>

namespace hddservo::tools {

class ImportError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ImportedLaw {
  Eigen::MatrixXd A, B, C, D;
  double Ts = 0.0;          // [s]
  std::string file, where;  // where: "struct K" or "variables K_A, K_B, K_C, K_D, K_Ts"
};

ImportedLaw read_mat_law(const std::string& path, const std::string& var);

// The law file; `inputs` names B's columns (one of error, reference, measurement, feedforward
// each), default [error] for one column.
std::string law_yaml(const ImportedLaw& law, const std::vector<std::string>& inputs,
                     bool allow_unstable);

}  // namespace hddservo::tools
