#pragma once
// The refgen process's wiring pieces (processes/refgen_main.cpp stays a page): its command line and
// its loop counters from the node. Seek admission and streaming are RefgenNode's
// (refgen/refgen_node.hpp), the command side processes/refgen_commands.hpp's.
#include <CLI/CLI.hpp>

#include "processes/fault_options.hpp"
#include "processes/hot_channels.hpp"
#include "refgen/refgen_node.hpp"
#include "transport/timing_reporter.hpp"

namespace hddservo {

struct RefgenOptions {
  bool no_rt = false, lockstep = false;
  ProcessOptions process;   // the launch's resolved scenario and --log-level
  LoopFaultOptions faults;  // reference drop/dup/reorder

  void add_to(CLI::App& app) {
    app.add_flag("--no-rt", no_rt, "do not ask for SCHED_FIFO / mlockall");
    app.add_flag("--lockstep", lockstep,
                 "no wall clock: the position window follows the samples only");
    process.add_to(app);
    faults.add_to(app);
  }
};

// The refgen's loop counters (loop_timing_t) from its node after position `seq`: a cycle is an
// accepted position, a refused input a refused position (any cause), a skipped input a sample not
// streamed because it had passed (a stall). Real-time safe.
inline LoopCounters::Snapshot refgen_loop_counts(const refgen::RefgenNodeCounts& c,
                                                 int64_t seq) noexcept {
  return {.cycles = c.positions.load(std::memory_order_relaxed),
          .last_seq = seq,
          .refused_inputs = c.wrong_sender.load(std::memory_order_relaxed) +
                            c.old.load(std::memory_order_relaxed) +
                            c.future.load(std::memory_order_relaxed) +
                            c.bad_key.load(std::memory_order_relaxed),
          .skipped_inputs = c.resumed_after_stall.load(std::memory_order_relaxed)};
}

}  // namespace hddservo
