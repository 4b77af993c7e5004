#pragma once
// The plant emulator's per-sample logic, shared by the real-time plant process and `servo sim`.
//
// The emulator applies the inputs it is given, saturates them at the amplifier, advances the model one
// period T, and measures
//   y_k = position_k + sum(output disturbances)_k + sum(sensor noise)_k.
// Which input to apply (the control answering k-1, a prediction, or the held one) is the plant node's
// rule (plant/plant_node.hpp), not the emulator's.
#include <cstdint>
#include <memory>

#include "common/loop_signals.hpp"
#include "plant/disturbance.hpp"
#include "plant/model.hpp"

namespace hddservo::plant {

// Where the input applied over the last period came from.
enum class AppliedInput : int8_t {
  control = 0,     // the control answering the previous sample
  prediction = 1,  // missed: a law's control-ahead prediction for this period (ControlOutput::u_ahead)
  held = 2,        // missed: the last applied input, held
};

struct PlantSample {
  int64_t seq = 0;
  double measured = 0.0;            // y_k [output unit]
  double true_position = 0.0;       // head position without disturbances or noise [output unit]
  double velocity = 0.0;            // [output unit / s]
  double applied_u = 0.0;           // mean saturated input over the period ending at t_k [input unit]
  double sensor_noise = 0.0;        // [output unit]
  double output_disturbance = 0.0;  // [output unit]
  double input_disturbance = 0.0;   // mean over the period [input unit]
  bool control_missed = false;
  bool control_predicted = false;   // missed, and the law's prediction (ControlOutput::u_ahead) was applied
};

class PlantEmulator {
 public:
  PlantEmulator(std::unique_ptr<PlantModel> model, DisturbanceSet disturbances);

  // Head at rest at `position`; disturbances restart; returns the measurement for sample 0.
  const PlantSample& start(double position);
  // Advance one period T with the sub-sample inputs u[0 .. n_u-1] (a law that sends fewer sub-samples
  // than the plant's control_substeps has its last one repeated), saturated at the amplifier:
  //   u_applied,i = clamp(u_i, -input_limit, input_limit),  x <- model(x, u_applied + d_input),
  //   y = position + sum(output disturbances) + sum(sensor noise).
  // `source` = held ignores u and applies the last input again. A non-finite input is applied as 0 (the
  // plant node never passes one: it refuses such controls). Real-time safe.
  const PlantSample& step(const double* u, int n_u, AppliedInput source) noexcept;
  // Offline convenience: the control's u, or (nullptr) the last input held.
  const PlantSample& step(const ControlOutput* control) noexcept {
    return control != nullptr ? step(control->u, control->n_u, AppliedInput::control)
                              : step(nullptr, 0, AppliedInput::held);
  }

  const PlantSample& last() const { return sample_; }
  const PlantModel& model() const { return *model_; }
  const PlantInfo& info() const { return model_->info(); }

 private:
  void measure() noexcept;
  std::unique_ptr<PlantModel> model_;
  DisturbanceSet disturbances_;
  PlantSample sample_;
  double held_u_[kMaxSubsteps] = {};
};

}  // namespace hddservo::plant
