// hddservo_controller: the controller process. Triggered by each position sample (the servo-sector
// interrupt of a drive), it answers sample k with u_k before the plant's next sample instant t_{k+1}.
// References arrive ahead of need on HDD_REFERENCE, tagged by the sample they apply to, and are kept in
// a fixed table indexed by sample; a missing one is counted and the last reference is held (in lockstep
// mode the controller waits for it instead).
//
// The real-time thread does: poll the LCM socket, decode into preallocated messages, run the law,
// encode into a preallocated buffer, send. Timing reports go through an SPSC ring to a reporter thread.
#include <CLI/CLI.hpp>
#include <array>
#include <cmath>
#include <cstdio>

#include "common/lcm_process.hpp"
#include "common/lcm_timing.hpp"
#include "hddservo/control_t.hpp"
#include "hddservo/position_t.hpp"
#include "hddservo/reference_t.hpp"
#include "scenario/scenario.hpp"

using namespace hddservo;

namespace {

constexpr size_t kReferenceTable = 8192;  // must exceed the refgen's lead; power of two

struct ReferenceSlot {
  int64_t seq = -1;
  Reference ref;
};

// Busy-waits for `ns` on the calling thread: the stress tests' injected execution-time overrun.
void burn(int64_t ns) {
  const int64_t until = monotonic_ns() + ns;
  while (monotonic_ns() < until) {
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hddservo controller"};
  std::string scenario_path;
  bool lockstep = false, no_rt = false;
  int64_t inject_every = 0, inject_us = 0;
  app.add_option("scenario", scenario_path, "scenario YAML")->required()->check(CLI::ExistingFile);
  app.add_flag("--lockstep", lockstep, "wait for the reference of each sample instead of holding the last one");
  app.add_flag("--no-rt", no_rt, "do not ask for SCHED_FIFO / mlockall");
  app.add_option("--inject-delay-every", inject_every, "stress: every N samples, spend extra time in the loop")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--inject-delay-us", inject_us, "stress: the extra time [us] (at most 100000)")->check(CLI::Range(0, 100000));
  bool hold_on_miss = false;
  app.add_flag("--hold-on-miss", hold_on_miss, "send no control-ahead prediction: the plant holds u_k on a miss (A/B runs)");
  CLI11_PARSE(app, argc, argv);
  install_stop_handlers();
  die_with_parent();
  try {
    const scenario::ScenarioSpec spec = scenario::load_scenario(scenario_path);
    scenario::ScenarioParts parts = scenario::build_parts(spec);
    controller::ControlLaw& law = *parts.law;
    const plant::PlantInfo info = parts.plant->info();
    const auto period_ns = static_cast<int64_t>(std::llround(spec.sample_time_s * spec.realtime.time_scale * 1e9));

    LcmBus aux("controller", LcmBus::Use::send_only);
    const RtStatus rt =
        enter_realtime_or_warn("controller", spec.realtime.controller.priority, spec.realtime.controller.cpu, !no_rt);
    LcmBus bus("controller");
    TimingReporter reporter("controller", kController, 0, rt.realtime());
    LoopCounters& count = reporter.counters;

    static std::array<ReferenceSlot, kReferenceTable> refs;  // static: not on the stack, allocated at load
    Reference ahead[controller::kMaxAhead];
    hddservo::position_t pending{};
    bool have_pending = false;
    int64_t recv_ns = 0;
    using PosHandler = std::function<void(const hddservo::position_t*, const char*, int64_t)>;
    using RefHandler = std::function<void(const hddservo::reference_t*, const char*, int64_t)>;
    TypedSubscription<hddservo::position_t, PosHandler> pos_sub(bus, channel::position,
                                                                [&](const hddservo::position_t* m, const char*, int64_t) {
                                                                  if (m == nullptr) {
                                                                    count.wrong_type.fetch_add(1);
                                                                    return;
                                                                  }
                                                                  pending = *m;
                                                                  have_pending = true;
                                                                  recv_ns = monotonic_ns();
                                                                });
    TypedSubscription<hddservo::reference_t, RefHandler> ref_sub(
        bus, channel::reference, [&](const hddservo::reference_t* m, const char*, int64_t) {
          if (m == nullptr || m->seq < 0) {
            count.wrong_type.fetch_add(1);
            return;
          }
          // One message may cover a run of samples (a held target); the table is far longer than any run.
          const int64_t last = std::min(m->last_seq, m->seq + static_cast<int64_t>(kReferenceTable) - 1);
          for (int64_t q = m->seq; q <= last; ++q) {
            ReferenceSlot& slot = refs[static_cast<size_t>(q) & (kReferenceTable - 1)];
            slot.seq = q;
            slot.ref.position = m->position;
            slot.ref.velocity = m->velocity;
            slot.ref.current = m->current;
            slot.ref.feedforward = m->feedforward;
            slot.ref.target = m->target;
            slot.ref.seeking = m->seeking != 0;
            slot.ref.seek_id = m->seek_id;
          }
        });
    law.reset(spec.initial_position);
    Reference held;
    held.position = held.target = spec.initial_position;
    hddservo::control_t msg{};
    msg.sender_id = kController;
    publish_event(aux, kController, "controller", "ready",
                  law.name() + " on " + info.name + (lockstep ? ", lockstep" : "") + ", rt=" + (rt.realtime() ? "yes" : "no"));
    reporter.start(aux);
    int64_t answered = 0;
    alloc_counter::arm_this_thread();
    while (!g_stop_requested) {
      // Runs until SIGTERM from the launcher (after the plant has stopped).
      if (bus.handle_timeout(50) <= 0) continue;
      if (!have_pending) continue;
      const int64_t k = pending.seq;
      ReferenceSlot* slot = &refs[static_cast<size_t>(k) & (kReferenceTable - 1)];
      if (slot->seq != k && lockstep) {
        // Lockstep: the reference for k must come (the refgen streams ahead); wait for it.
        const int64_t give_up = monotonic_ns() + 5'000'000'000;
        while (slot->seq != k && !g_stop_requested && monotonic_ns() < give_up) bus.handle_timeout(100);
      }
      have_pending = false;
      controller::ControlInput in;
      in.seq = k;
      in.measured = pending.position;
      if (slot->seq == k) {
        held = slot->ref;
      } else {
        in.reference_missing = true;
        count.missing_inputs.fetch_add(1, std::memory_order_relaxed);
      }
      in.reference = held;
      // The references already here for k+1, k+2, ... (the refgen streams ahead), for control-ahead.
      in.ahead = ahead;
      in.ahead_count = 0;
      for (int h = 1; h <= controller::kMaxAhead; ++h) {
        const ReferenceSlot& s = refs[static_cast<size_t>(k + h) & (kReferenceTable - 1)];
        if (s.seq != k + h) break;
        ahead[h - 1] = s.ref;
        in.ahead_count = h;
      }
      controller::ControlOutput out;
      const controller::UpdateStatus status = law.update(in, out);
      if (status != controller::UpdateStatus::ok) count.bad_inputs.fetch_add(1, std::memory_order_relaxed);
      if (inject_every > 0 && k % inject_every == 0) burn(inject_us * 1000);
      msg.seq = k;
      msg.n_u = static_cast<int8_t>(out.n_u);
      for (int i = 0; i < controller::kMaxSubsteps; ++i) msg.u[i] = i < out.n_u ? out.u[i] : 0.0;
      msg.n_ahead = static_cast<int8_t>(hold_on_miss ? 0 : std::clamp(out.n_ahead, 0, controller::kMaxAhead));
      for (int h = 0; h < controller::kMaxAhead; ++h)
        for (int i = 0; i < controller::kMaxSubsteps; ++i) msg.u_ahead[h][i] = h < msg.n_ahead && i < out.n_u ? out.u_ahead[h][i] : 0.0;
      msg.reference = in.reference.position;
      msg.error = in.reference.position - in.measured;
      msg.mode = static_cast<int8_t>(out.mode);
      msg.saturated = out.saturated ? 1 : 0;
      msg.missing_refs = static_cast<int32_t>(count.missing_inputs.load(std::memory_order_relaxed));
      msg.t_mono_ns = monotonic_ns();
      bus.publish(channel::control, msg);
      ++answered;
      // Deadline: the plant applies this control at t_{k+1} = t_sample(k) + T'.
      if (!lockstep && msg.t_mono_ns > pending.t_sample_ns + period_ns)
        count.deadline_misses.fetch_add(1, std::memory_order_relaxed);
      reporter.push({k, recv_ns - pending.t_mono_ns, msg.t_mono_ns - recv_ns});
      count.cycles.store(answered, std::memory_order_relaxed);
      count.last_seq.store(k, std::memory_order_relaxed);
      count.allocations.store(alloc_counter::this_thread_count(), std::memory_order_relaxed);
    }
    alloc_counter::disarm_this_thread();
    reporter.stop();
    publish_event(aux, kController, "controller", "stopped",
                  "answered " + std::to_string(answered) + " samples, late " + std::to_string(count.deadline_misses.load()) +
                      ", missing references " + std::to_string(count.missing_inputs.load()) + ", bad inputs " +
                      std::to_string(count.bad_inputs.load()) + ", wrong-type messages " +
                      std::to_string(count.wrong_type.load()),
                  count.last_seq.load());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "controller: %s\n", e.what());
    return 2;
  }
}
