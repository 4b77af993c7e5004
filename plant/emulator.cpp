#include "plant/emulator.hpp"

#include <algorithm>
#include <cmath>

namespace hddservo::plant {

PlantEmulator::PlantEmulator(std::unique_ptr<PlantModel> model, DisturbanceSet disturbances)
    : model_(std::move(model)), disturbances_(std::move(disturbances)) {}

const PlantSample& PlantEmulator::start(double position) {
  model_->reset(position);
  disturbances_.restart();
  std::fill(std::begin(held_u_), std::end(held_u_), 0.0);
  last_ = controller::ControlOutput{};
  misses_in_a_row_ = 0;
  misses_ = predicted_ = 0;
  sample_ = PlantSample{};
  measure();
  return sample_;
}

const PlantSample& PlantEmulator::step(const controller::ControlOutput* control) noexcept {
  const PlantInfo& info = model_->info();
  const int n_u = info.control_substeps;
  sample_.control_missed = control == nullptr;
  sample_.control_predicted = false;
  // A law that sends fewer sub-samples than the plant takes repeats its last one.
  auto sub = [&](const double* v, int n, int i) { return v[std::min(i, std::max(n, 1) - 1)]; };
  if (control == nullptr) {
    ++misses_;
    // Control-ahead: the last control's prediction for this period, h periods after it; past its horizon
    // the last input is held.
    if (misses_in_a_row_ < last_.n_ahead) {
      for (int i = 0; i < n_u; ++i) held_u_[i] = sub(last_.u_ahead[misses_in_a_row_], last_.n_u, i);
      sample_.control_predicted = true;
      ++predicted_;
    }
    ++misses_in_a_row_;
  } else {
    last_ = *control;
    misses_in_a_row_ = 0;
    for (int i = 0; i < n_u; ++i) held_u_[i] = sub(control->u, control->n_u, i);
  }
  double u[controller::kMaxSubsteps];
  double d[controller::kMaxSubsteps];
  double u_sum = 0.0, d_sum = 0.0;
  for (int i = 0; i < n_u; ++i) {
    double v = held_u_[i];
    if (!std::isfinite(v)) v = 0.0;  // a NaN never reaches the model; the controller reports it
    if (info.input_limit > 0.0) v = std::clamp(v, -info.input_limit, info.input_limit);
    u[i] = v;
    d[i] = 0.0;
    for (auto& src : disturbances_.input) d[i] += src->next();
    u_sum += v;
    d_sum += d[i];
  }
  model_->advance(u, d, n_u);
  ++sample_.seq;
  sample_.applied_u = u_sum / n_u;
  sample_.input_disturbance = d_sum / n_u;
  measure();
  return sample_;
}

void PlantEmulator::measure() noexcept {
  double out = 0.0, noise = 0.0;
  for (auto& src : disturbances_.output) out += src->next();
  for (auto& src : disturbances_.sensor) noise += src->next();
  sample_.true_position = model_->position();
  sample_.velocity = model_->velocity();
  sample_.output_disturbance = out;
  sample_.sensor_noise = noise;
  sample_.measured = sample_.true_position + out + noise;
}

}  // namespace hddservo::plant
