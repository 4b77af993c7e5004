#include "scenario/lockstep.hpp"

#include <algorithm>
#include <stdexcept>

#include "refgen/streamer.hpp"

namespace hddservo::scenario {

Trace run_lockstep(plant::PlantEmulator& plant, controller::ControlLaw& law, const refgen::SeekPlanner& planner,
                   double initial_position, const std::vector<SeekSpec>& seeks_in, int64_t n_samples) {
  std::vector<SeekSpec> seeks = seeks_in;
  std::stable_sort(seeks.begin(), seeks.end(), [](const SeekSpec& a, const SeekSpec& b) { return a.start_seq < b.start_seq; });
  refgen::ReferenceStreamer streamer(initial_position);
  Trace t;
  t.sample_time_s = plant.info().sample_time_s;
  t.reserve(static_cast<size_t>(n_samples));
  const plant::PlantSample* s = &plant.start(initial_position);
  law.reset(initial_position);
  size_t next_seek = 0;
  int64_t seek_id = 0;
  controller::ControlOutput out;
  for (int64_t k = 0; k < n_samples; ++k) {
    // Plan each seek on the sample it starts, from the target of the one before (as the refgen process
    // does when the command arrives ahead of its start sample).
    while (next_seek < seeks.size() && seeks[next_seek].start_seq <= k) {
      refgen::PlannedSeek* slot = streamer.acquire_slot();
      if (slot == nullptr) throw std::runtime_error("run_lockstep: more overlapping seeks than the streamer's pool");
      slot->id = ++seek_id;
      slot->start_seq = std::max(seeks[next_seek].start_seq, k);
      slot->from = streamer.planning_origin();
      slot->to = seeks[next_seek].target;
      planner.plan(slot->from, slot->to, slot->samples);
      streamer.submit(slot);
      ++next_seek;
    }
    controller::ControlInput in;
    in.seq = k;
    in.measured = s->measured;
    in.reference = streamer.reference(k);
    out = controller::ControlOutput{};
    const auto status = law.update(in, out);
    t.measured.push_back(s->measured);
    t.true_position.push_back(s->true_position);
    t.velocity.push_back(s->velocity);
    t.applied_u.push_back(s->applied_u);
    t.output_disturbance.push_back(s->output_disturbance);
    t.seek_id.push_back(in.reference.seek_id);
    t.control_missed.push_back(s->control_missed ? 1 : 0);
    t.reference.push_back(in.reference.position);
    t.target.push_back(in.reference.target);
    t.feedforward.push_back(in.reference.feedforward);
    t.seeking.push_back(in.reference.seeking ? 1 : 0);
    t.u.push_back(out.u[0]);
    t.mode.push_back(static_cast<int8_t>(out.mode));
    t.saturated.push_back(out.saturated ? 1 : 0);
    t.status.push_back(static_cast<int8_t>(status));
    s = &plant.step(&out);
  }
  return t;
}

}  // namespace hddservo::scenario
