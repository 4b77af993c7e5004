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
#include "scenario/controller_misses.hpp"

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
  // A live run's controller misses (scenario/controller_misses.hpp), replayed: each answer reaches
  // the plant node after the tick the record says and is in force from its recorded tick (the node
  // judges it then as live, in the ticks' order: on_tick(j) has deadline j, a control arrives at
  // the tick it came in force); the positions of unpublished ticks reach neither the refgen nor the
  // controller, and the controller answers a received position only if the record does not say a
  // newer one superseded it. The refgen and the controller judge seqs on the clock (t_k = k T), and
  // the plant's watchdog is the scenario's (`watchdog_samples`), as live. A record that does not
  // fit the run as it unfolds (an answer the replay's controller never made, a control the plant
  // node judges otherwise) throws std::runtime_error naming the record. nullptr: lockstep, every
  // answer in time.
  const ControllerMissRecord* controller_misses = nullptr;
  int64_t watchdog_samples = 0;  // with controller_misses: the plant's watchdog [samples]
};

// `applied_u[k]` is the saturated input the plant applied over [k-1, k] (0 at k = 0); `u[k]` the
// law's first sub-sample output for sample k before saturation. Throws std::runtime_error if a seek
// is refused.
Trace run_lockstep(plant::PlantEmulator& plant, controller::ControlLaw& law,
                   const refgen::SeekPlanner& planner, double initial_position,
                   const std::vector<SeekSpec>& seeks, int64_t n_samples,
                   const LockstepOptions& options = {});

}  // namespace hddservo::scenario
