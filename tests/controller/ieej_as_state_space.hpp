#pragma once
// The IEEJ benchmark's example law (config/controllers/ieej_baseline.yaml: followdemo.m's PID-like
// C(z) and its four notch sections at Tu = Ts / 2) written as ONE discrete state-space realization
// at Ts, computed here from the law file's own numbers and independently of
// controller/state_space.* and of the loop model:
//   C(z) = num(z) / den(z)        controllable canonical form (common/discretize: realize), at Ts,
//   e -> c N = N_4 N_3 N_2 N_1           the sections in the file's order (v passes N_1 first), in
//   series at Tu:
//     x_i' = a_i x_i + b_i v_{i-1},  v_i = c_i x_i + d_i v_{i-1}  ->  one (A_n, B_n, C_n, D_n),
//     block triangular
//   lifted to Ts with c_k held over the two sub-samples, state [x_c; x_n], input e_k, outputs
//   u_{k,0}, u_{k,1}:
//     c = C_c x_c + D_c e,        u_0 = C_n x_n + D_n c,     x_n1 = A_n x_n + B_n c,
//     u_1 = C_n x_n1 + D_n c,     x_n' = A_n x_n1 + B_n c,   x_c' = A_c x_c + B_c e.
#include <cstdio>
#include <string>

#include <Eigen/Dense>

#include "common/config.hpp"
#include "common/discretize.hpp"

namespace hddservo::test {

struct LiftedLaw {
  Eigen::MatrixXd A, B, C, D;  // n x n, n x 1, 2 x n, 2 x 1
};

inline LiftedLaw ieej_example_lifted(const Config& law, double Ts) {
  TransferFunction tf{law.numbers("numerator"), law.numbers("denominator")};
  const DiscreteStateSpace k = realize(tf, Ts);
  const int nc = k.order();
  // The notch sections, cascaded by hand.
  const Config list = law.at("notches");
  int nn = 0;
  for (size_t i = 0; i < list.size(); ++i) nn += static_cast<int>(list.at(i).at("a").size());
  Eigen::MatrixXd An = Eigen::MatrixXd::Zero(nn, nn);
  Eigen::VectorXd Bn = Eigen::VectorXd::Zero(nn);
  Eigen::RowVectorXd Cn = Eigen::RowVectorXd::Zero(nn);
  double Dn = 1.0;
  int at = 0;
  for (size_t s = 0; s < list.size(); ++s) {
    const Config sec = list.at(s);
    const int o = static_cast<int>(sec.at("a").size());
    Eigen::MatrixXd a(o, o);
    for (int i = 0; i < o; ++i)
      for (int j = 0; j < o; ++j) a(i, j) = sec.at("a").at(i).at(j).as_number();
    const std::vector<double> b = sec.numbers("b"), c = sec.numbers("c");
    const double d = sec.number("d");
    // The section's input is the chain so far, v = Cn x + Dn u: its state rows gain b Cn, its input
    // b Dn; the chain's output becomes c x_s + d (Cn x + Dn u).
    for (int i = 0; i < o; ++i) {
      An.row(at + i).head(at) = b[i] * Cn.head(at);
      for (int j = 0; j < o; ++j) An(at + i, at + j) = a(i, j);
      Bn(at + i) = b[i] * Dn;
    }
    Eigen::RowVectorXd next = Eigen::RowVectorXd::Zero(nn);
    next.head(at) = d * Cn.head(at);
    for (int j = 0; j < o; ++j) next(at + j) = c[j];
    Cn = next;
    Dn = d * Dn;
    at += o;
  }
  const int n = nc + nn;
  LiftedLaw l;
  l.A = Eigen::MatrixXd::Zero(n, n);
  l.B = Eigen::MatrixXd::Zero(n, 1);
  l.C = Eigen::MatrixXd::Zero(2, n);
  l.D = Eigen::MatrixXd::Zero(2, 1);
  // c = Rc [x_c; x_n] + dc e
  Eigen::RowVectorXd Rc = Eigen::RowVectorXd::Zero(n);
  Rc.head(nc) = Eigen::RowVectorXd(k.C);
  const double dc = k.D;
  Eigen::MatrixXd Xn = Eigen::MatrixXd::Zero(nn, n);  // x_n = Xn z + xe e
  Xn.rightCols(nn) = Eigen::MatrixXd::Identity(nn, nn);
  Eigen::VectorXd xe = Eigen::VectorXd::Zero(nn);
  for (int i = 0; i < 2; ++i) {
    l.C.row(i) = Cn * Xn + Dn * Rc;
    l.D(i, 0) = Cn.dot(xe) + Dn * dc;
    Xn = An * Xn + Bn * Rc;
    xe = An * xe + Bn * dc;
  }
  l.A.topLeftCorner(nc, nc) = Eigen::MatrixXd(k.A);
  l.B.topRows(nc) = Eigen::VectorXd(k.B);
  l.A.bottomRows(nn) = Xn;
  l.B.bottomRows(nn) = xe;
  return l;
}

inline std::string yaml_matrix(const Eigen::MatrixXd& m) {
  std::string s = "[";
  char buf[40];
  for (int i = 0; i < m.rows(); ++i) {
    s += i ? ", [" : "[";
    for (int j = 0; j < m.cols(); ++j) {
      std::snprintf(buf, sizeof buf, "%s%.17g", j ? ", " : "", m(i, j));
      s += buf;
    }
    s += "]";
  }
  return s + "]";
}

// The law file of `law: state_space` for the lifted realization (the compensator's integrator puts
// a pole at z = 1: allow_unstable).
inline std::string ieej_example_state_space_yaml(const Config& law, double Ts) {
  const LiftedLaw l = ieej_example_lifted(law, Ts);
  char ts[40];
  std::snprintf(ts, sizeof ts, "%.17g", Ts);
  return std::string("law: state_space\nTs_s: ") + ts +
         "\ninputs: [error]\nallow_unstable: true\nA: " + yaml_matrix(l.A) +
         "\nB: " + yaml_matrix(l.B) + "\nC: " + yaml_matrix(l.C) + "\nD: " + yaml_matrix(l.D) +
         "\n";
}

}  // namespace hddservo::test
