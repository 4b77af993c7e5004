#pragma once
// The controller process's wiring pieces (processes/controller_main.cpp stays a page): its command
// line, its loop counters from the node, and the events it sends when its loop is over. No loop
// rule is here: those are ControllerNode's (controller/controller_node.hpp) and the waits
// processes/loop_timing.hpp's.
#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "controller/controller_node.hpp"
#include "processes/fault_options.hpp"
#include "processes/hot_channels.hpp"
#include "transport/control_faults.hpp"
#include "transport/timing_reporter.hpp"

namespace hddservo {

struct ControllerOptions {
  bool lockstep = false, no_rt = false, hold_on_miss = false;
  InjectedDelayOptions inject_delay;  // stress: an overrun by design
  ProcessOptions process;             // the launch's resolved scenario and --log-level
  LoopFaultOptions faults;            // control drop/dup/reorder, NaN and far-future controls

  void add_to(CLI::App& app) {
    app.add_flag("--lockstep", lockstep,
                 "wait for the reference of each sample instead of holding the last one");
    app.add_flag("--no-rt", no_rt, "do not ask for SCHED_FIFO / mlockall");
    inject_delay.add_to(app);
    app.add_flag("--hold-on-miss", hold_on_miss,
                 "send no control-ahead prediction: the plant holds u_k on a miss (A/B runs)");
    process.add_to(app);
    faults.add_to(app);
  }
};

// The controller's loop counters (loop_timing_t) from its node after answering sample `seq`: a
// cycle is an answer, a deadline miss a late one, a missing input a held reference, a skipped
// input a superseded position.
inline LoopCounters::Snapshot controller_loop_counts(const controller::ControllerNodeCounts& c,
                                                     int64_t seq) noexcept {
  return {.cycles = c.answered,
          .deadline_misses = c.late,
          .missing_inputs = c.missing_references,
          .last_seq = seq,
          .bad_inputs = c.bad_inputs,
          .refused_inputs = c.refused_positions() + c.refused_references(),
          .skipped_inputs = c.superseded};
}

// The events of the loop's end, in order: the node's counts by cause (summary.json's
// faults.observed.controller), the fault stage's counts (`stage_fault_counts`, HotBus's text; ""
// without a stage) and the corrupter's when they injected, and "stopped". Each carries the last
// sample answered, but the fault counts.
inline std::vector<ProcessEvent> controller_end_events(
    const controller::ControllerNode& node, int64_t wrong_type,
    const std::string& stage_fault_counts, const transport::ControlFaultInjector& corrupt) {
  std::vector<ProcessEvent> events{
      {"counts", controller::counts_json(node.counts(), wrong_type), node.last_answered()}};
  if (!stage_fault_counts.empty()) events.push_back({"fault_counts", stage_fault_counts});
  if (corrupt.active()) events.push_back({"fault_counts", corrupt.counts_json()});
  events.push_back(
      {"stopped",
       controller::describe(node.counts()) + ", wrong-type messages " + std::to_string(wrong_type),
       node.last_answered()});
  return events;
}

}  // namespace hddservo
