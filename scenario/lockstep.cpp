#include "scenario/lockstep.hpp"

#include <algorithm>
#include <stdexcept>

#include "controller/controller_node.hpp"
#include "plant/plant_node.hpp"
#include "refgen/refgen_node.hpp"

namespace hddservo::scenario {

Trace run_lockstep(plant::PlantEmulator& plant, controller::ControlLaw& law, const refgen::SeekPlanner& planner,
                   double initial_position, const std::vector<SeekSpec>& seeks_in, int64_t n_samples,
                   const LockstepOptions& options) {
  plant::PlantNode plant_node(plant, {.samples = n_samples, .initial_position = initial_position});
  controller::ControllerNode controller_node(law, {.samples = n_samples, .initial_position = initial_position});
  refgen::RefgenNode refgen_node(planner, plant.info(),
                                 {.samples = n_samples, .initial_position = initial_position, .lead = options.lead_samples});
  std::vector<SeekSpec> seeks = seeks_in;
  std::stable_sort(seeks.begin(), seeks.end(), [](const SeekSpec& a, const SeekSpec& b) { return a.start_seq < b.start_seq; });
  for (size_t i = 0; i < seeks.size(); ++i) {
    const refgen::SeekDecision d =
        refgen_node.on_seek({.id = static_cast<int64_t>(i) + 1, .sender_id = kLauncher, .start_seq = seeks[i].start_seq,
                             .target = seeks[i].target});
    if (!d.accepted) throw std::runtime_error("run_lockstep: " + d.text);
  }
  auto to_controller = [&](const ReferenceRun& run) { controller_node.on_reference(run); };
  refgen_node.start_streaming(to_controller);

  Trace t;
  t.sample_time_s = plant.info().sample_time_s;
  t.reserve(static_cast<size_t>(n_samples));
  MeasuredPosition y;
  y.sender_id = kPlant;
  controller::StateMeasurement state;
  for (int64_t k = 0; k < n_samples; ++k) {
    const plant::PlantSample* s = plant_node.on_tick(k);
    y.seq = k;
    y.position = s->measured;
    refgen_node.on_position(y, 0, to_controller);
    state = {s->true_position, s->velocity};
    controller_node.on_position(y, 0, options.full_state_measurement ? &state : nullptr);
    const ControlAnswer& a = controller_node.answer();
    const Reference& r = controller_node.reference_used();
    t.measured.push_back(s->measured);
    t.true_position.push_back(s->true_position);
    t.velocity.push_back(s->velocity);
    t.applied_u.push_back(s->applied_u);
    t.output_disturbance.push_back(s->output_disturbance);
    t.seek_id.push_back(r.seek_id);
    t.control_missed.push_back(s->control_missed ? 1 : 0);
    t.reference.push_back(r.position);
    t.target.push_back(r.target);
    t.feedforward.push_back(r.feedforward);
    t.seeking.push_back(r.seeking ? 1 : 0);
    t.u.push_back(a.out.u[0]);
    t.mode.push_back(static_cast<int8_t>(a.out.mode));
    t.saturated.push_back(a.out.saturated ? 1 : 0);
    t.status.push_back(static_cast<int8_t>(controller_node.last_status()));
    plant_node.on_control(a);
  }
  if (options.safety_json != nullptr) *options.safety_json = plant::safety_report_json(plant_node, plant);
  return t;
}

}  // namespace hddservo::scenario
