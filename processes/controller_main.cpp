// hddservo_controller: the controller process, triggered by each position sample (the servo-sector
// interrupt of a drive). Wiring only: the rules (reference table and held reference, answering the
// newest sample after a stall, validation, deadline accounting) are ControllerNode's
// (controller/controller_node.hpp). The real-time thread polls LCM, hands every message that is there to
// the node (a backlog after a stall included), then answers the newest sample; --lockstep waits for r_k
// before answering instead of holding the last reference.
#include <CLI/CLI.hpp>
#include <functional>

#include "controller/controller_node.hpp"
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
  CLI11_PARSE(app, argc, argv);
  return run_process("controller", [&] {
    const scenario::ScenarioSpec spec = scenario::load_scenario(scenario_path);
    const PlantDesignModel design = scenario::build_design_model(spec);
    const std::unique_ptr<controller::ControlLaw> law = scenario::build_law(spec, design);
    controller::ControllerNode node(*law, scenario::controller_node_config(spec, lockstep, !hold_on_miss));

    LcmBus aux("controller", LcmBus::Use::send_only);
    const RtStatus rt =
        enter_realtime_or_warn("controller", spec.realtime.controller.priority, spec.realtime.controller.cpu, !no_rt);
    LcmBus bus("controller");
    TimingReporter reporter("controller", kController, 0, rt.realtime());
    LoopCounters& count = reporter.counters;
    int64_t recv_ns = 0;
    transport::SignalSubscription<hddservo::position_t, MeasuredPosition> positions(
        bus, channel::position, count.wrong_type, [&](const MeasuredPosition& y) {
          recv_ns = monotonic_ns();
          node.on_position(y, recv_ns);
        });
    transport::SignalSubscription<hddservo::reference_t, ReferenceRun> references(
        bus, channel::reference, count.wrong_type, [&](const ReferenceRun& r) { node.on_reference(r); });
    hddservo::control_t msg{};
    publish_event(aux, kController, "controller", "ready",
                  law->name() + " on " + design.info.name + (lockstep ? ", lockstep" : "") +
                      ", rt=" + (rt.realtime() ? "yes" : "no"));
    reporter.start(aux);
    alloc_counter::arm_this_thread();
    while (!g_stop_requested) {  // until SIGTERM from the launcher (after the plant has stopped)
      if (bus.handle_timeout(50) <= 0) continue;
      while (bus.handle_timeout(0) > 0) {  // the rest of a backlog: the node keeps the newest position
      }
      if (!node.has_pending()) continue;
      if (lockstep) {
        // Lockstep: r_k must come (the refgen streams ahead); wait for it.
        const int64_t give_up = monotonic_ns() + 5'000'000'000;
        while (!node.reference_ready() && !g_stop_requested && monotonic_ns() < give_up) bus.handle_timeout(100);
      }
      const MeasuredPosition y = node.pending();
      const ControlAnswer& answer = node.answer();
      if (inject_every > 0 && answer.seq % inject_every == 0) burn(inject_us * 1000);
      const int64_t sent_ns = monotonic_ns();
      node.sent(sent_ns);
      transport::to_message(answer, msg);
      bus.publish(channel::control, msg);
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
