// hddservo_controller: the controller process, triggered by each position sample (the servo-sector
// interrupt of a drive). Wiring only: the rules (reference table and held reference, answering the
// newest sample after a stall, validation, deadline accounting) are ControllerNode's
// (controller/controller_node.hpp), the waits processes/loop_timing.hpp's. The real-time thread
// hands every message that is there to the node (a backlog included), then answers the newest
// sample; --lockstep waits for r_k instead of holding the last reference.
#include <CLI/CLI.hpp>

#include "controller/law_plugin.hpp"
#include "processes/fault_options.hpp"
#include "processes/hot_channels.hpp"
#include "processes/loop_timing.hpp"
#include "processes/miss_log.hpp"
#include "transport/control_faults.hpp"
#include "transport/timing_reporter.hpp"
#include "transport/translators.hpp"

using namespace hddservo;

int main(int argc, char** argv) {
  CLI::App app{"hddservo controller"};
  bool lockstep = false, no_rt = false, hold_on_miss = false;
  app.add_flag("--lockstep", lockstep,
               "wait for the reference of each sample instead of holding the last one");
  app.add_flag("--no-rt", no_rt, "do not ask for SCHED_FIFO / mlockall");
  InjectedDelayOptions inject_delay;
  inject_delay.add_to(app);
  app.add_flag("--hold-on-miss", hold_on_miss,
               "send no control-ahead prediction: the plant holds u_k on a miss (A/B runs)");
  ProcessOptions process_options;  // the launch's resolved scenario and --log-level
  process_options.add_to(app);
  LoopFaultOptions fault_options;  // control drop/dup/reorder, NaN and far-future controls
  fault_options.add_to(app);
  CLI11_PARSE(app, argc, argv);
  log::setup("controller", process_options.log_level);
  return run_process("controller", [&] {
    const scenario::ScenarioSpec spec = scenario::load_scenario(process_options.scenario_path);
    // The law before the transport: a law plugin's library is opened from the host's file system,
    // which the shm transport's private mount namespace (its own /tmp) would hide.
    const PlantDesignModel design = scenario::build_design_model(spec);
    const std::unique_ptr<controller::ControlLaw> law = scenario::build_law(spec, design);
    ControllerMissLog misses(process_options.scenario_path);  // before the shm namespace
    transport::prepare_process_transport(hot_transport_kind(spec), "controller");
    controller::ControllerNode node(
        *law, scenario::controller_node_config(spec, lockstep, !hold_on_miss));
    const std::vector<transport::FaultSpec> faults = fault_options.parse("controller");
    transport::ControlFaultInjector corrupt(faults, last_faulted_seq(spec));
    const ClockedWait clocked_wait = controller_clocked_wait(spec, lockstep);
    LcmBus aux("controller", LcmBus::Use::send_only);
    const RtStatus rt = enter_realtime_or_warn("controller", spec.realtime.controller, !no_rt);
    const transport::HotBus bus =
        make_hot_bus(spec, "controller", transport::HotChannel::control, lockstep, faults);
    TimingReporter reporter("controller", kController, 0, rt.realtime());
    LoopCounters& count = reporter.counters;
    int64_t recv_ns = 0;
    // References first: a dispatch hands the node r_k (streamed lead_samples ahead) before y_k.
    // Clocked, they do not wake the controller (r_k is there when y_k wakes it: 22,800 wake-ups a
    // second at 26.4 kHz instead of 30,500); lockstep waits for r_k.
    transport::HotSubscription<hddservo::reference_t, ReferenceRun> references(
        *bus, transport::HotChannel::reference, count.wrong_type,
        [&](const ReferenceRun& r) { node.on_reference(r); },
        lockstep ? transport::Wake::on_message : transport::Wake::never);
    transport::HotSubscription<hddservo::position_t, MeasuredPosition> positions(
        *bus, transport::HotChannel::position, count.wrong_type,
        [&](const MeasuredPosition& y) { node.on_position(y, recv_ns = monotonic_ns()); });
    bus->advertise(transport::HotChannel::control);
    hddservo::control_t msg{};
    transport::reserve_arrays(msg);
    publish_event(aux, kController, "controller", "ready",
                  law->name() + " on " + design.info.name + (lockstep ? ", lockstep" : "") +
                      ", rt=" + (rt.realtime() ? "yes" : "no"));
    reporter.start(aux);
    alloc_counter::arm_this_thread();
    while (!g_stop_requested) {  // until SIGTERM from the launcher (after the plant has stopped)
      bus->dispatch(node.has_pending()
                        ? 0
                        : 50'000'000);  // everything that has come: the node keeps the newest
      if (!node.has_pending()) continue;
      if (lockstep)
        lockstep_wait(*bus, [&] { return node.reference_ready(); });  // r_k must come: wait for it
      const MeasuredPosition y = node.pending();
      const ControlAnswer& answer = node.answer();
      misses.record.on_answer(answer.seq, node.counts().superseded);
      inject_delay.apply(answer.seq);  // stress: an overrun
      const int64_t sent_ns = monotonic_ns();
      node.sent(sent_ns);
      transport::to_message(answer, msg);
      corrupt.apply(answer.seq, msg);
      bus->publish(transport::HotChannel::control, msg);
      reporter.push({answer.seq, recv_ns - y.t_sent_ns, sent_ns - recv_ns});
      const controller::ControllerNodeCounts& c = node.counts();
      count.store({.cycles = c.answered,
                   .deadline_misses = c.late,
                   .missing_inputs = c.missing_references,
                   .last_seq = answer.seq,
                   .bad_inputs = c.bad_inputs,
                   .refused_inputs = c.refused_positions() + c.refused_references(),
                   .skipped_inputs = c.superseded});
      clocked_wait.wait(y.t_sample_ns, *bus, [&] { return node.has_pending(); });
    }
    alloc_counter::disarm_this_thread();
    reporter.stop();
    misses.write(spec);
    // The loop's count fails the run (summary.json); this names the plugin that made the
    // allocations.
    if (const std::string why = controller::plugin_allocation_failure(*law); !why.empty())
      spdlog::error("{}", why);
    // The node's counts by cause, for summary.json's faults.observed.controller (servo stress
    // --fault).
    publish_event(aux, kController, "controller", "counts",
                  controller::counts_json(node.counts(), count.wrong_type.load()),
                  node.last_answered());
    if (bus.fault_stage() != nullptr)
      publish_event(aux, kController, "controller", "fault_counts", bus.fault_counts_json());
    if (corrupt.active())
      publish_event(aux, kController, "controller", "fault_counts", corrupt.counts_json());
    publish_event(aux, kController, "controller", "stopped",
                  controller::describe(node.counts()) + ", wrong-type messages " +
                      std::to_string(count.wrong_type.load()),
                  node.last_answered());
    return 0;
  });
}
