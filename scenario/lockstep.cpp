#include "scenario/lockstep.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "controller/controller_node.hpp"
#include "plant/plant_node.hpp"
#include "refgen/refgen_node.hpp"

namespace hddservo::scenario {

Trace run_lockstep(plant::PlantEmulator& plant, controller::ControlLaw& law,
                   const refgen::SeekPlanner& planner, double initial_position,
                   const std::vector<SeekSpec>& seeks_in, int64_t n_samples,
                   const LockstepOptions& options) {
  // With skips replayed the refgen and the controller judge seqs on a clock, as live: a position
  // that jumps a gap longer than their window's slack is on time when it comes at its own t_k = k T
  // (lockstep's clockless window would refuse it as far-future). Without skips the window stays
  // clockless, as before.
  const bool replaying_skips = options.plant_skips != nullptr && !options.plant_skips->empty();
  const int64_t period_ns = replaying_skips ? std::llround(plant.info().sample_time_s * 1e9) : 0;
  plant::PlantNode plant_node(plant, {.samples = n_samples, .initial_position = initial_position});
  controller::ControllerNode controller_node(
      law, {.samples = n_samples, .initial_position = initial_position, .period_ns = period_ns});
  refgen::RefgenNode refgen_node(planner, plant.info(),
                                 {.samples = n_samples,
                                  .initial_position = initial_position,
                                  .lead = options.lead_samples,
                                  .period_ns = period_ns});
  std::vector<SeekSpec> seeks = seeks_in;
  std::stable_sort(seeks.begin(), seeks.end(),
                   [](const SeekSpec& a, const SeekSpec& b) { return a.start_seq < b.start_seq; });
  for (size_t i = 0; i < seeks.size(); ++i) {
    const refgen::SeekDecision d = refgen_node.on_seek({.id = static_cast<int64_t>(i) + 1,
                                                        .sender_id = kLauncher,
                                                        .start_seq = seeks[i].start_seq,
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
  size_t skip_run = 0;  // the first run of options.plant_skips not wholly before k
  for (int64_t k = 0; k < n_samples; ++k) {
    if (options.plant_skips != nullptr) {
      const auto& runs = *options.plant_skips;
      while (skip_run < runs.size() && runs[skip_run].first + runs[skip_run].second <= k)
        ++skip_run;
      if (skip_run < runs.size() && runs[skip_run].first <= k) {
        // Never published: nobody hears of sample k. Before the first tick the head rests where it
        // starts.
        if (t.size() == 0) {
          t.resize(1);
          for (auto* v : {&t.measured, &t.true_position, &t.reference, &t.target})
            (*v)[0] = initial_position;
        } else {
          t.hold_last_sample();
        }
        // But the refgen streamed r_k all the same (ahead of need, as live), and the monitor files
        // its seek fields under k: a seek that starts at a skipped sample starts there
        // (monitor/trace_builder.cpp).
        if (const Reference* r = controller_node.streamed_reference(k)) {
          t.target.back() = r->target;
          t.feedforward.back() = r->feedforward;
          t.seeking.back() = r->seeking ? 1 : 0;
          t.seek_id.back() = r->seek_id;
        }
        continue;
      }
    }
    const plant::PlantSample* s = plant_node.on_tick(k);
    y.seq = k;
    y.position = s->measured;
    y.t_sample_ns = k * period_ns;
    refgen_node.on_position(y, y.t_sample_ns, to_controller);
    state = {s->true_position, s->velocity};
    controller_node.on_position(y, y.t_sample_ns,
                                options.full_state_measurement ? &state : nullptr);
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
  if (options.safety_json != nullptr)
    *options.safety_json = plant::safety_report_json(plant_node, plant);
  return t;
}

}  // namespace hddservo::scenario
