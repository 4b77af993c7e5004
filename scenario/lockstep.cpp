#include "scenario/lockstep.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <optional>
#include <stdexcept>

#include "controller/controller_node.hpp"
#include "plant/plant_node.hpp"
#include "refgen/refgen_node.hpp"

namespace hddservo::scenario {

namespace {

// The replay's schedule from a record of controller misses (scenario/controller_misses.hpp).
struct MissSchedule {
  std::vector<char> published, superseded;       // by tick
  std::vector<const IrregularControl*> control;  // by seq: the record's exception, or nullptr
  size_t used = 0;                               // exceptions the replay met

  MissSchedule(const ControllerMissRecord& r, int64_t n)
      : published(static_cast<size_t>(n), 1),
        superseded(static_cast<size_t>(n), 0),
        control(static_cast<size_t>(n), nullptr) {
    for (const auto& [first, length] : r.unpublished)
      for (int64_t k = first; k < first + length && k < n; ++k)
        published[static_cast<size_t>(k)] = 0;
    // Positions travel FIFO: the positions an answer to s superseded are the published ones just
    // before it.
    for (const SupersededAnswer& a : r.superseded) {
      int64_t left = a.superseded;
      for (int64_t k = a.seq - 1; k >= 0 && left > 0; --k) {
        const auto i = static_cast<size_t>(k);
        if (!published[i]) continue;
        if (superseded[i]) break;
        superseded[i] = 1;
        --left;
      }
      if (left > 0 || !published[static_cast<size_t>(a.seq)])
        throw std::runtime_error(
            r.source + ": the answer to " + std::to_string(a.seq) + " superseded " +
            std::to_string(a.superseded) +
            " positions, more than the plant published after the previous answer (or it answered "
            "an unpublished tick): the record's halves do not fit together");
    }
    for (const IrregularControl& c : r.controls)
      if (c.seq >= 0 && c.seq < n) control[static_cast<size_t>(c.seq)] = &c;
  }
};

// An answer on its way to the plant node.
struct InFlight {
  ControlAnswer answer;
  int64_t delivered_after = 0, arrival = 0;
  plant::ControlVerdict verdict = plant::ControlVerdict::accepted;
};

}  // namespace

Trace run_lockstep(plant::PlantEmulator& plant, controller::ControlLaw& law,
                   const refgen::SeekPlanner& planner, double initial_position,
                   const std::vector<SeekSpec>& seeks_in, int64_t n_samples,
                   const LockstepOptions& options) {
  // With misses replayed the refgen and the controller judge seqs on a clock, as live: a position
  // that jumps a gap is on time when it comes at its own t_k = k T. Without, the window stays
  // clockless.
  const ControllerMissRecord* misses = options.controller_misses;
  const int64_t period_ns = misses != nullptr ? std::llround(plant.info().sample_time_s * 1e9) : 0;
  plant::PlantNode plant_node(
      plant, {.samples = n_samples,
              .initial_position = initial_position,
              .watchdog_samples = misses != nullptr ? options.watchdog_samples : 0});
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

  std::optional<MissSchedule> schedule;
  if (misses != nullptr) schedule.emplace(*misses, n_samples);
  std::deque<InFlight> in_flight;  // in the order the controller sent them (FIFO, as live)
  const std::string source = misses != nullptr ? misses->source : std::string();

  Trace t;
  t.sample_time_s = plant.info().sample_time_s;
  t.reserve(static_cast<size_t>(n_samples));
  MeasuredPosition y;
  y.sender_id = kPlant;
  controller::StateMeasurement state;
  for (int64_t k = 0; k < n_samples; ++k) {
    const auto i = static_cast<size_t>(k);
    // Replayed, tick k's deadline is k and a control arrives at the tick it came in force.
    const plant::PlantSample* s = plant_node.on_tick(k, misses != nullptr ? k : plant::kNoDeadline);
    t.measured.push_back(s->measured);
    t.true_position.push_back(s->true_position);
    t.velocity.push_back(s->velocity);
    t.applied_u.push_back(s->applied_u);
    t.output_disturbance.push_back(s->output_disturbance);
    t.control_missed.push_back(s->control_missed ? 1 : 0);
    const bool published = !schedule || schedule->published[i];
    if (published) {
      y.seq = k;
      y.position = s->measured;
      y.t_sample_ns = k * period_ns;
      refgen_node.on_position(y, y.t_sample_ns, to_controller);
      state = {s->true_position, s->velocity};
      controller_node.on_position(y, y.t_sample_ns,
                                  options.full_state_measurement ? &state : nullptr);
    }
    if (published && !(schedule && schedule->superseded[i])) {
      const ControlAnswer& a = controller_node.answer();
      const Reference& r = controller_node.reference_used();
      t.seek_id.push_back(r.seek_id);
      t.reference.push_back(r.position);
      t.target.push_back(r.target);
      t.feedforward.push_back(r.feedforward);
      t.seeking.push_back(r.seeking ? 1 : 0);
      t.u.push_back(a.out.u[0]);
      t.mode.push_back(static_cast<int8_t>(a.out.mode));
      t.saturated.push_back(a.out.saturated ? 1 : 0);
      t.status.push_back(static_cast<int8_t>(controller_node.last_status()));
      InFlight f{.answer = a, .delivered_after = k, .arrival = k + 1};
      if (schedule)
        if (const IrregularControl* c = schedule->control[i]) {
          f.delivered_after = c->delivered_after;
          f.arrival = c->in_force_at >= 0 ? c->in_force_at : plant::kNoArrival;
          f.verdict = c->verdict;
          ++schedule->used;
        }
      in_flight.push_back(f);
    } else {
      // No answer to k (never published, or superseded): as in the monitor's trace, u is 0 (no
      // control came for k) and the reference is the one the refgen streamed for k.
      const Reference* r = controller_node.streamed_reference(k);
      const Reference held = r != nullptr ? *r : controller_node.reference_used();
      t.seek_id.push_back(held.seek_id);
      t.reference.push_back(held.position);
      t.target.push_back(held.target);
      t.feedforward.push_back(held.feedforward);
      t.seeking.push_back(held.seeking ? 1 : 0);
      t.u.push_back(0.0);
      t.mode.push_back(0);
      t.saturated.push_back(0);
      t.status.push_back(0);
    }
    // The answers the plant took off its ring after publishing k, in the order they were sent.
    while (!in_flight.empty() && in_flight.front().delivered_after <= k) {
      const InFlight& f = in_flight.front();
      if (f.delivered_after < k)
        throw std::runtime_error(source + ": the answer to " + std::to_string(f.answer.seq) +
                                 " would reach the plant after tick " +
                                 std::to_string(f.delivered_after) +
                                 ", before a newer answer sent ahead of it: not FIFO");
      const plant::ControlVerdict v =
          plant_node.on_control(f.answer, misses != nullptr ? f.arrival : plant::kAlwaysInTime);
      if (misses != nullptr && v != f.verdict)
        throw std::runtime_error(source + ": the replay's plant judged the answer to " +
                                 std::to_string(f.answer.seq) + " " + verdict_name(v) +
                                 ", the live plant " + verdict_name(f.verdict) +
                                 ": the record does not fit the run");
      in_flight.pop_front();
    }
  }
  if (schedule && schedule->used != misses->controls.size())
    throw std::runtime_error(source + ": " +
                             std::to_string(misses->controls.size() - schedule->used) +
                             " of the record's controls answer samples the replay's controller "
                             "never answered (unpublished or superseded): the record does not fit "
                             "the run");
  if (options.safety_json != nullptr)
    *options.safety_json = plant::safety_report_json(plant_node, plant);
  return t;
}

}  // namespace hddservo::scenario
