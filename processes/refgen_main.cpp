// hddservo_refgen: the reference-generator process. Wiring only: seek admission and streaming are
// RefgenNode's (refgen/refgen_node.hpp). The main thread takes seek commands (planning allocates,
// so it is not real-time) and answers each with a seek_accepted or seek_rejected event that says
// why (processes/refgen_commands.hpp); the real-time thread streams references on each position
// sample. A bad command never stops the loop.
#include <CLI/CLI.hpp>

#include "processes/loop_timing.hpp"
#include "processes/refgen_commands.hpp"
#include "processes/refgen_process.hpp"
#include "processes/started_thread.hpp"
#include "transport/translators.hpp"

using namespace hddservo;

int main(int argc, char** argv) {
  CLI::App app{"hddservo reference generator"};
  RefgenOptions o;
  o.add_to(app);
  CLI11_PARSE(app, argc, argv);
  log::setup("refgen", o.process.log_level);
  return run_process("refgen", [&] {
    const scenario::ScenarioSpec spec = scenario::load_scenario(o.process.scenario_path);
    transport::prepare_process_transport(hot_transport_kind(spec), "refgen");  // before any thread
    const PlantDesignModel design = scenario::build_design_model(spec);
    const std::unique_ptr<refgen::SeekPlanner> planner = scenario::build_planner(spec, design);
    refgen::RefgenNode node(*planner, design.info, scenario::refgen_node_config(spec, o.lockstep));
    const std::vector<transport::FaultSpec> faults = o.faults.parse("refgen");
    std::string reference_fault_counts;  // the fault stage's report, made once the loop is over
    LcmBus aux("refgen");
    RefgenCommands commands(aux, node,
                            spec.realtime.lead_samples);  // seek commands, the go: on this thread
    TimingReporter reporter("refgen", kRefgen, 0, false);
    LoopCounters& count = reporter.counters;

    // Real-time thread: positions in, references out; it starts streaming on the launcher's go.
    StartedThread rt_thread([&](const std::function<void()>& started) {
      const RtStatus rt = enter_realtime_or_warn("refgen", spec.realtime.refgen, !o.no_rt);
      const transport::HotBus bus =
          make_hot_bus(spec, "refgen", transport::HotChannel::reference, o.lockstep, faults);
      hddservo::reference_t msg{};
      auto emit = [&](const ReferenceRun& run) {
        transport::to_message(run, msg);
        msg.t_mono_ns = monotonic_ns();
        bus->publish(transport::HotChannel::reference, msg);
      };
      MeasuredPosition y;
      int64_t recv_ns = 0;
      bool have_position = false;
      transport::HotSubscription<hddservo::position_t, MeasuredPosition> positions(
          *bus, transport::HotChannel::position, count.wrong_type, [&](const MeasuredPosition& m) {
            if (!node.on_position(m, recv_ns = monotonic_ns(), emit)) return;
            y = m;
            have_position = true;
          });
      bus->advertise(transport::HotChannel::reference);
      // The controller (started first) must see the first window: wait until it is connected.
      if (!bus->wait_for_subscribers(5.0))
        throw TransportError("refgen: no controller on HDD_REFERENCE within 5 s");
      reporter.set_realtime(rt.realtime());
      started();
      // Every start-up seek is submitted before the go: r_0 .. r_lead reach the controller before
      // y_0.
      commands.wait_for_go();
      node.start_streaming(emit);
      commands.streaming();
      InputPoll poll(refgen_poll_period_ns(spec, o.lockstep),
                     monotonic_ns());  // clocked: not a wake per position
      alloc_counter::arm_this_thread();
      while (!g_stop_requested) {
        poll.dispatch(*bus);
        if (!have_position) continue;
        have_position = false;
        reporter.push({y.seq, recv_ns - y.t_sent_ns, monotonic_ns() - recv_ns});
        count.store(refgen_loop_counts(node.counts(), y.seq));
      }
      alloc_counter::disarm_this_thread();
      reference_fault_counts = bus.fault_counts_json();
    });
    rt_thread.wait_started();

    // Non-real-time side: seek commands and the launcher's go.
    publish_event(aux, kRefgen, "refgen", "ready",
                  planner->name() + " profiles, lead " +
                      std::to_string(spec.realtime.lead_samples) + " samples");
    reporter.start(aux);
    while (!g_stop_requested) commands.handle(20);
    rt_thread.join();
    reporter.stop();
    if (!reference_fault_counts.empty())
      publish_event(aux, kRefgen, "refgen", "fault_counts", reference_fault_counts);
    publish_event(aux, kRefgen, "refgen", "stopped", refgen::describe(node.counts()));
    return 0;
  });
}
