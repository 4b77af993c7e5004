// hddservo_controller: the controller process, triggered by each position sample (the servo-sector
// interrupt of a drive). Wiring only: the rules (reference table and held reference, answering the
// newest sample after a stall, validation, deadline accounting) are ControllerNode's
// (controller/controller_node.hpp), the waits processes/loop_timing.hpp's. The real-time thread
// hands every message that is there to the node (a backlog included), then answers the newest
// sample; --lockstep waits for r_k instead of holding the last reference.
#include <CLI/CLI.hpp>

#include "controller/law_plugin.hpp"
#include "processes/controller_process.hpp"
#include "processes/loop_timing.hpp"
#include "processes/miss_log.hpp"
#include "transport/translators.hpp"

using namespace hddservo;

int main(int argc, char** argv) {
  CLI::App app{"hddservo controller"};
  ControllerOptions o;
  o.add_to(app);
  CLI11_PARSE(app, argc, argv);
  log::setup("controller", o.process.log_level);
  return run_process("controller", [&] {
    const scenario::ScenarioSpec spec = scenario::load_scenario(o.process.scenario_path);
    // The law before the transport: a law plugin's library is opened from the host's file system,
    // which the shm transport's private mount namespace (its own /tmp) would hide.
    const PlantDesignModel design = scenario::build_design_model(spec);
    const std::unique_ptr<controller::ControlLaw> law = scenario::build_law(spec, design);
    ControllerMissLog misses(o.process.scenario_path);  // before the shm namespace
    transport::prepare_process_transport(hot_transport_kind(spec), "controller");
    controller::ControllerNode node(
        *law, scenario::controller_node_config(spec, o.lockstep, !o.hold_on_miss));
    const std::vector<transport::FaultSpec> faults = o.faults.parse("controller");
    transport::ControlFaultInjector corrupt(faults, last_faulted_seq(spec));
    const ClockedWait clocked_wait = controller_clocked_wait(spec, o.lockstep);
    LcmBus aux("controller", LcmBus::Use::send_only);
    const RtStatus rt = enter_realtime_or_warn("controller", spec.realtime.controller, !o.no_rt);
    const transport::HotBus bus =
        make_hot_bus(spec, "controller", transport::HotChannel::control, o.lockstep, faults);
    TimingReporter reporter("controller", kController, 0, rt.realtime());
    LoopCounters& count = reporter.counters;
    int64_t recv_ns = 0;
    // References first: a dispatch hands the node r_k (streamed lead_samples ahead) before y_k.
    // Clocked, they do not wake the controller (r_k is there when y_k wakes it: 22,800 wake-ups a
    // second at 26.4 kHz instead of 30,500); lockstep waits for r_k.
    transport::HotSubscription<hddservo::reference_t, ReferenceRun> references(
        *bus, transport::HotChannel::reference, count.wrong_type,
        [&](const ReferenceRun& r) { node.on_reference(r); },
        o.lockstep ? transport::Wake::on_message : transport::Wake::never);
    transport::HotSubscription<hddservo::position_t, MeasuredPosition> positions(
        *bus, transport::HotChannel::position, count.wrong_type,
        [&](const MeasuredPosition& y) { node.on_position(y, recv_ns = monotonic_ns()); });
    bus->advertise(transport::HotChannel::control);
    hddservo::control_t msg{};
    transport::reserve_arrays(msg);
    publish_event(aux, kController, "controller", "ready",
                  law->name() + " on " + design.info.name + (o.lockstep ? ", lockstep" : "") +
                      ", rt=" + (rt.realtime() ? "yes" : "no"));
    reporter.start(aux);
    alloc_counter::arm_this_thread();
    while (!g_stop_requested) {  // until SIGTERM from the launcher (after the plant has stopped)
      bus->dispatch(node.has_pending()
                        ? 0
                        : 50'000'000);  // everything that has come: the node keeps the newest
      if (!node.has_pending()) continue;
      if (o.lockstep)
        lockstep_wait(*bus, [&] { return node.reference_ready(); });  // r_k must come: wait for it
      const MeasuredPosition y = node.pending();
      const ControlAnswer& answer = node.answer();
      misses.record.on_answer(answer.seq, node.counts().superseded);
      o.inject_delay.apply(answer.seq);  // stress: an overrun
      const int64_t sent_ns = monotonic_ns();
      node.sent(sent_ns);
      transport::to_message(answer, msg);
      corrupt.apply(answer.seq, msg);
      bus->publish(transport::HotChannel::control, msg);
      reporter.push({answer.seq, recv_ns - y.t_sent_ns, sent_ns - recv_ns});
      count.store(controller_loop_counts(node.counts(), answer.seq));
      clocked_wait.wait(y.t_sample_ns, *bus, [&] { return node.has_pending(); });
    }
    alloc_counter::disarm_this_thread();
    reporter.stop();
    // The loop's count fails the run (summary.json); this names the plugin that made the
    // allocations.
    if (const std::string why = controller::plugin_allocation_failure(*law); !why.empty())
      spdlog::error("{}", why);
    publish_events(
        aux, kController, "controller",
        controller_end_events(node, count.wrong_type.load(), bus.fault_counts_json(), corrupt));
    misses.write(spec);
    return 0;
  });
}
