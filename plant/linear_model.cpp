#include "plant/linear_model.hpp"

#include <cmath>
#include <stdexcept>

#include "common/discretize.hpp"

namespace hddservo::plant {

LinearPlantModel::LinearPlantModel(LinearPlantSpec spec) : spec_(std::move(spec)) {
  const int n_u = spec_.info.control_substeps;
  if (n_u < 1 || n_u > 4) throw std::invalid_argument("control_substeps must be 1..4");
  discrete_ =
      zoh_with_input_delay(spec_.continuous, spec_.info.sample_time_s / n_u, spec_.input_delay_s);
  const int n = static_cast<int>(spec_.continuous.A.rows());
  const int n_aug = discrete_.order();
  velocity_row_ = RowVec::Zero(n_aug);
  current_row_ = RowVec::Zero(n_aug);
  if (spec_.velocity_row.size() == n) velocity_row_.head(n) = spec_.velocity_row;
  if (spec_.current_row.size() == n) current_row_.head(n) = spec_.current_row;
  x_ = Vec::Zero(n_aug);
  scratch_ = Vec::Zero(n_aug);
  position_direction_ = Vec::Zero(n_aug);
  velocity_direction_ = Vec::Zero(n_aug);
  // d = M^T (M M^T)^-1 e: the least-norm state change that moves only what e names.
  Eigen::MatrixXd M(2, n_aug);
  M.row(0) = discrete_.C;
  M.row(1) = velocity_row_;
  const Eigen::Matrix2d MMt = M * M.transpose();
  if (std::abs(MMt.determinant()) > 1e-12 * MMt.squaredNorm()) {
    const Eigen::Matrix2d inv = MMt.inverse();
    position_direction_ = M.transpose() * inv.col(0);
    velocity_direction_ = M.transpose() * inv.col(1);
  } else if (discrete_.C.squaredNorm() > 0.0) {
    position_direction_ = discrete_.C.transpose() / discrete_.C.squaredNorm();
  }
  reset(0.0);
}

void LinearPlantModel::strike(double position, double restitution) noexcept {
  const double v = velocity();
  x_ += position_direction_ * (position - this->position());
  x_ += velocity_direction_ * (-(1.0 + restitution) * v);
}

void LinearPlantModel::reset(double position) {
  const int n = static_cast<int>(spec_.continuous.A.rows());
  x_.setZero();
  if (spec_.rest_direction.size() == n) x_.head(n) = spec_.rest_direction * position;
  last_u_ = 0.0;
}

void LinearPlantModel::advance(const double* u, const double* input_disturbance, int n_u) noexcept {
  for (int i = 0; i < n_u; ++i) {
    last_u_ = u[i] + input_disturbance[i];
    discrete_.step(x_, last_u_, scratch_);
  }
}

}  // namespace hddservo::plant
