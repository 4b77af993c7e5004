// hddservo_plant: the plant emulator process. It is the sample clock (DESIGN.md, "Messages and timing"):
// at t_k = t_0 + k T' (T' = T * time_scale) it applies the newest control answering sample k-1, or holds
// the last input and counts a deadline miss, advances the model one period, and publishes the measured
// position (HDD_POSITION) and the truth (HDD_TRUTH) for sample k.
//
// Lockstep mode (--lockstep) replaces the clock by the controller: the plant waits for the control
// answering k-1 before it advances, so a run over LCM equals `servo sim` bit for bit.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>

#include "common/lcm_process.hpp"
#include "common/lcm_timing.hpp"
#include "hddservo/control_t.hpp"
#include "hddservo/plant_truth_t.hpp"
#include "hddservo/position_t.hpp"
#include "scenario/scenario.hpp"

using namespace hddservo;

namespace {

struct ControlSlot {
  int64_t seq = -1;
  controller::ControlOutput out;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hddservo plant emulator (the sample clock)"};
  std::string scenario_path;
  bool lockstep = false, no_rt = false;
  std::optional<double> duration;
  double start_delay_s = 0.2;
  app.add_option("scenario", scenario_path, "scenario YAML")->required()->check(CLI::ExistingFile);
  app.add_flag("--lockstep", lockstep, "wait for each control instead of the clock");
  app.add_flag("--no-rt", no_rt, "do not ask for SCHED_FIFO / mlockall");
  app.add_option("--duration", duration, "override duration_s [s]")->check(CLI::PositiveNumber);
  app.add_option("--start-delay", start_delay_s, "seconds between start-up and sample 0");
  CLI11_PARSE(app, argc, argv);
  install_stop_handlers();
  die_with_parent();
  try {
    scenario::Overrides o;
    o.duration_s = duration;
    const scenario::ScenarioSpec spec = scenario::load_scenario(scenario_path, o);
    scenario::ScenarioParts parts = scenario::build_parts(spec);
    plant::PlantEmulator& emulator = *parts.plant;
    const int64_t n_samples = spec.samples();
    const auto period_ns = static_cast<int64_t>(std::llround(spec.sample_time_s * spec.realtime.time_scale * 1e9));

    LcmBus aux("plant", LcmBus::Use::send_only);  // non-real-time side: timing reports and events
    const RtStatus rt = enter_realtime_or_warn("plant", spec.realtime.plant.priority, spec.realtime.plant.cpu, !no_rt);
    LcmBus bus("plant");  // real-time side (created after SCHED_FIFO so LCM's receive thread inherits it)
    TimingReporter reporter("plant", kPlant, lockstep ? 0 : period_ns, rt.realtime());
    LoopCounters& count = reporter.counters;

    // The newest control per answered sample; the callback only copies fixed-size data.
    ControlSlot newest;
    int64_t wrong_type = 0, late_controls = 0;
    TypedSubscription<hddservo::control_t, std::function<void(const hddservo::control_t*, const char*, int64_t)>> sub(
        bus, channel::control, [&](const hddservo::control_t* m, const char*, int64_t) {
          if (m == nullptr) {
            ++wrong_type;
            return;
          }
          if (m->seq < newest.seq) {
            ++late_controls;
            return;
          }
          newest.seq = m->seq;
          newest.out.n_u = std::clamp<int>(m->n_u, 1, controller::kMaxSubsteps);
          for (int i = 0; i < controller::kMaxSubsteps; ++i) newest.out.u[i] = m->u[i];
          newest.out.n_ahead = std::clamp<int>(m->n_ahead, 0, controller::kMaxAhead);
          for (int h = 0; h < controller::kMaxAhead; ++h)
            for (int i = 0; i < controller::kMaxSubsteps; ++i) newest.out.u_ahead[h][i] = m->u_ahead[h][i];
        });

    hddservo::position_t pos{};
    pos.sender_id = kPlant;
    hddservo::plant_truth_t truth{};
    truth.sender_id = kPlant;
    constexpr int kTruthBatch = 25;  // entries per plant_truth_t
    auto flush_truth = [&] {
      if (truth.n == 0) return;
      truth.t_mono_ns = monotonic_ns();
      bus.publish(channel::truth, truth);
      truth.n = 0;
    };
    // seq is the clock's sample index k; after an emulator overrun it runs ahead of the model's step count.
    auto publish_sample = [&](const plant::PlantSample& s, int64_t seq, int64_t intended_ns) {
      pos.seq = seq;
      pos.t_sample_ns = intended_ns;
      pos.position = s.measured;
      pos.misses = static_cast<int32_t>(emulator.misses());
      pos.t_mono_ns = monotonic_ns();
      bus.publish(channel::position, pos);
      // Truth for the samples skipped by an overrun is not published: a gap starts a new batch.
      if (truth.n > 0 && truth.seq + truth.n != seq) flush_truth();
      if (truth.n == 0) truth.seq = seq;
      const int i = truth.n++;
      truth.true_position[i] = s.true_position;
      truth.velocity[i] = s.velocity;
      truth.applied_u[i] = s.applied_u;
      truth.sensor_noise[i] = s.sensor_noise;
      truth.output_disturbance[i] = s.output_disturbance;
      truth.input_disturbance[i] = s.input_disturbance;
      truth.control_missed[i] = s.control_missed ? 1 : 0;
      if (truth.n == kTruthBatch) flush_truth();
    };

    publish_event(aux, kPlant, "plant", "started",
                  std::string(lockstep ? "lockstep" : "clocked") + ", " + std::to_string(n_samples) + " samples, period " +
                      std::to_string(period_ns) + " ns, rt=" + (rt.realtime() ? "yes" : "no"));
    reporter.start(aux);

    // Start-up is over: from here the loop must not allocate (counted) or log.
    const int64_t t0 = monotonic_ns() + static_cast<int64_t>(start_delay_s * 1e9);
    PeriodicClock clock(lockstep ? 1 : period_ns, t0);
    alloc_counter::arm_this_thread();
    const plant::PlantSample* s = nullptr;
    int64_t last_published = 0;  // the sample whose answer the next step applies
    bool lockstep_timeout = false;
    if (lockstep) {
      s = &emulator.start(spec.initial_position);
      publish_sample(*s, 0, monotonic_ns());
    }
    for (int64_t k = lockstep ? 1 : 0; k < n_samples && !g_stop_requested;) {
      int64_t woke = 0, intended = 0, late = 0;
      if (lockstep) {
        // Wait for the control answering k-1 (5 s: a stalled controller is an error, not a miss).
        const int64_t give_up = monotonic_ns() + 5'000'000'000;
        while (newest.seq < k - 1 && !g_stop_requested && monotonic_ns() < give_up) bus.handle_timeout(100);
        if (newest.seq < k - 1) {
          lockstep_timeout = !g_stop_requested;
          break;
        }
        woke = intended = monotonic_ns();
      } else {
        const PeriodicClock::Tick tick = clock.wait_next();
        woke = tick.woke_ns;
        intended = tick.intended_ns;
        late = tick.late_ns;
        k = tick.index;
        if (k >= n_samples) break;
        while (bus.handle_timeout(0) > 0) {
        }
        if (k == 0) {
          s = &emulator.start(spec.initial_position);
          publish_sample(*s, 0, intended);
          reporter.push({k, late, monotonic_ns() - woke});
          count.cycles.fetch_add(1, std::memory_order_relaxed);
          count.last_seq.store(0, std::memory_order_relaxed);
          ++k;
          continue;
        }
        // Periods skipped by a late wake-up of the emulator itself are an emulation fault, not a late
        // controller: their sample indices are skipped (and counted as overruns) but the model does not
        // run on through them with an input no controller chose. The model advances one period per
        // published sample; the newest control is applied if it answers the last published sample.
        count.overruns.store(clock.overruns(), std::memory_order_relaxed);
      }
      s = &emulator.step(newest.seq == last_published ? &newest.out : nullptr);
      publish_sample(*s, k, intended);
      last_published = k;
      const int64_t done = monotonic_ns();
      reporter.push({k, late, done - woke});
      count.cycles.fetch_add(1, std::memory_order_relaxed);
      count.last_seq.store(k, std::memory_order_relaxed);
      count.deadline_misses.store(emulator.misses(), std::memory_order_relaxed);
      count.missing_inputs.store(emulator.misses(), std::memory_order_relaxed);
      count.allocations.store(alloc_counter::this_thread_count(), std::memory_order_relaxed);
      ++k;
    }
    flush_truth();
    // Overruns: the sample indices of this run that were skipped (a skip past the last sample is not one).
    if (!lockstep && !g_stop_requested) count.overruns.store(n_samples - count.cycles.load(), std::memory_order_relaxed);
    alloc_counter::disarm_this_thread();
    reporter.stop();
    const int64_t last = count.last_seq.load();
    publish_event(aux, kPlant, "plant", "stopped",
                  "last sample " + std::to_string(last) + ", deadline misses " + std::to_string(emulator.misses()) +
                      ", overruns " + std::to_string(count.overruns.load()) + ", late controls " + std::to_string(late_controls) +
                      ", wrong-type messages " + std::to_string(wrong_type),
                  last);
    if (lockstep_timeout) {
      std::fprintf(stderr, "plant: lockstep: no control answering sample %lld within 5 s; stopping\n",
                   static_cast<long long>(last));
      return 4;
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "plant: %s\n", e.what());
    return 2;
  }
}
