#pragma once
// The plant-model interface: what the emulator (real-time or lockstep) needs from a
// head-positioning plant. A model is built at configure time from YAML (allocation allowed), then
// stepped in the loop through advance(), which must not allocate, lock, log or throw.
#include <memory>
#include <string>

#include "common/config.hpp"
#include "common/linalg.hpp"
#include "common/plant_design.hpp"

namespace hddservo::plant {

using hddservo::PlantInfo;  // common/plant_design.hpp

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

  // True head position at the current sample, without sensor noise or output disturbances [output
  // unit].
  virtual double position() const noexcept = 0;
  // Head velocity at the current sample [output unit / s].
  virtual double velocity() const noexcept = 0;
  // Coil current at the current sample [A]; equals the input for current-driven models.
  virtual double current() const noexcept = 0;

  // A crash stop's impact: the head's position becomes `position` [output unit] and its velocity
  // -restitution times what it was; every other state (currents, flexible modes, the delay line) is
  // left as it is. Real-time safe.
  virtual void strike(double position, double restitution) noexcept = 0;

  // Linear discrete model of one sub-sample (T / n_u) from input to true position, for analysis
  // (frequency responses, closed-loop eigenvalues). Saturation is not part of it.
  virtual DiscreteStateSpace linear_model() const = 0;

  // The configuration-time copy a law or a planner designs on (common/plant_design.hpp): the facts,
  // the linear model above and, for linear models, the continuous model it came from.
  virtual PlantDesignModel design_model() const { return {info(), linear_model(), std::nullopt}; }
};

// The plant's rigid-body acceleration constant (common/plant_design.hpp), measured on its linear
// model.
inline double measured_acceleration_constant(const PlantModel& model) {
  return hddservo::measured_acceleration_constant(model.linear_model());
}

// A plant YAML's `model:`, the builder make_plant_model picks: the FSSMC paper's double integrator,
// the IEEJ benchmark's Ver.1 and Ver.2 plants (plant/ieej_model.hpp), the VCM with back-EMF
// (plant/vcm_emf_model.hpp) and the CNF paper's ST31276A (plant/cnf_vcm_model.hpp).
enum class PlantModelKind { double_integrator, ieej_v1, ieej_v2, vcm_emf, cnf_st31276a };
inline const EnumNames<PlantModelKind>& plant_model_names() {
  static const EnumNames<PlantModelKind> names{
      {PlantModelKind::double_integrator, "double_integrator"},
      {PlantModelKind::ieej_v1, "ieej_v1"},
      {PlantModelKind::ieej_v2, "ieej_v2"},
      {PlantModelKind::vcm_emf, "vcm_emf"},
      {PlantModelKind::cnf_st31276a, "cnf_st31276a"}};
  return names;
}
// The plant YAML's required `model:`; ConfigError at its line naming the names otherwise.
PlantModelKind plant_model_kind(const Config& plant_config);

// Builds the model a plant YAML describes (its `model:`, above). Throws ConfigError naming the
// file, key and expectation.
std::unique_ptr<PlantModel> make_plant_model(const Config& plant_config);

}  // namespace hddservo::plant
