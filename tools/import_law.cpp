#include "tools/import_law.hpp"

#include <matio.h>

#include <cmath>
#include <cstdio>
#include <memory>

namespace hddservo::tools {
namespace {

struct MatClose {
  void operator()(mat_t* m) const { Mat_Close(m); }
};
struct VarFree {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using MatFile = std::unique_ptr<mat_t, MatClose>;
using MatVar = std::unique_ptr<matvar_t, VarFree>;

// A real double matrix (column-major, as MATLAB stores it) into Eigen; `what` names it in errors.
Eigen::MatrixXd to_matrix(const matvar_t* v, const std::string& file, const std::string& what) {
  if (v->class_type != MAT_C_DOUBLE || v->data_type != MAT_T_DOUBLE || v->isComplex)
    throw ImportError(file + ": " + what + ": expected a real, full double matrix");
  if (v->rank != 2)
    throw ImportError(file + ": " + what + ": expected a 2-D matrix, got rank " +
                      std::to_string(v->rank));
  const Eigen::Index rows = static_cast<Eigen::Index>(v->dims[0]),
                     cols = static_cast<Eigen::Index>(v->dims[1]);
  Eigen::MatrixXd m(rows, cols);
  if (rows * cols > 0) {
    if (v->data == nullptr) throw ImportError(file + ": " + what + ": no data");
    m = Eigen::Map<const Eigen::MatrixXd>(static_cast<const double*>(v->data), rows, cols);
  }
  if (!m.allFinite())
    throw ImportError(file + ": " + what + ": expected finite numbers (it holds a NaN or Inf)");
  return m;
}

std::string dims(const Eigen::MatrixXd& m) {
  return std::to_string(m.rows()) + " x " + std::to_string(m.cols());
}

}  // namespace

ImportedLaw read_mat_law(const std::string& path, const std::string& var) {
  MatFile mat(Mat_Open(path.c_str(), MAT_ACC_RDONLY));
  if (!mat) throw ImportError(path + ": cannot open as a MATLAB .mat file (v5, v7 or v7.3)");
  ImportedLaw law;
  law.file = path;
  const char* names[] = {"A", "B", "C", "D", "Ts"};
  Eigen::MatrixXd parts[5];
  MatVar whole;
  if (!var.empty()) whole.reset(Mat_VarRead(mat.get(), var.c_str()));
  if (whole && whole->class_type == MAT_C_STRUCT) {
    law.where = "struct " + var;
    for (int i = 0; i < 5; ++i) {
      const matvar_t* f = Mat_VarGetStructFieldByName(whole.get(), names[i], 0);
      if (f == nullptr)
        throw ImportError(path + ": struct " + var + " has no field " + names[i] +
                          " (expected fields A, B, C, D, Ts)");
      parts[i] = to_matrix(f, path, var + "." + names[i]);
    }
  } else if (whole) {
    throw ImportError(path + ": variable " + var +
                      " is not a struct with fields A, B, C, D, Ts (for plain variables give their "
                      "prefix: --var K for K_A or KA)");
  } else {
    // Plain variables: NAME_X, then NAMEX (a prefix), or X alone without --var.
    std::vector<std::string> prefixes =
        var.empty() ? std::vector<std::string>{""} : std::vector<std::string>{var + "_", var};
    std::string found_prefix;
    bool found = false;
    for (const std::string& p : prefixes) {
      MatVar probe(Mat_VarReadInfo(mat.get(), (p + "A").c_str()));
      if (probe) {
        found_prefix = p;
        found = true;
        break;
      }
    }
    if (!found) {
      if (var.empty())
        throw ImportError(
            path +
            ": no variable A (expected A, B, C, D, Ts, or --var NAME for a struct or a prefix)");
      throw ImportError(path + ": no variable " + var +
                        " (a struct with fields A, B, C, D, Ts) and no " + var + "_A or " + var +
                        "A (plain variables with that prefix)");
    }
    law.where = "variables " + found_prefix + "A, " + found_prefix + "B, " + found_prefix + "C, " +
                found_prefix + "D, " + found_prefix + "Ts";
    for (int i = 0; i < 5; ++i) {
      const std::string name = found_prefix + names[i];
      MatVar v(Mat_VarRead(mat.get(), name.c_str()));
      if (!v)
        throw ImportError(path + ": no variable " + name + " (found " + found_prefix +
                          "A; expected all of " + law.where.substr(10) + ")");
      parts[i] = to_matrix(v.get(), path, name);
    }
  }
  law.A = parts[0];
  law.B = parts[1];
  law.C = parts[2];
  law.D = parts[3];
  const std::string in = path + " (" + law.where + "): ";
  if (law.A.rows() < 1 || law.A.rows() != law.A.cols())
    throw ImportError(in + "A: expected a square n x n matrix, n >= 1, got " + dims(law.A));
  const Eigen::Index n = law.A.rows();
  if (law.B.rows() != n || law.B.cols() < 1)
    throw ImportError(in + "B: expected " + std::to_string(n) +
                      " x m (one row per state of A), got " + dims(law.B));
  if (law.C.cols() != n || law.C.rows() < 1)
    throw ImportError(in + "C: expected p x " + std::to_string(n) +
                      " (one column per state of A), got " + dims(law.C));
  if (law.D.rows() != law.C.rows() || law.D.cols() != law.B.cols())
    throw ImportError(in + "D: expected " + std::to_string(law.C.rows()) + " x " +
                      std::to_string(law.B.cols()) + " (C's rows by B's columns), got " +
                      dims(law.D));
  if (parts[4].size() != 1)
    throw ImportError(in + "Ts: expected a scalar sample time [s], got " + dims(parts[4]));
  law.Ts = parts[4](0, 0);
  if (law.Ts == 0.0)
    throw ImportError(in +
                      "Ts = 0: a continuous system; discretize it at the plant's sample time first "
                      "(MATLAB/Octave c2d, "
                      "scipy.signal.cont2discrete)");
  if (!(law.Ts > 0.0))
    throw ImportError(in + "Ts: expected a positive sample time [s], got " +
                      std::to_string(law.Ts));
  return law;
}

std::string law_yaml(const ImportedLaw& law, const std::vector<std::string>& inputs_given,
                     bool allow_unstable) {
  std::vector<std::string> inputs = inputs_given;
  if (inputs.empty()) {
    if (law.B.cols() != 1)
      throw ImportError(law.file + ": B has " + std::to_string(law.B.cols()) +
                        " columns: name its inputs in order with --inputs (of error, reference, "
                        "measurement, feedforward)");
    inputs = {"error"};
  }
  if (static_cast<Eigen::Index>(inputs.size()) != law.B.cols())
    throw ImportError(law.file + ": --inputs names " + std::to_string(inputs.size()) +
                      " signals, B has " + std::to_string(law.B.cols()) + " columns");
  for (const std::string& s : inputs)
    if (s != "error" && s != "reference" && s != "measurement" && s != "feedforward")
      throw ImportError("--inputs: \"" + s +
                        "\" is not one of error, reference, measurement, feedforward");
  auto number = [](double v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return std::string(buf);
  };
  auto matrix = [&](const Eigen::MatrixXd& m) {
    std::string s = "[";
    for (Eigen::Index i = 0; i < m.rows(); ++i) {
      s += i ? ",\n    [" : "[";
      for (Eigen::Index j = 0; j < m.cols(); ++j) s += (j ? ", " : "") + number(m(i, j));
      s += "]";
    }
    return s + "]";
  };
  std::string in = "[";
  for (size_t i = 0; i < inputs.size(); ++i) in += (i ? ", " : "") + inputs[i];
  in += "]";
  std::string y =
      "# A discrete state-space controller imported by `servo import-law` "
      "(controller/state_space.hpp):\n"
      "#   x_{k+1} = A x_k + B w_k,  u_k = C x_k + D w_k  at Ts_s, w = the signals of `inputs`, u "
      "in the plant's input unit.\n";
  y += "law: state_space\n";
  y += "source: \"" + law.file + ", " + law.where + "\"\n";
  y += "Ts_s: " + number(law.Ts) + "\n";
  y += "inputs: " + in + "\n";
  if (allow_unstable) y += "allow_unstable: true\n";
  y += "A: " + matrix(law.A) + "\n";
  y += "B: " + matrix(law.B) + "\n";
  y += "C: " + matrix(law.C) + "\n";
  y += "D: " + matrix(law.D) + "\n";
  return y;
}

}  // namespace hddservo::tools
