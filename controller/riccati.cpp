#include "controller/riccati.hpp"

#include <algorithm>
#include <stdexcept>

namespace hddservo::controller {

Eigen::MatrixXd dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                     double R) {
  Eigen::MatrixXd P = Q;
  for (int it = 0; it < 200000; ++it) {
    const Eigen::MatrixXd BtP = B.transpose() * P;
    const double s = R + (BtP * B)(0, 0);
    const Eigen::MatrixXd next =
        A.transpose() * P * A - (A.transpose() * P * B) * (BtP * A) / s + Q;
    const double change = (next - P).norm();
    P = next;
    if (change <= 1e-13 * std::max(1.0, P.norm())) return P;
  }
  throw std::invalid_argument("the Riccati iteration did not converge (check the weights)");
}

}  // namespace hddservo::controller
