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

#include "processes/hot_channels.hpp"
#include "transport/hot_channel_intake.hpp"
#include "transport/message_arrays.hpp"
#include "transport/observation_bridge.hpp"
#include "transport/process.hpp"
#include "transport/timing_reporter.hpp"

using namespace hddservo;

namespace {

constexpr int64_t kPollPeriodNs =
    1'000'000;  // [ns]: the intake thread empties the shared-memory queues this often
// [ns]: the bridge's own thread empties the intake's ring (and forwards the control bus) this
// often. It is not in the loop and the ring holds seconds, so it wakes a tenth as often as the
// intake: on a 2-CPU VM each wake-up costs tens of microseconds.
constexpr int64_t kDrainPeriodNs = 10'000'000;

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"hddservo bridge: hot channels from shared memory onto LCM"};
  ProcessOptions process_options;  // the launch's resolved scenario and --log-level
  process_options.add_to(app);
  bool no_rt = false;
  app.add_flag("--no-rt", no_rt, "no SCHED_FIFO for the bridge");
  int64_t spy_every = 0;
  app.add_option("--spy-every", spy_every,
                 "publish the position, control and truth of every Nth sample (1: all; default: "
                 "the rate's, "
                 "transport::default_live_view_every)")
      ->check(CLI::PositiveNumber);
  CLI11_PARSE(app, argc, argv);
  log::setup("bridge", process_options.log_level);
  return run_process("bridge", [&] {
    const scenario::ScenarioSpec spec = scenario::load_scenario(process_options.scenario_path);
    if (hot_transport_kind(spec) != transport::TransportKind::shm)
      throw TransportError("bridge: the scenario's hot channels are on " +
                           std::string(transport::to_string(spec.realtime.transport)) +
                           ", not shm: nothing to bridge");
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
                                                           spec.realtime.bridge.cpu, !no_rt);
    const auto shm = transport::make_loop_transport(transport::TransportKind::shm, "bridge");
    TimingReporter reporter("bridge", kBridge, 0, rt.fifo);
    LoopCounters& count = reporter.counters;
    transport::BridgeCounts counts;  // per channel, with the seq gap across each queue overflow
    // The shared-memory queues are emptied by an intake thread of their own into a 64 MB ring, as
    // the monitor's are (transport/hot_channel_intake.hpp): SCHED_FIFO at realtime.intake, where
    // the scenario places it. The LCM sends run here, on the bridge's own (not real-time) thread,
    // from the ring. Why: a queue holds 25.6 ms of positions at 10 kHz, and the bridge draining
    // them itself from CPU 0 loses 101 to 2,157 messages in every 10-minute soak, where CPU 0
    // stalls for up to 130 ms.
    transport::HotChannelIntake intake(*shm, size_t{64} << 20, kPollPeriodNs,
                                       no_rt ? 0 : spec.realtime.intake.priority,
                                       spec.realtime.intake.cpu);
    // The live view (transport::LiveView): every message is taken and counted, a decimated few are
    // sent.
    const transport::LiveView view(
        spy_every > 0 ? spy_every
                      : transport::default_live_view_every(scenario::wall_period_ns(spec)));
    const auto forward_message = [&](transport::HotChannel ch, const uint8_t* data, int size,
                                     int64_t) {
      counts.taken(ch, transport::wire_seq(data, size));
      if (!view.publishes(ch, data, size)) return;
      counts.published(ch);
      if (lcm_publish(out.raw(), transport::lcm_channel_name(ch), data,
                      static_cast<unsigned>(size)) != 0)
        counts.send_failed();
    };
    const auto overflowed = [&](transport::HotChannel ch) { counts.overflowed(ch); };
    // Only what the view publishes is copied into the ring; of the rest the intake keeps the seq.
    intake.copy_only_if(
        [&view](auto ch, const uint8_t* d, int n) { return view.publishes(ch, d, n); });
    const auto counted = [&](transport::HotChannel ch, int64_t seq) { counts.taken(ch, seq); };
    const auto store_counts = [&] {
      const transport::BridgeCounts::Totals t = counts.totals();
      count.store({.cycles = t.taken,
                   .missing_inputs = t.lost + intake.counts().ring_full,
                   .last_seq = counts.channel(transport::HotChannel::position).last_seq,
                   .refused_inputs = counts.send_failures(),
                   .skipped_inputs = t.overflows});
    };
    intake.start();
    publish_event(aux, kBridge, "bridge", "ready",
                  "shm -> LCM udpm for position, control, reference and truth; live view: " +
                      (view.every() == 1
                           ? std::string("the full stream")
                           : "the samples k with k mod " + std::to_string(view.every()) + " = 0"));
    reporter.start(aux);
    // The ring is emptied every 10 ms (a wake per message would be 40,000 context switches a second
    // at 10 kHz, and a switch costs tens of microseconds on a VM).
    PeriodicClock poll(kDrainPeriodNs, monotonic_ns());
    while (!g_stop_requested) {
      // Exec time: one drain of what was there (the wait for the next poll is not work).
      const int64_t drain_start = monotonic_ns();
      if (intake.drain(forward_message, overflowed, counted) > 0)
        reporter.push({counts.channel(transport::HotChannel::position).last_seq, 0,
                       monotonic_ns() - drain_start});
      (void)poll.wait_next();
      while (control.handle_timeout(0) > 0) {
      }
      store_counts();
    }
    intake.stop();  // after one last poll: the tail of the run (the plant has stopped before the
                    // bridge is told to)
    (void)intake.drain(forward_message, overflowed, counted);
    store_counts();
    reporter.stop();
    publish_event(aux, kBridge, "bridge", "cpu_in_run", intake.cpu_in_run().to_json_text());
    publish_event(aux, kBridge, "bridge", "stopped", counts.describe());
    return 0;
  });
}
