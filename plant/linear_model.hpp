#pragma once
// A plant that is linear between the amplifier and the head: the double integrator, the IEEJ
// benchmark's modal model, the CNF paper's 4th-order VCM and Shim & Morris's VCM with back-EMF are
// all of this kind. The continuous model is discretized exactly once at configure time (ZOH at
// T/n_u, input delay folded into the state); advance() is then n_u steps of x <- A x + B (u + d).
#include "plant/model.hpp"

namespace hddservo::plant {

// The continuous model (common/plant_design.hpp: ContinuousPlantDesign) plus what the emulator
// needs.
struct LinearPlantSpec : ContinuousPlantDesign {
  PlantInfo info;
  // State the head rests in at a position p: x = rest_direction * p (a unit-gain position mode);
  // all-zero rows mean the model has no rigid-body mode (then reset() only clears the state).
  Eigen::VectorXd rest_direction;
};

class LinearPlantModel final : public PlantModel {
 public:
  explicit LinearPlantModel(LinearPlantSpec spec);

  const PlantInfo& info() const override { return spec_.info; }
  void reset(double position) override;
  void advance(const double* u, const double* input_disturbance, int n_u) noexcept override;
  double position() const noexcept override { return discrete_.C.dot(x_); }
  double velocity() const noexcept override { return velocity_row_.dot(x_); }
  double current() const noexcept override {
    return current_row_.dot(x_) + spec_.current_feedthrough * last_u_;
  }
  void strike(double position, double restitution) noexcept override;
  DiscreteStateSpace linear_model() const override { return discrete_; }
  PlantDesignModel design_model() const override {
    return {spec_.info, discrete_, ContinuousPlantDesign(spec_)};
  }

  const LinearPlantSpec& spec() const { return spec_; }

 private:
  LinearPlantSpec spec_;
  DiscreteStateSpace discrete_;  // one sub-sample, T / n_u
  RowVec velocity_row_;          // on the discrete (delay-augmented) state
  RowVec current_row_;
  // State directions that change position alone and velocity alone (the least-norm solutions of
  // [C; velocity_row] d = [1; 0] and [0; 1]), for strike(); zero when the model has no velocity
  // row.
  Vec position_direction_, velocity_direction_;
  Vec x_;
  Vec scratch_;
  double last_u_ = 0.0;
};

}  // namespace hddservo::plant
