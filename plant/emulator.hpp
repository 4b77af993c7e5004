#pragma once
// The plant emulator's per-sample logic, shared by the real-time plant process and `servo sim`.
//
// The plant is the sample clock. At t_k it applies the newest control answering sample k-1 (if none
// arrived: a deadline miss, the last input is held and the miss counted), saturates it at the
// amplifier, advances the model one period T, and measures
//   y_k = position_k + sum(output disturbances)_k + sum(sensor noise)_k.
#include <cstdint>
#include <memory>

#include "controller/law.hpp"
#include "plant/disturbance.hpp"
#include "plant/model.hpp"

namespace hddservo::plant {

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
  // Advance from sample k-1 to k. `control` is the control answering k-1, or nullptr if it missed the
  // deadline (then the last control's prediction for this period is applied if it sent one that far
  // ahead, else the last applied input is held). Real-time safe.
  const PlantSample& step(const controller::ControlOutput* control) noexcept;

  const PlantSample& last() const { return sample_; }
  const PlantModel& model() const { return *model_; }
  const PlantInfo& info() const { return model_->info(); }
  int64_t misses() const { return misses_; }
  int64_t predicted_misses() const { return predicted_; }  // misses bridged by a law's predictions

 private:
  void measure() noexcept;
  std::unique_ptr<PlantModel> model_;
  DisturbanceSet disturbances_;
  PlantSample sample_;
  double held_u_[controller::kMaxSubsteps] = {};
  controller::ControlOutput last_;  // the last control received (its control-ahead predictions)
  int misses_in_a_row_ = 0;
  int64_t misses_ = 0, predicted_ = 0;
};

}  // namespace hddservo::plant
