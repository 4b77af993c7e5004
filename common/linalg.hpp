#pragma once
// Small fixed-capacity linear algebra for the real-time path.
//
// Every vector and matrix a loop touches after start-up has a compile-time upper bound on its size,
// so Eigen stores it inline and never calls the heap, whatever the model order. kMaxOrder bounds
// the state dimension of any plant, estimator or law (the IEEJ benchmark plant with its delay
// states and notch filters is the largest, at about 20).
#include <Eigen/Dense>

namespace hddservo {

inline constexpr int kMaxOrder = 40;

using Vec = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxOrder, 1>;
using RowVec = Eigen::Matrix<double, 1, Eigen::Dynamic, Eigen::RowMajor, 1, kMaxOrder>;
using Mat =
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxOrder, kMaxOrder>;

// x_{k+1} = A x_k + B u_k,  y_k = C x_k + D u_k  (single input, single output).
struct DiscreteStateSpace {
  Mat A;
  Vec B;
  RowVec C;
  double D = 0.0;
  double sample_time_s = 0.0;  // T [s]

  int order() const { return static_cast<int>(A.rows()); }
  // One step of the difference equation; `next` is caller-provided scratch so nothing allocates.
  void step(Vec& x, double u, Vec& next) const {
    next.noalias() = A * x;
    next += B * u;
    x.swap(next);
  }
  double output(const Vec& x, double u) const { return C.dot(x) + D * u; }
};

struct ContinuousStateSpace {
  Eigen::MatrixXd A;
  Eigen::VectorXd B;
  Eigen::RowVectorXd C;
  double D = 0.0;
};

}  // namespace hddservo
