// hddservo_controller: the controller process, triggered by each position sample (the servo-sector
// interrupt of a drive). Wiring only: the rules (reference table and held reference, answering the
// newest sample after a stall, validation, deadline accounting) are ControllerNode's
// (controller/controller_node.hpp). The real-time thread waits on its hot channels (shm or lcm), hands
// every message that is there to the node (a backlog after a stall included), then answers the newest
// sample; --lockstep waits for r_k before answering instead of holding the last reference.
#include <CLI/CLI.hpp>
#include <functional>

#include "controller/controller_node.hpp"
#include "processes/hot_channels.hpp"
#include "scenario/scenario.hpp"
#include "transport/process.hpp"
#include "transport/timing_reporter.hpp"
#include "transport/translators.hpp"

using namespace hddservo;

namespace {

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
  bool lockstep = false, no_rt = false, hold_on_miss = false;
  int64_t inject_every = 0, inject_us = 0;
  app.add_option("scenario", scenario_path, "scenario YAML")->required()->check(CLI::ExistingFile);
  app.add_flag("--lockstep", lockstep, "wait for the reference of each sample instead of holding the last one");
  app.add_flag("--no-rt", no_rt, "do not ask for SCHED_FIFO / mlockall");
  app.add_option("--inject-delay-every", inject_every, "stress: every N samples, spend extra time in the loop")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--inject-delay-us", inject_us, "stress: the extra time [us] (at most 100000)")->check(CLI::Range(0, 100000));
  app.add_flag("--hold-on-miss", hold_on_miss, "send no control-ahead prediction: the plant holds u_k on a miss (A/B runs)");
  HotChannelOptions hot_options;
  hot_options.add_to(app);
  CLI11_PARSE(app, argc, argv);
  log::setup("controller", hot_options.log_level);
  return run_process("controller", [&] {
    const scenario::ScenarioSpec spec = scenario::load_scenario(scenario_path, hot_options.overrides());
    transport::prepare_process_transport(hot_transport_kind(spec), "controller");
    const PlantDesignModel design = scenario::build_design_model(spec);
    const std::unique_ptr<controller::ControlLaw> law = scenario::build_law(spec, design);
    controller::ControllerNode node(*law, scenario::controller_node_config(spec, lockstep, !hold_on_miss));

    LcmBus aux("controller", LcmBus::Use::send_only);
    const RtStatus rt =
        enter_realtime_or_warn("controller", spec.realtime.controller.priority, spec.realtime.controller.cpu, !no_rt);
    const auto bus = transport::make_loop_transport(hot_transport_kind(spec), "controller", hot_wait_policy(spec));
    TimingReporter reporter("controller", kController, 0, rt.realtime());
    LoopCounters& count = reporter.counters;
    int64_t recv_ns = 0;
    // References first: a dispatch hands the node r_k (streamed ahead) before y_k.
    transport::HotSubscription<hddservo::reference_t, ReferenceRun> references(
        *bus, transport::HotChannel::reference, count.wrong_type, [&](const ReferenceRun& r) { node.on_reference(r); });
    transport::HotSubscription<hddservo::position_t, MeasuredPosition> positions(
        *bus, transport::HotChannel::position, count.wrong_type, [&](const MeasuredPosition& y) {
          recv_ns = monotonic_ns();
          node.on_position(y, recv_ns);
        });
    bus->advertise(transport::HotChannel::control);
    hddservo::control_t msg{};
    transport::reserve_arrays(msg);
    publish_event(aux, kController, "controller", "ready",
                  law->name() + " on " + design.info.name + (lockstep ? ", lockstep" : "") +
                      ", rt=" + (rt.realtime() ? "yes" : "no"));
    reporter.start(aux);
    alloc_counter::arm_this_thread();
    while (!g_stop_requested) {  // until SIGTERM from the launcher (after the plant has stopped)
      // Everything that has come, a backlog included: the node keeps the newest position.
      if (bus->dispatch(50'000'000) <= 0 || !node.has_pending()) continue;
      if (lockstep) {
        // Lockstep: r_k must come (the refgen streams ahead); wait for it.
        const int64_t give_up = monotonic_ns() + 5'000'000'000;
        while (!node.reference_ready() && !g_stop_requested && monotonic_ns() < give_up) bus->dispatch(100'000'000);
      }
      const MeasuredPosition y = node.pending();
      const ControlAnswer& answer = node.answer();
      if (inject_every > 0 && answer.seq % inject_every == 0) burn(inject_us * 1000);
      const int64_t sent_ns = monotonic_ns();
      node.sent(sent_ns);
      transport::to_message(answer, msg);
      bus->publish(transport::HotChannel::control, msg);
      reporter.push({answer.seq, recv_ns - y.t_sent_ns, sent_ns - recv_ns});
      const controller::ControllerNodeCounts& c = node.counts();
      count.store({.cycles = c.answered, .deadline_misses = c.late, .missing_inputs = c.missing_references,
                   .last_seq = answer.seq, .bad_inputs = c.bad_inputs,
                   .refused_inputs = c.refused_positions() + c.refused_references(), .skipped_inputs = c.superseded});
    }
    alloc_counter::disarm_this_thread();
    reporter.stop();
    publish_event(aux, kController, "controller", "stopped",
                  controller::describe(node.counts()) + ", wrong-type messages " + std::to_string(count.wrong_type.load()),
                  node.last_answered());
    return 0;
  });
}
