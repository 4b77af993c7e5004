#pragma once
// The offline lockstep loop: the real-time trio's nodes composed in one process, as fast as
// possible.
//
// The plant node, the refgen node and the controller node are the ones the processes run
// (plant/plant_node.hpp, refgen/refgen_node.hpp, controller/controller_node.hpp), fed the same
// signal structs the translators produce, so every loop rule (first tick, miss/hold/ahead
// accounting, the reference table, held-reference runs, validation) is shared by construction.
// Order per sample k, as in the trio when every message arrives in time:
//   y_k = plant.on_tick(k);  refgen.on_position(y_k) -> references;  controller.on_position(y_k);
//   u_k = controller.answer();  plant.on_control(u_k)   (applied on the next tick).
// The refgen streams its first window before y_0, and every seek is submitted before the run
// starts, as the launcher does.
#include <cstdint>
#include <string>
#include <utility>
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

struct LockstepOptions {
  int64_t lead_samples = 64;  // the refgen's lead (RealtimeSpec::lead_samples)
  // Give the law a full-state measurement (the plant's true position and velocity) with each
  // sample, for laws configured for full-state feedback (the CNF paper's ideal-velocity
  // comparison).
  bool full_state_measurement = false;
  // When set, receives the plant's safety report at the end (plant::safety_report_json: retracts,
  // crash stop hits, position extremes; the watchdog is off in lockstep, where every control
  // arrives).
  std::string* safety_json = nullptr;
  // Runs [first seq, length] of sample indices the plant's clock skipped (a launch's summary.json
  // `skipped_runs`), replayed offline: for them the plant is not ticked and the refgen and the
  // controller hear nothing, as in the launch, so the plant node and the law meet the same gaps
  // (the plan run, the pause, the catch-up). The trace holds the last values there, as the
  // monitor's does for a sample the plant never published. Sorted, not overlapping; nullptr or
  // empty: every sample is ticked.
  const std::vector<std::pair<int64_t, int64_t>>* plant_skips = nullptr;
};

// `applied_u[k]` is the saturated input the plant applied over [k-1, k] (0 at k = 0); `u[k]` the
// law's first sub-sample output for sample k before saturation. Throws std::runtime_error if a seek
// is refused.
Trace run_lockstep(plant::PlantEmulator& plant, controller::ControlLaw& law,
                   const refgen::SeekPlanner& planner, double initial_position,
                   const std::vector<SeekSpec>& seeks, int64_t n_samples,
                   const LockstepOptions& options = {});

}  // namespace hddservo::scenario
