#pragma once
// What a control law or a reference generator may know of the plant, fixed at configuration time:
// the plant's facts (sample time, units, limits, stroke) and its linear design model. It is a copy,
// never a handle on the running emulator, so no law can read the plant's true state at run time
// (docs/architecture.md: a law never reads the plant's truth). The plant library builds it from its
// model (plant::design_model); laws and planners take it through their configure step.
#include <optional>
#include <string>

#include <Eigen/Dense>

#include "common/linalg.hpp"

namespace hddservo {

struct PlantInfo {
  std::string name;                   // e.g. "double_integrator", "ieej_v1"
  std::string input_unit = "A";       // "A" (current-driven) or "V" (voltage-driven)
  std::string output_unit = "track";  // "track" or "um"
  double sample_time_s = 0.0;         // T: position sampling period [s]
  int control_substeps = 1;  // n_u: control updates per sample (ieej_v1 multirate: 2, Tu = T/2)
  double input_limit = 0.0;  // |u| <= input_limit after the amplifier [A or V]; 0: no limit
  double last_track =
      1e9;  // outermost reachable position [output unit]; seeks beyond it are refused
};

// The continuous model a linear plant is built from: x' = A x + B u(t - input_delay), position = C
// x.
struct ContinuousPlantDesign {
  ContinuousStateSpace continuous;   // input [input unit] -> position [output unit]
  Eigen::RowVectorXd velocity_row;   // velocity = velocity_row * x [output unit / s] (empty: none)
  Eigen::RowVectorXd current_row;    // coil current = current_row * x + current_feedthrough * u [A]
  double current_feedthrough = 0.0;  // 1 for current-driven models
  double input_delay_s = 0.0;        // pure delay between the amplifier command and the plant [s]
};

struct PlantDesignModel {
  PlantInfo info;
  // One sub-sample (T / n_u), input to true position, delay folded into the state; no saturation.
  DiscreteStateSpace discrete;
  std::optional<ContinuousPlantDesign> linear;  // present for the linear models (all of today's)
};

// Acceleration constant of a plant whose low-frequency behaviour is a rigid body a / s^2, measured
// on its discrete linear model: a = |G(e^{jwT})| |e^{jwT} - 1|^2 / T^2 at w = 2 pi fs / 1e4 (there
// the resonances, the delay and the ZOH change it by far less than 1e-6) [output unit / s^2 per
// input unit]. Throws std::invalid_argument if the response is not a double integrator's (|G| w^2
// changes by more than 1 % between w and 2 w). Used by the laws designed on a rigid body (PTOS,
// CNF, 2-DOF) and the shim profile on a current-driven plant.
double measured_acceleration_constant(const DiscreteStateSpace& sub_sample_model);
inline double measured_acceleration_constant(const PlantDesignModel& m) {
  return measured_acceleration_constant(m.discrete);
}

}  // namespace hddservo
