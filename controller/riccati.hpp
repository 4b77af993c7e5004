#pragma once
// The steady discrete algebraic Riccati equation, for the laws' LQR gains and Kalman predictors
// (configure time only: it allocates).
#include <Eigen/Dense>

namespace hddservo::controller {

// Steady solution of P = A'PA - A'PB (R + B'PB)^{-1} B'PA + Q (one input, R > 0) by iteration from
// P = Q (converges for (A, B) stabilizable and (A, Q^1/2) detectable); throws std::invalid_argument
// if it does not.
Eigen::MatrixXd dare(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                     double R);

}  // namespace hddservo::controller
