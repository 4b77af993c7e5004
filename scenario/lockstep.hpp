#pragma once
// The offline lockstep loop: the same libraries as the real-time trio, one process, as fast as possible.
//
// For k = 0 .. n-1:  y_k = plant measurement;  r_k = streamer(k);  u_k = law(y_k, r_k);  the plant then
// advances from k to k+1 with u_k. This is exactly the order of the real-time trio when every control
// arrives before its deadline, so a lockstep run over LCM equals it bit for bit.
#include <cstdint>
#include <vector>

#include "controller/law.hpp"
#include "monitor/trace.hpp"
#include "plant/emulator.hpp"
#include "refgen/planner.hpp"

namespace hddservo::scenario {

struct SeekSpec {
  int64_t start_seq = 0;  // first sample of the seek
  double target = 0.0;    // [output unit]
};

using monitor::Trace;  // monitor/trace.hpp

// `applied_u[k]` is the saturated input the plant applied over [k-1, k] (0 at k = 0); `u[k]` the law's
// first sub-sample output for sample k before saturation.
Trace run_lockstep(plant::PlantEmulator& plant, controller::ControlLaw& law, const refgen::SeekPlanner& planner,
                   double initial_position, const std::vector<SeekSpec>& seeks, int64_t n_samples);

}  // namespace hddservo::scenario
