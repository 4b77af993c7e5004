#pragma once
// What every process main shares: signal handling that only sets a flag, the scenario path and mode
// flags, the real-time set-up with its banner, and events.
#include <atomic>
#include <csignal>
#include <functional>
#include <string>

#include "common/rt_loop.hpp"
#include "transport/lcm_bus.hpp"

namespace hddservo {

// SIGINT and SIGTERM set this flag; loops poll it. Nothing else happens in the handler.
extern volatile std::sig_atomic_t g_stop_requested;
void install_stop_handlers();

// The child dies with its parent (no orphan loop spinning at SCHED_FIFO if the launcher is killed).
void die_with_parent();

void publish_event(LcmBus& bus, int32_t sender, const std::string& process, const std::string& kind,
                   const std::string& text, int64_t seq = -1, int64_t ref_id = 0);

// The shared frame of a process main: installs the stop handlers, ties the process to its parent,
// runs `body` and returns its exit code; an exception is printed as "process: what" and exits 2.
int run_process(const char* process, const std::function<int()>& body);

// Enters real time as configured and prints the banner to stderr when it did not take effect.
// spinner: a loop that polls its clock (RtRequest::spinner: SCHED_OTHER at nice -20 on `cpu`,
// priority unused).
RtStatus enter_realtime_or_warn(const std::string& process, int priority, int cpu, bool allow_rt,
                                bool spinner = false);

}  // namespace hddservo
