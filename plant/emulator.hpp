#pragma once
// The plant emulator's per-sample logic, shared by the real-time plant process and `servo sim`.
//
// The emulator applies the inputs it is given, saturates them at the amplifier, advances the model
// one period T, and measures
//   y_k = position_k + sum(output disturbances)_k + sum(sensor noise)_k.
// Which input to apply (the control answering k-1, a prediction, or the held one) is the plant
// node's rule (plant/plant_node.hpp), not the emulator's.
#include <cstdint>
#include <memory>

#include "common/loop_signals.hpp"
#include "plant/disturbance.hpp"
#include "plant/model.hpp"
#include "plant/safety.hpp"

namespace hddservo::plant {

// Where the input applied over the last period came from.
enum class AppliedInput : int8_t {
  control = 0,  // the control answering the previous sample
  prediction =
      1,        // missed: a law's control-ahead prediction for this period (ControlOutput::u_ahead)
  held = 2,     // missed: the last applied input, held
  retract = 3,  // RETRACT latched: the back-EMF velocity loop towards the ramp (plant/safety.hpp)
};

struct PlantSample {
  int64_t seq = 0;
  double measured = 0.0;       // y_k [output unit]
  double true_position = 0.0;  // head position without disturbances or noise [output unit]
  double velocity = 0.0;       // [output unit / s]
  double applied_u = 0.0;      // mean saturated input over the period ending at t_k [input unit]
  double sensor_noise = 0.0;   // [output unit]
  double output_disturbance = 0.0;  // [output unit]
  double input_disturbance = 0.0;   // mean over the period [input unit]
  bool control_missed = false;
  bool control_predicted =
      false;                // missed, and the law's prediction (ControlOutput::u_ahead) was applied
  bool retracting = false;  // the input was the retract loop's (controls are ignored)
  bool parked = false;      // the head sits on the parking ramp
  bool at_crash_stop = false;  // the head struck a crash stop during the period ending at t_k
};

class PlantEmulator {
 public:
  // `safety`: crash stops and the retract profile (plant/safety.hpp); the default has neither stops
  // nor a ramp. Measures the retract loop's gain on the model (allocation allowed: configure time).
  PlantEmulator(std::unique_ptr<PlantModel> model, DisturbanceSet disturbances,
                SafetyConfig safety = {});

  // Head at rest at `position`; disturbances restart, moved on to sample `at_sample` (a late first
  // wake-up: the disk turned meanwhile); returns the measurement for that sample.
  const PlantSample& start(double position, int64_t at_sample = 0);
  // The model pauses for `samples` periods while the disk turns on (plant/plant_node.hpp, a long
  // overrun): the head and the model's state stay, the disturbances move on to their true time
  // (Disturbance::let_time_pass). Real-time safe.
  void let_time_pass(int64_t samples) noexcept {
    disturbances_.let_time_pass(samples, model_->info().control_substeps);
  }
  // Advance one period T with the sub-sample inputs u[0 .. n_u-1] (a law that sends fewer
  // sub-samples than the plant's control_substeps has its last one repeated), saturated at the
  // amplifier:
  //   u_applied,i = clamp(u_i, -input_limit, input_limit),  x <- model(x, u_applied + d_input),
  //   y = position + sum(output disturbances) + sum(sensor noise).
  // `source` = held ignores u and applies the last input again. A non-finite input is applied as 0
  // (the plant node never passes one: it refuses such controls). Then the crash stops: a position
  // past inner_crash_stop or outer_crash_stop at the end of the period is put on the stop with its
  // velocity reversed and scaled by crash_stop_restitution (PlantModel::strike), and a new contact
  // is counted. Real-time safe.
  const PlantSample& step(const double* u, int n_u, AppliedInput source) noexcept;
  // One period of the emergency retract (plant/safety.hpp): u = clamp(K_r (s v_r - v_emf), +-u_r),
  // v_emf the back-EMF-sensed velocity (the model's velocity: the coil's back-EMF is Ke omega,
  // known without the servo sectors). Once the head reaches park_position the ramp holds it there
  // at rest with no input. Without a ramp (park_position NaN) it applies 0. Real-time safe.
  const PlantSample& step_retract() noexcept;
  // Offline convenience: the control's u, or (nullptr) the last input held.
  const PlantSample& step(const ControlOutput* control) noexcept {
    return control != nullptr ? step(control->u, control->n_u, AppliedInput::control)
                              : step(nullptr, 0, AppliedInput::held);
  }

  const PlantSample& last() const { return sample_; }
  const PlantModel& model() const { return *model_; }
  const PlantInfo& info() const { return model_->info(); }
  const SafetyConfig& safety() const { return safety_; }
  double retract_gain() const { return retract_gain_; }  // K_r [input unit / (output unit / s)]
  double retract_input_limit() const { return retract_limit_; }  // u_r [input unit]
  int64_t crash_stop_hits() const { return crash_stop_hits_; }   // since start()
  bool parked() const { return parked_; }
  // The retract was reset: the head leaves the ramp's latch (the next step() moves it again).
  void leave_ramp() noexcept { parked_ = false; }

 private:
  void measure() noexcept;
  bool apply_crash_stops() noexcept;  // true when the head struck a stop
  std::unique_ptr<PlantModel> model_;
  DisturbanceSet disturbances_;
  PlantSample sample_;
  double held_u_[kMaxSubsteps] = {};
  SafetyConfig safety_;
  double retract_gain_ = 0.0, retract_limit_ = 0.0;
  int64_t crash_stop_hits_ = 0;
  bool at_stop_ = false, parked_ = false;
};

}  // namespace hddservo::plant
