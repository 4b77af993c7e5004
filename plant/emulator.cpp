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
  sample_ = PlantSample{};
  measure();
  return sample_;
}

const PlantSample& PlantEmulator::step(const double* u_in, int n_in, AppliedInput source) noexcept {
  const PlantInfo& info = model_->info();
  const int n_u = info.control_substeps;
  sample_.control_missed = source != AppliedInput::control;
  sample_.control_predicted = source == AppliedInput::prediction;
  if (source != AppliedInput::held && u_in != nullptr)
    for (int i = 0; i < n_u; ++i) held_u_[i] = u_in[std::min(i, std::max(n_in, 1) - 1)];
  double u[kMaxSubsteps];
  double d[kMaxSubsteps];
  double u_sum = 0.0, d_sum = 0.0;
  for (int i = 0; i < n_u; ++i) {
    double v = held_u_[i];
    if (!std::isfinite(v)) v = 0.0;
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
