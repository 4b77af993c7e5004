// hddservo_plant: the plant emulator process, the loop's sample clock. Wiring only: the rules
// (first tick, which input to apply, miss/hold/ahead accounting, control validation) are
// PlantNode's (plant/plant_node.hpp), the clock's (which ticks are due, the controller's misses,
// the emulator's stalls) SampleClock's (plant/sample_clock.hpp). At t_k it hands the node the due
// ticks and publishes y_k on HDD_POSITION and the truth on HDD_TRUTH, over the scenario's
// hot-channel transport (shm or lcm). --lockstep replaces the clock by the controller: the plant
// waits for the control answering the last sample before it ticks, so a run over LCM equals `servo
// sim`.
#include <CLI/CLI.hpp>

#include "processes/plant_process.hpp"

using namespace hddservo;

int main(int argc, char** argv) {
  CLI::App app{"hddservo plant emulator (the sample clock)"};
  PlantOptions o;
  o.add_to(app);
  CLI11_PARSE(app, argc, argv);
  log::setup("plant", o.process.log_level);
  return run_process("plant", [&] {
    const scenario::ScenarioSpec spec = scenario::load_scenario(o.process.scenario_path);
    PlantMissLog misses(o.process.scenario_path);  // before the shm namespace hides its folder
    transport::prepare_process_transport(hot_transport_kind(spec), "plant");
    const std::unique_ptr<plant::PlantEmulator> emulator = scenario::build_plant(spec);
    plant::PlantNodeConfig node_config = scenario::plant_node_config(spec);
    if (o.lockstep)
      node_config.watchdog_samples = 0;  // the plant waits for every control: no watchdog
    plant::PlantNode node(*emulator, node_config);
    const std::vector<transport::FaultSpec> faults = o.faults.parse("plant");
    const plant::SensorFaultConfig sensor_config = sensor_fault_config(spec, faults);
    plant::SensorFault sensor(sensor_config);
    const int64_t period_ns = scenario::wall_period_ns(spec);
    LcmBus aux("plant");  // non-real-time side: timing reports, events and the reset command
    PlantSideThread side(aux, node, *emulator);
    // realtime.plant_clock: spin polls the clock on the plant's reserved CPU at SCHED_OTHER, nice
    // -20 (common/rt_loop.hpp). A lockstep or --no-rt run has no CPU of its own, so it sleeps.
    const bool spin = spec.realtime.plant_clock == PlantClock::spin && !o.no_rt && !o.lockstep;
    const RtStatus rt = enter_realtime_or_warn("plant", spec.realtime.plant.priority,
                                               spec.realtime.plant.cpu, !o.no_rt, spin);
    transport::FaultStage* position_faults =
        nullptr;  // real-time side, after SCHED_FIFO (LCM's thread inherits it)
    const auto bus = transport::with_channel_faults(
        transport::make_loop_transport(hot_transport_kind(spec), "plant", hot_wait_policy(spec),
                                       hot_delivery(o.lockstep)),
        faults, transport::HotChannel::position, spec.seed, last_faulted_seq(spec), spec.samples(),
        position_faults);
    TimingReporter reporter("plant", kPlant, o.lockstep ? 0 : period_ns, rt.realtime());
    LoopCounters& count = reporter.counters;
    ControlRing ring{
        *bus};  // controls are stamped on arrival (sample_clock.hpp control_arrival_ns)
    transport::HotSubscription<hddservo::control_t, ControlAnswer> controls(
        *bus, transport::HotChannel::control, count.wrong_type, [&](const ControlAnswer& c) {
          misses.record.on_control(
              c.seq, node.last_published(),
              node.on_control(c, o.lockstep ? plant::kAlwaysInTime
                                            : plant::control_arrival_ns(c.t_sent_ns, ring.looked_ns,
                                                                        monotonic_ns())));
        });
    bus->advertise(transport::HotChannel::position);
    bus->advertise(transport::HotChannel::truth);
    if (!bus->wait_for_subscribers(5.0) || !bus->wait_for_subscriptions(5.0))
      throw TransportError("plant: no controller on the hot channels within 5 s");
    TickPublisher out(*bus, node_config.launch_key);
    publish_started(aux, spec, o.lockstep, period_ns, rt, spin);
    reporter.start(aux);

    // Start-up is over: from here the loop must not allocate (counted) or log.
    plant::SampleClock clock(o.lockstep ? 0 : period_ns,
                             monotonic_ns() + static_cast<int64_t>(o.start_delay_s * 1e9));
    const int64_t early_wake_ns = o.lockstep ? 0 : std::llround(spec.realtime.early_wake_us * 1e3);
    const bool shared_cpu = controller_on_plant_cpu(spec, rt);
    plant::PlantWait since_sent = begin_wait(monotonic_ns());
    const int64_t loop_start_ns =
        o.lockstep ? monotonic_ns() : clock.tick_ns(0);  // before a stall moves t_0
    alloc_counter::arm_this_thread();
    bool lockstep_timeout = false;
    while (!g_stop_requested && !node.finished()) {
      const int64_t k = node.last_published() + 1;
      int64_t woke_ns = 0, last = k, arrival = plant::kAlwaysInTime;
      if (o.lockstep) {
        if ((lockstep_timeout = !wait_for_answer(node, *bus) && !g_stop_requested) ||
            g_stop_requested)
          break;
        woke_ns = monotonic_ns();
      } else {
        woke_ns = wait_for_tick(
            clock.tick_ns(k), early_wake_ns, spin, [&] { ring.take(); }, since_sent);
        ring.take();  // every control that has come
        // Held a period or more since y_{k-1} (a stall, the controller maybe frozen with it): the
        // world waited; wait out the rest of the period on the re-anchored clock (sample_clock.hpp
        // "The hold").
        while (clock.hold_over(k, woke_ns, plant::held_ns(since_sent, shared_cpu)) &&
               !g_stop_requested) {
          since_sent = begin_wait(woke_ns);
          woke_ns = wait_for_tick(
              clock.tick_ns(k), early_wake_ns, spin, [&] { ring.take(); }, since_sent);
          ring.take();
        }
        arrival = node.answer_arrival_ns();
        last = clock.last_due(k, woke_ns, arrival, spec.samples() - 1);
      }
      if (side.take_reset()) node.reset_retract();
      for (int64_t j = k; j <= last;
           ++j) {  // one tick, or the controller's missed ticks in wall time
        const int64_t t_j = o.lockstep ? woke_ns : clock.tick_ns(j);
        const plant::PlantSample* s = node.on_tick(j, o.lockstep ? plant::kNoDeadline : t_j);
        if (s == nullptr) break;
        misses.record.after_tick(j, node.in_force().seq, j == last);
        // Stamped just before y_j goes out: after it, a controller above the plant on its CPU runs,
        // and its time is its own. A stall: the world waits, and y_j carries the re-anchored t_j.
        if (!o.lockstep && j == last) {
          const int64_t out_ns = monotonic_ns();
          clock.settle(j, out_ns, arrival);
          since_sent = begin_wait(out_ns);
        }
        out.publish(j, o.lockstep ? t_j : clock.tick_ns(j), *s, sensor.apply(j, s->measured),
                    node.counts().deadline_misses,
                    node.in_force().seq == j - 1 ? &node.in_force() : nullptr, j == last);
        reporter.push({j, woke_ns - t_j, monotonic_ns() - woke_ns});
      }
      const plant::PlantNodeCounts& c = node.counts();
      count.store({.cycles = c.ticks,
                   .overruns = c.skipped,
                   .deadline_misses = c.deadline_misses,
                   .missing_inputs = c.deadline_misses,
                   .last_seq = node.last_published(),
                   .refused_inputs = c.refused()});
      side.note(node);
    }
    out.flush();
    const int64_t loop_wall_ns = monotonic_ns() - loop_start_ns;
    // Skipped samples: indices of this run that never ticked (a stop before the end is not an
    // overrun).
    if (!o.lockstep && !g_stop_requested)
      count.overruns.store(spec.samples() - node.counts().ticks, std::memory_order_relaxed);
    alloc_counter::disarm_this_thread();
    side.stop();
    reporter.stop();
    misses.write(spec, node);
    publish_end_of_run(aux, node, *emulator, clock, loop_wall_ns, count, position_faults,
                       sensor_config, sensor);
    if (lockstep_timeout)
      spdlog::error("lockstep: no control answering sample {} within 5 s; stopping",
                    node.last_published());
    return lockstep_timeout ? 4 : 0;
  });
}
