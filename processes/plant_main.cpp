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
    const RtStatus rt = enter_realtime_or_warn("plant", spec.realtime.plant, !o.no_rt, spin);
    // After SCHED_FIFO: LCM's receive thread inherits it.
    const transport::HotBus bus =
        make_hot_bus(spec, "plant", transport::HotChannel::position, o.lockstep, faults);
    TimingReporter reporter("plant", kPlant, o.lockstep ? 0 : period_ns, rt.realtime());
    LoopCounters& count = reporter.counters;
    PlantControls controls(*bus, node, o.lockstep, count.wrong_type, misses.record);
    connect_plant_channels(*bus);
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
    PlantTicks ticks{node, clock, out, sensor, reporter, misses.record, o.lockstep};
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
        woke_ns =
            wait_for_sample(clock, k, early_wake_ns, spin, shared_cpu, controls.ring, since_sent);
        arrival = node.answer_arrival_ns();
        last = clock.last_due(k, woke_ns, arrival, spec.samples() - 1);
      }
      if (side.take_reset()) node.reset_retract();
      ticks.run(k, last, woke_ns, arrival, since_sent);
      count.store(plant_loop_counts(node));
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
    publish_end_of_run(aux, node, *emulator, clock, loop_wall_ns, count, bus.fault_stage(),
                       sensor_config, sensor);
    misses.write(spec, node);
    if (lockstep_timeout)
      spdlog::error("lockstep: no control answering sample {} within 5 s; stopping",
                    node.last_published());
    return lockstep_timeout ? 4 : 0;
  });
}
