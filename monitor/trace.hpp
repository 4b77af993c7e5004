#pragma once
// A run as the monitor sees it: one entry per sample k = 0..n-1, whether it came from the offline
// lockstep loop, from live LCM messages joined by their sample index, or from a replayed log.
#include <cstdint>
#include <vector>

namespace hddservo::monitor {

struct Trace {
  double sample_time_s = 0.0;
  std::vector<double> measured;       // y_k with noise [output unit]
  std::vector<double> true_position;  // without noise or output disturbance [output unit]
  std::vector<double> reference;      // r_k the law used [output unit]
  std::vector<double> target;         // final position of the current seek [output unit]
  std::vector<double> velocity;       // [output unit / s]
  std::vector<double> u;  // law output for k, first sub-sample, before saturation [input unit]
  std::vector<double> applied_u;           // saturated input applied over [k-1, k] [input unit]
  std::vector<double> feedforward;         // u_ff,k [input unit]
  std::vector<double> output_disturbance;  // [output unit]
  std::vector<int8_t> seeking, mode, saturated, control_missed, status;
  std::vector<int64_t> seek_id;  // seek the reference belonged to (0: none)

  void reserve(size_t n) {
    for (auto* v : {&measured, &true_position, &reference, &target, &velocity, &u, &applied_u,
                    &feedforward, &output_disturbance})
      v->reserve(n);
    for (auto* v : {&seeking, &mode, &saturated, &control_missed, &status}) v->reserve(n);
    seek_id.reserve(n);
  }
  void resize(size_t n) {
    for (auto* v : {&measured, &true_position, &reference, &target, &velocity, &u, &applied_u,
                    &feedforward, &output_disturbance})
      v->resize(n, 0.0);
    for (auto* v : {&seeking, &mode, &saturated, &control_missed, &status}) v->resize(n, 0);
    seek_id.resize(n, 0);
  }
  size_t size() const { return measured.size(); }
  // Appends a copy of the last sample (a sample nobody heard of holds the last known values); needs
  // one.
  void hold_last_sample() {
    for (auto* v : {&measured, &true_position, &reference, &target, &velocity, &u, &applied_u,
                    &feedforward, &output_disturbance})
      v->push_back(v->back());
    for (auto* v : {&seeking, &mode, &saturated, &control_missed, &status}) v->push_back(v->back());
    seek_id.push_back(seek_id.back());
  }
};

}  // namespace hddservo::monitor
