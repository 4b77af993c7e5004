#pragma once
// What the processes of a launch share: the scenario they load, which is the launch's resolved
// scenario (DIR/scenario.yaml: the launcher applied its command-line overrides once, and every
// process reads the result, so that all of them run the same run), --log-level, and the hot-channel
// transport set-up from the loaded scenario: a loop process's hot bus (transport/hot_bus.hpp) with
// its fault stage, built here.
#include <CLI/CLI.hpp>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "common/log_cli.hpp"
#include "processes/fault_options.hpp"
#include "scenario/scenario.hpp"
#include "transport/hot_bus.hpp"
#include "transport/loop_transport.hpp"
#include "transport/process.hpp"

namespace hddservo {

// A launched process's command line: its scenario (the launch's DIR/scenario.yaml, written by the
// launcher with every override applied; a process takes no overrides of its own) and --log-level.
struct ProcessOptions {
  std::string scenario_path;
  std::string log_level =
      "info";  // the non-real-time side's spdlog level (common/log.hpp); a loop never logs

  void add_to(CLI::App& app) {
    app.add_option("scenario", scenario_path,
                   "the scenario to run: the launch's resolved DIR/scenario.yaml (servo launch "
                   "writes it with its "
                   "--duration, --transport, --time-scale, ... applied)")
        ->required();
    log::add_level_option(app, log_level);
  }
};

inline transport::TransportKind hot_transport_kind(const scenario::ScenarioSpec& spec) {
  return spec.realtime.transport;
}
// A lockstep loop's publishers wait for the monitor (transport::Delivery says why); a clocked one
// never waits.
inline transport::Delivery hot_delivery(bool lockstep) {
  return lockstep ? transport::Delivery::wait_for_lossless : transport::Delivery::drop_oldest;
}
inline transport::WaitPolicy hot_wait_policy(const scenario::ScenarioSpec& spec) {
  return {.spin_ns = static_cast<int64_t>(std::llround(spec.realtime.spin_us * 1e3))};
}

// An event a process sends when its loop is over (publish_event's kind, text and seq): the
// process's pieces make the list, so that a test reads it without a bus; publish_events sends it.
struct ProcessEvent {
  std::string kind, text;
  int64_t seq = -1;
};
inline void publish_events(LcmBus& bus, int32_t sender, const std::string& process,
                           const std::vector<ProcessEvent>& events) {
  for (const ProcessEvent& e : events) publish_event(bus, sender, process, e.kind, e.text, e.seq);
}

// Enters real time at the scenario's placement of the process (realtime.PROCESS), with the banner
// when it did not take effect (transport/process.hpp).
inline RtStatus enter_realtime_or_warn(const std::string& process,
                                       const scenario::ProcessRt& placement, bool allow_rt,
                                       bool spinner = false) {
  return enter_realtime_or_warn(process, placement.priority, placement.cpu, allow_rt, spinner);
}

// The hot bus of loop process `process` (plant, controller, refgen) that publishes on `published`,
// with its
// --fault specs: the scenario's transport and wait policy, hot_delivery(lockstep), the scenario's
// seed for a fault that gives none, and faults up to last_faulted_seq (fault_options.hpp) inside
// the run's samples.
transport::HotBusSpec hot_bus_spec(const scenario::ScenarioSpec& spec, const std::string& process,
                                   transport::HotChannel published, bool lockstep,
                                   std::vector<transport::FaultSpec> faults = {});
// make_hot_bus(hot_bus_spec(...)): create it after entering real time (LCM's receive thread
// inherits it).
inline transport::HotBus make_hot_bus(const scenario::ScenarioSpec& spec,
                                      const std::string& process, transport::HotChannel published,
                                      bool lockstep,
                                      std::vector<transport::FaultSpec> faults = {}) {
  return transport::make_hot_bus(
      hot_bus_spec(spec, process, published, lockstep, std::move(faults)));
}

}  // namespace hddservo
