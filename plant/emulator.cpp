#include "plant/emulator.hpp"

#include <algorithm>
#include <cmath>

namespace hddservo::plant {

PlantEmulator::PlantEmulator(std::unique_ptr<PlantModel> model, DisturbanceSet disturbances,
                             SafetyConfig safety)
    : model_(std::move(model)), disturbances_(std::move(disturbances)), safety_(safety) {
  // The retract loop's gain, measured: v4 = velocity after 4 periods of unit input from rest (4 a T
  // for a double integrator y'' = a u), K_r = 2 / v4 (velocity error halved per period on a double
  // integrator).
  const PlantInfo& info = model_->info();
  const int n_u = info.control_substeps;
  double one[kMaxSubsteps], zero[kMaxSubsteps];
  std::fill(std::begin(one), std::end(one), 1.0);
  std::fill(std::begin(zero), std::end(zero), 0.0);
  model_->reset(0.0);
  for (int k = 0; k < 4; ++k) model_->advance(one, zero, n_u);
  const double v4 = model_->velocity();
  model_->reset(0.0);
  retract_gain_ = std::isfinite(v4) && v4 > 0.0 ? 2.0 / v4 : 0.0;
  // Without a stated limit: the input that reaches v_r in 1 ms at the measured acceleration v4 / (4
  // T).
  retract_limit_ = std::isfinite(safety_.retract_input_limit) ? safety_.retract_input_limit
                   : v4 > 0.0 ? safety_.retract_velocity * 4.0 * info.sample_time_s / (v4 * 1e-3)
                              : 0.0;
  if (info.input_limit > 0.0) retract_limit_ = std::min(retract_limit_, info.input_limit);
}

const PlantSample& PlantEmulator::start(double position, int64_t at_sample) {
  model_->reset(position);
  crash_stop_hits_ = 0;
  at_stop_ = parked_ = false;
  disturbances_.restart();
  let_time_pass(at_sample);
  std::fill(std::begin(held_u_), std::end(held_u_), 0.0);
  sample_ = PlantSample{};
  sample_.at_crash_stop = apply_crash_stops();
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
  sample_.retracting = false;
  model_->advance(u, d, n_u);
  ++sample_.seq;
  sample_.applied_u = u_sum / n_u;
  sample_.input_disturbance = d_sum / n_u;
  sample_.at_crash_stop = apply_crash_stops();
  measure();
  return sample_;
}

bool PlantEmulator::apply_crash_stops() noexcept {
  const double p = model_->position();
  double stop = p;
  if (p < safety_.inner_crash_stop)
    stop = safety_.inner_crash_stop;
  else if (p > safety_.outer_crash_stop)
    stop = safety_.outer_crash_stop;
  if (stop == p) {
    at_stop_ = false;
    return false;
  }
  // A rebound slower than what the period's push adds (e |v| <= |dv|, dv = the velocity change over
  // the period, towards the stop) would be back on the stop within one period: the head rests on it
  // (restitution 0) instead of chattering.
  const double v = model_->velocity(), dv = v - sample_.velocity;
  const bool resting = dv * v > 0.0 && safety_.crash_stop_restitution * std::abs(v) <= std::abs(dv);
  model_->strike(stop, resting ? 0.0 : safety_.crash_stop_restitution);
  if (!at_stop_)
    ++crash_stop_hits_;  // a new contact (resting against the stop under current is one hit)
  at_stop_ = true;
  return true;
}

const PlantSample& PlantEmulator::step_retract() noexcept {
  const PlantInfo& info = model_->info();
  const int n_u = info.control_substeps;
  std::fill(std::begin(held_u_), std::end(held_u_),
            0.0);  // after a reset, a miss holds 0, not a stale input
  sample_.control_missed = true;
  sample_.control_predicted = false;
  sample_.retracting = true;
  const bool have_ramp = std::isfinite(safety_.park_position);
  double u[kMaxSubsteps] = {}, d[kMaxSubsteps] = {};
  double u_sum = 0.0, d_sum = 0.0;
  if (!parked_) {
    const double direction = have_ramp && safety_.park_position < model_->position() ? -1.0 : 1.0;
    const double v_emf =
        model_->velocity();  // back-EMF sensing: Ke omega, without the servo sectors
    double v = have_ramp ? retract_gain_ * (direction * safety_.retract_velocity - v_emf) : 0.0;
    if (!std::isfinite(v)) v = 0.0;
    v = std::clamp(v, -retract_limit_, retract_limit_);
    for (int i = 0; i < n_u; ++i) {
      u[i] = v;
      for (auto& src : disturbances_.input) d[i] += src->next();
      u_sum += v;
      d_sum += d[i];
    }
    model_->advance(u, d, n_u);
    sample_.at_crash_stop = apply_crash_stops();
    const double p = model_->position();
    if (have_ramp && direction * (p - safety_.park_position) >= 0.0) parked_ = true;
  } else {
    // The ramp holds the head: the force disturbance does not reach it (its stream still advances).
    for (int i = 0; i < n_u; ++i)
      for (auto& src : disturbances_.input) (void)src->next();
    sample_.at_crash_stop = false;
  }
  if (parked_) model_->reset(safety_.park_position);  // the ramp's latch holds the head at rest
  ++sample_.seq;
  sample_.applied_u = u_sum / n_u;
  sample_.input_disturbance = d_sum / n_u;
  sample_.parked = parked_;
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
