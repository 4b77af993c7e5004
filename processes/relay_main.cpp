// hddservo_relay: the link of a split launch (`servo launch --split`; README, "Split launch"). It
// opens its host side (an LCM group socket) in the launch's network namespace, then moves itself
// into a new one, the drive's, with nothing but a loopback (transport/network_namespace.hpp), opens
// its drive side there and forwards each loop channel one way, datagram for datagram
// (transport/bus_relay.hpp). The launcher starts the plant in the relay's namespace
// (/proc/RELAY/ns/net), so the plant's multicast never meets the host's: every sample crosses the
// relay, as it would cross a wire to another machine, and nothing leaves a loopback.
//
// Events ("ready", "stopped", "counts") and the relay's counts go on the host's bus. On SIGTERM it
// keeps forwarding until both buses have been quiet for 50 ms (at most 1 s): the plant's last truth
// batch and "stopped" event are the monitor's end of the run.
#include <unistd.h>
#include <CLI/CLI.hpp>

#include "processes/hot_channels.hpp"
#include "transport/bus_relay.hpp"
#include "transport/network_namespace.hpp"
#include "transport/process.hpp"

using namespace hddservo;

int main(int argc, char** argv) {
  CLI::App app{
      "hddservo relay: the drive's LCM bus (the plant's network namespace) to the host's and back"};
  ProcessOptions process_options;  // the launch's resolved scenario and --log-level
  bool no_rt = false;
  process_options.add_to(app);
  app.add_flag("--no-rt", no_rt, "no SCHED_FIFO / mlockall for the relay");
  CLI11_PARSE(app, argc, argv);
  log::setup("relay", process_options.log_level);
  return run_process("relay", [&] {
    const scenario::ScenarioSpec spec = scenario::load_scenario(process_options.scenario_path);
    if (hot_transport_kind(spec) != transport::TransportKind::lcm)
      throw TransportError(
          "relay: a split launch's hot channels are on LCM udpm, the scenario's on " +
          std::string(transport::to_string(spec.realtime.transport)));
    // realtime.relay (scenario.hpp: placed by measurement): every sample and every control crosses
    // it.
    const RtStatus rt = enter_realtime_or_warn("relay", spec.realtime.relay.priority,
                                               spec.realtime.relay.cpu, !no_rt);
    const std::string host_namespace = transport::network_namespace_of(getpid());
    using Direction = transport::BusRelay::Direction;
    LcmBus host(
        "relay",
        LcmBus::Use::send_only);  // the relay's events; its sockets stay in the launch's namespace
    transport::RelayPort host_port(lcm_url(),
                                   transport::BusRelay::channels_from(Direction::host_to_drive));
    transport::enter_private_loopback_namespace();
    {
      LcmBus receive_check("relay");
    }  // proves the new namespace's multicast route, as every process does
    transport::RelayPort drive_port(lcm_url(),
                                    transport::BusRelay::channels_from(Direction::drive_to_host));
    const std::string drive_namespace = transport::network_namespace_of(getpid());
    transport::BusRelay relay(host_port, drive_port);
    publish_event(host, kRelay, "relay", "ready",
                  "drive " + drive_namespace + " <-> host " + host_namespace +
                      ", rt=" + (rt.realtime() ? "yes" : "no"));
    // Start-up is over: from here the loop must not allocate (counted) or log.
    alloc_counter::arm_this_thread();
    while (!g_stop_requested) (void)relay.pump(10);
    relay.drain(50, 1000);
    const int64_t allocations = alloc_counter::this_thread_count();
    alloc_counter::disarm_this_thread();
    publish_event(host, kRelay, "relay", "counts", relay.counts_json(allocations));
    publish_event(host, kRelay, "relay", "stopped",
                  "drive " + drive_namespace + " <-> host " + host_namespace);
    return 0;
  });
}
