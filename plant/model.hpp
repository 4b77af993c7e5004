#pragma once
// The plant-model interface: what the emulator (real-time or lockstep) needs from a head-positioning
// plant. A model is built at configure time from YAML (allocation allowed), then stepped in the loop
// through advance(), which must not allocate, lock, log or throw.
#include <memory>
#include <string>

#include "common/config.hpp"
#include "common/linalg.hpp"

namespace hddservo::plant {

struct PlantInfo {
  std::string name;               // e.g. "double_integrator", "ieej_v1"
  std::string input_unit = "A";   // "A" (current-driven) or "V" (voltage-driven)
  std::string output_unit = "track";  // "track" or "um"
  double sample_time_s = 0.0;     // T: position sampling period [s]
  int control_substeps = 1;       // n_u: control updates per sample (ieej_v1 multirate: 2, Tu = T/2)
  double input_limit = 0.0;       // |u| <= input_limit after the amplifier [A or V]; 0: no limit
  double last_track = 1e9;        // outermost reachable position [output unit]; seeks beyond it are refused
};

class PlantModel {
 public:
  virtual ~PlantModel() = default;
  virtual const PlantInfo& info() const = 0;

  // Put the head at rest at `position` [output unit].
  virtual void reset(double position) = 0;

  // Advance one sample period T. u[0..n_u-1] are the sub-sample inputs, each held for T/n_u
  // (already saturated by the emulator), plus the input-side disturbance for each sub-sample.
  // Real-time safe.
  virtual void advance(const double* u, const double* input_disturbance, int n_u) noexcept = 0;

  // True head position at the current sample, without sensor noise or output disturbances [output unit].
  virtual double position() const noexcept = 0;
  // Head velocity at the current sample [output unit / s].
  virtual double velocity() const noexcept = 0;
  // Coil current at the current sample [A]; equals the input for current-driven models.
  virtual double current() const noexcept = 0;

  // Linear discrete model of one sub-sample (T / n_u) from input to true position, for analysis
  // (frequency responses, closed-loop eigenvalues). Saturation is not part of it.
  virtual DiscreteStateSpace linear_model() const = 0;
};

// Acceleration constant of a plant whose low-frequency behaviour is a rigid body a / s^2, measured on its
// discrete linear model: a = |G(e^{jwT})| |e^{jwT} - 1|^2 / T^2 at w = 2 pi fs / 1e4 (there the resonances,
// the delay and the ZOH change it by far less than 1e-6) [output unit / s^2 per input unit]. Throws
// std::invalid_argument if the response is not a double integrator's (|G| w^2 changes by more than 1 %
// between w and 2 w). Used by the laws designed on a rigid body (PTOS, CNF, 2-DOF) and the shim profile
// on a current-driven plant.
double measured_acceleration_constant(const PlantModel& model);

// Builds the model a plant YAML describes ("model: double_integrator | ieej_v1 | cnf_st31276a | vcm_emf").
// Throws ConfigError naming the file, key and expectation.
std::unique_ptr<PlantModel> make_plant_model(const Config& plant_config);

}  // namespace hddservo::plant
