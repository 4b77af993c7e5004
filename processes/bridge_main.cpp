// hddservo_bridge: the observation bridge of a shared-memory launch. It takes every message of the
// hot channels (position, control, reference, truth) from shared memory and republishes the same
// bytes, on the same channel names, onto the observation bus (LCM udpm, its own port:
// transport/lcm_bus.hpp), with everything on the control bus (events, timing, seek commands, the
// PES spectrum), so that lcm-spy and any LCM tool see the run as when the loop itself ran over LCM:
// by default a decimated live view of the hot channels (--spy-every N: the messages of every Nth
// sample; 1, the launcher's --spy-full: all of them; transport/observation_bridge.hpp LiveView says
// which and why). (The monitor and run.lcmlog take the hot channels from shared memory themselves:
// README, "Transports".) Its intake thread empties the subscriber queues into a 64 MB ring; the LCM
// sends are not real-time and nothing waits for them. When the intake falls more than a queue
// behind (256 messages, 9.7 ms of positions at 26.4 kHz), iceoryx drops the oldest messages and the
// bridge counts them (its loop_timing_t, process "bridge": cycles = messages taken from shared
// memory, missing_inputs = messages lost, refused_inputs = LCM sends that failed, skipped_inputs =
// queue overflows; in summary.json under timing.bridge).
#include <CLI/CLI.hpp>

#include "processes/bridge_process.hpp"
#include "transport/process.hpp"

using namespace hddservo;

int main(int argc, char** argv) {
  CLI::App app{"hddservo bridge: hot channels from shared memory onto LCM"};
  BridgeOptions o;
  o.add_to(app);
  CLI11_PARSE(app, argc, argv);
  log::setup("bridge", o.process.log_level);
  return run_process("bridge", [&] {
    const scenario::ScenarioSpec spec = scenario::load_scenario(o.process.scenario_path);
    require_shm_hot_channels(spec);
    transport::prepare_process_transport(transport::TransportKind::shm, "bridge");
    LcmBus aux("bridge", LcmBus::Use::send_only);                     // timing reports and events
    LcmBus out("bridge", observation_url(), LcmBus::Use::send_only);  // the republished stream
    LcmBus control("bridge", lcm_url());  // the control bus, forwarded as it is
    transport::forward_every_channel(control, out);
    // realtime.bridge: by default not real-time (scenario.hpp says why) but at nice -10, ahead of
    // the monitor's main thread and any build: at nice 0 a 6 s soak at 10 kHz on a quiet machine
    // lost 34 messages in one queue overflow (the queue holds 25 ms). A priority > 0 makes it
    // SCHED_FIFO. A cpu >= 0 pins it either way (the soak's one-CPU placement runs it beside the
    // loops, in their idle time).
    const RtStatus rt = transport::enter_bridge_scheduling(spec.realtime.bridge.priority,
                                                           spec.realtime.bridge.cpu, !o.no_rt);
    const auto shm = transport::make_loop_transport(transport::TransportKind::shm, "bridge");
    TimingReporter reporter("bridge", kBridge, 0, rt.fifo);
    LoopCounters& count = reporter.counters;
    // The shared-memory queues are emptied by an intake thread of their own into a 64 MB ring, as
    // the monitor's are (transport/hot_channel_intake.hpp): SCHED_FIFO at realtime.intake, where
    // the scenario places it. The LCM sends run here, on the bridge's own (not real-time) thread,
    // from the ring. Why: a queue holds 25.6 ms of positions at 10 kHz, and the bridge draining
    // them itself from CPU 0 loses 101 to 2,157 messages in every 10-minute soak, where CPU 0
    // stalls for up to 130 ms.
    transport::HotChannelIntake intake(*shm, size_t{64} << 20, kBridgeIntakePollNs,
                                       o.no_rt ? 0 : spec.realtime.intake.priority,
                                       spec.realtime.intake.cpu);
    // The live view (transport::LiveView): every message is taken and counted, a decimated few are
    // sent.
    BridgeForwarder forwarder(
        o.live_view_every(spec), [&](const char* ch, const uint8_t* data, int size) {
          return lcm_publish(out.raw(), ch, data, static_cast<unsigned>(size));
        });
    // Only what the view publishes is copied into the ring; of the rest the intake keeps the seq.
    forwarder.copy_only_published(intake);
    intake.start();
    publish_event(aux, kBridge, "bridge", "ready", forwarder.ready_text());
    reporter.start(aux);
    // The ring is emptied every 10 ms (a wake per message would be 40,000 context switches a second
    // at 10 kHz, and a switch costs tens of microseconds on a VM).
    PeriodicClock poll(kBridgeDrainPeriodNs, monotonic_ns());
    while (!g_stop_requested) {
      // Exec time: one drain of what was there (the wait for the next poll is not work).
      const int64_t drain_start = monotonic_ns();
      if (forwarder.drain(intake) > 0)
        reporter.push({forwarder.counts().channel(transport::HotChannel::position).last_seq, 0,
                       monotonic_ns() - drain_start});
      (void)poll.wait_next();
      while (control.handle_timeout(0) > 0) {
      }
      count.store(forwarder.loop_counts(intake.counts().ring_full));
    }
    intake.stop();  // after one last poll: the tail of the run (the plant has stopped before the
                    // bridge is told to)
    (void)forwarder.drain(intake);
    count.store(forwarder.loop_counts(intake.counts().ring_full));
    reporter.stop();
    publish_event(aux, kBridge, "bridge", "cpu_in_run", intake.cpu_in_run().to_json_text());
    publish_event(aux, kBridge, "bridge", "stopped", forwarder.counts().describe());
    return 0;
  });
}
