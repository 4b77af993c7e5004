// hddservo_plant: the plant emulator process, the loop's sample clock. Wiring only: the rules (first
// tick, which input to apply, miss/hold/ahead accounting, control validation) are PlantNode's
// (plant/plant_node.hpp). At t_k = t_0 + k T' it hands the node the tick and publishes y_k on
// HDD_POSITION and the truth on HDD_TRUTH, over the scenario's hot-channel transport (shm or lcm). --lockstep replaces the clock by the controller: the plant
// waits for the control answering the last sample before it ticks, so a run over LCM equals `servo sim`.
#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <functional>
#include <nlohmann/json.hpp>
#include <thread>

#include "plant/plant_node.hpp"
#include "plant/sensor_fault.hpp"
#include "processes/fault_options.hpp"
#include "processes/hot_channels.hpp"
#include "scenario/scenario.hpp"
#include "transport/fault_stage.hpp"
#include "transport/process.hpp"
#include "transport/timing_reporter.hpp"
#include "transport/translators.hpp"

using namespace hddservo;

int main(int argc, char** argv) {
  CLI::App app{"hddservo plant emulator (the sample clock)"};
  std::string scenario_path;
  bool lockstep = false, no_rt = false;
  double start_delay_s = 0.2;
  app.add_option("scenario", scenario_path, "scenario YAML")->required();
  app.add_flag("--lockstep", lockstep, "wait for each control instead of the clock");
  app.add_flag("--no-rt", no_rt, "do not ask for SCHED_FIFO / mlockall");
  app.add_option("--start-delay", start_delay_s, "seconds between start-up and sample 0");
  HotChannelOptions hot_options;
  hot_options.add_to(app);
  LoopFaultOptions fault_options;  // position drop/dup/reorder, stuck sensor, glitch
  fault_options.add_to(app);
  CLI11_PARSE(app, argc, argv);
  log::setup("plant", hot_options.log_level);
  return run_process("plant", [&] {
    const scenario::ScenarioSpec spec = scenario::load_scenario(scenario_path, hot_options.overrides());
    transport::prepare_process_transport(hot_transport_kind(spec), "plant");
    const std::unique_ptr<plant::PlantEmulator> emulator = scenario::build_plant(spec);
    plant::PlantNodeConfig node_config = scenario::plant_node_config(spec);
    if (lockstep) node_config.watchdog_samples = 0;  // the plant waits for every control: no watchdog
    plant::PlantNode node(*emulator, node_config);
    const std::vector<transport::FaultSpec> faults = fault_options.parse("plant");
    plant::SensorFaultConfig sensor_config;
    for (const auto& f : faults) {
      if (f.kind == transport::FaultKind::stuck_sensor) {
        sensor_config.stuck_from = fault_sample(spec, f.at_s);
        sensor_config.stuck_samples = std::max<int64_t>(1, fault_sample(spec, f.duration_s));
      } else if (f.kind == transport::FaultKind::glitch) {
        sensor_config.glitch_at = fault_sample(spec, f.at_s);
        sensor_config.glitch_offset = f.offset;
      }
    }
    plant::SensorFault sensor(sensor_config);
    const int64_t period_ns = scenario::wall_period_ns(spec);

    LcmBus aux("plant");  // non-real-time side: timing reports, events and the reset command
    // Safety events (the retract's latch and park) leave from this non-real-time thread, created before
    // SCHED_FIFO so it stays SCHED_OTHER; the loop only stores the samples in atomics. The node's latch
    // fields it reads are written before the release store of latched_seq and stay fixed until a reset.
    // The thread also takes the explicit reset that releases a latched retract (HDD_PLANT_RESET, from the
    // launcher's sender id) and hands it to the loop, which applies it at its next tick.
    std::atomic<int64_t> latched_seq{-1}, parked_seq{-1};
    std::atomic<bool> loop_done{false}, reset_requested{false};
    TypedSubscription<hddservo::seek_command_t, std::function<void(const hddservo::seek_command_t*, const char*, int64_t)>>
        resets(aux, channel::plant_reset, [&](const hddservo::seek_command_t* m, const char*, int64_t) {
          if (m != nullptr && m->sender_id == kLauncher) reset_requested.store(true, std::memory_order_release);
        });
    std::thread safety_events([&] {
      int64_t told_latch = -1, told_park = -1;
      while (!loop_done.load(std::memory_order_acquire)) {
        aux.handle_timeout(2);
        if (const int64_t k = latched_seq.load(std::memory_order_acquire); k != told_latch && k >= 0)
          publish_event(aux, kPlant, "plant", "fault", plant::describe_retract(node, *emulator), told_latch = k);
        if (const int64_t k = parked_seq.load(std::memory_order_acquire); k != told_park && k >= 0)
          publish_event(aux, kPlant, "plant", "parked", "the head is on the ramp at sample " + std::to_string(k), told_park = k);
      }
    });
    // realtime.plant_clock: spin polls the clock on the plant's reserved CPU at SCHED_OTHER, nice -20
    // (common/rt_loop.hpp). A lockstep or --no-rt run has no CPU of its own, so it sleeps.
    const bool spin = spec.realtime.plant_clock == "spin" && !no_rt && !lockstep;
    const RtStatus rt = enter_realtime_or_warn("plant", spec.realtime.plant.priority, spec.realtime.plant.cpu, !no_rt, spin);
    // Real-time side (created after SCHED_FIFO: an LCM receive thread inherits it).
    transport::FaultStage* position_faults = nullptr;
    const auto bus = transport::with_channel_faults(
        transport::make_loop_transport(hot_transport_kind(spec), "plant", hot_wait_policy(spec),
                                      hot_delivery(lockstep)), faults,
        transport::HotChannel::position, spec.seed, last_faulted_seq(spec), spec.samples(), position_faults);
    TimingReporter reporter("plant", kPlant, lockstep ? 0 : period_ns, rt.realtime());
    LoopCounters& count = reporter.counters;
    transport::HotSubscription<hddservo::control_t, ControlAnswer> controls(
        *bus, transport::HotChannel::control, count.wrong_type, [&](const ControlAnswer& c) { node.on_control(c); });
    bus->advertise(transport::HotChannel::position);
    bus->advertise(transport::HotChannel::truth);
    if (!bus->wait_for_subscribers(5.0) || !bus->wait_for_subscriptions(5.0))
      throw TransportError("plant: no controller on the hot channels within 5 s");
    hddservo::position_t pos{};
    transport::TruthBatcher truth(kPlant, node_config.launch_key);
    auto publish_truth = [&](hddservo::plant_truth_t* batch) {
      if (batch == nullptr) return;
      batch->t_mono_ns = monotonic_ns();
      bus->publish(transport::HotChannel::truth, *batch);
    };
    publish_event(aux, kPlant, "plant", "started",
                  std::string(lockstep ? "lockstep" : "clocked") + ", " + std::to_string(spec.samples()) +
                      " samples, period " + std::to_string(period_ns) + " ns, rt=" + (rt.realtime() ? "yes" : "no") +
                      (spin ? ", spinning" : ""));
    reporter.start(aux);

    // Start-up is over: from here the loop must not allocate (counted) or log.
    const int64_t t0 = monotonic_ns() + static_cast<int64_t>(start_delay_s * 1e9);
    PeriodicClock clock(lockstep ? 1 : period_ns, t0, lockstep ? 0 : std::llround(spec.realtime.early_wake_us * 1e3),
                        spin ? PeriodicClock::Wait::spin : PeriodicClock::Wait::sleep);
    alloc_counter::arm_this_thread();
    bool lockstep_timeout = false;
    while (!g_stop_requested && !node.finished()) {
      PeriodicClock::Tick tick;
      if (lockstep) {
        // Wait for the control answering the last sample (5 s: a stalled controller is an error, not a miss).
        const int64_t give_up = monotonic_ns() + 5'000'000'000;
        while (node.started() && !node.answered() && !g_stop_requested && monotonic_ns() < give_up)
          bus->dispatch(100'000'000);
        if (node.started() && !node.answered()) {
          lockstep_timeout = !g_stop_requested;
          break;
        }
        tick.index = node.last_published() + 1;
        tick.woke_ns = tick.intended_ns = monotonic_ns();
      } else {
        tick = clock.wait_next();
        const int64_t k = node.sample_for_tick(tick.index);  // an overrun past the end: the last sample, late
        tick.intended_ns -= (tick.index - k) * period_ns;
        tick.index = k;
        bus->dispatch(0);  // every control that has come
      }
      if (reset_requested.exchange(false, std::memory_order_acq_rel)) node.reset_retract();
      // For the truth batch: the sample before this one and the control answering it, if it came in time.
      const int64_t previous = node.last_published();
      const bool answered = node.answered();
      const plant::PlantSample* s = node.on_tick(tick.index);
      if (s == nullptr) break;
      const double measured = sensor.apply(tick.index, s->measured);
      transport::to_message({tick.index, kPlant, monotonic_ns(), tick.intended_ns, measured,
                             static_cast<int32_t>(node.counts().deadline_misses), node_config.launch_key},
                            pos);
      bus->publish(transport::HotChannel::position, pos);
      publish_truth(truth.add(tick.index, *s, measured, previous, answered ? &node.held() : nullptr));
      reporter.push({tick.index, tick.late_ns, monotonic_ns() - tick.woke_ns});
      const plant::PlantNodeCounts& c = node.counts();
      count.store({.cycles = c.ticks, .overruns = c.skipped, .deadline_misses = c.deadline_misses,
                   .missing_inputs = c.deadline_misses, .last_seq = tick.index, .refused_inputs = c.refused()});
      latched_seq.store(node.retracting() ? node.safety().latched_seq : -1, std::memory_order_release);
      parked_seq.store(node.safety().parked_seq, std::memory_order_release);
    }
    publish_truth(truth.flush());
    // Skipped samples: indices of this run that never ticked (a stop before the end is not an overrun).
    if (!lockstep && !g_stop_requested) count.overruns.store(spec.samples() - node.counts().ticks, std::memory_order_relaxed);
    alloc_counter::disarm_this_thread();
    loop_done.store(true, std::memory_order_release);
    safety_events.join();
    reporter.stop();
    publish_event(aux, kPlant, "plant", "safety", plant::safety_report_json(node, *emulator), node.last_published());
    {  // the node's counts by cause, for summary.json's faults.observed.plant (servo stress --fault)
      nlohmann::json counts = nlohmann::json::parse(plant::counts_json(node.counts()));
      counts["wrong_type"] = count.wrong_type.load();
      publish_event(aux, kPlant, "plant", "counts", counts.dump(), node.last_published());
    }
    if (position_faults != nullptr)
      publish_event(aux, kPlant, "plant", "fault_counts", transport::fault_counts_json("plant", *position_faults));
    if (sensor_config.stuck_from >= 0 || sensor_config.glitch_at >= 0) {
      const plant::SensorFaultCounts& c = sensor.counts();
      publish_event(aux, kPlant, "plant", "fault_counts",
                    nlohmann::json{{"injector", "plant"}, {"sensor", true}, {"stuck_from", sensor_config.stuck_from},
                                   {"stuck_samples", c.stuck}, {"frozen_value", c.frozen_value},
                                   {"glitch_at", sensor_config.glitch_at}, {"glitch_offset", sensor_config.glitch_offset},
                                   {"glitched", c.glitched}, {"glitched_seq", c.glitched_seq}}
                        .dump());
    }
    publish_event(aux, kPlant, "plant", "stopped",
                  "last sample " + std::to_string(node.last_published()) + ", " + plant::describe(node.counts()) +
                      ", wrong-type messages " + std::to_string(count.wrong_type.load()),
                  node.last_published());
    if (lockstep_timeout) {
      spdlog::error("lockstep: no control answering sample {} within 5 s; stopping", node.last_published());
      return 4;
    }
    return 0;
  });
}
