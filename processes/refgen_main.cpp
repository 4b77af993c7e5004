// hddservo_refgen: the reference-generator process. Wiring only: seek admission and streaming are
// RefgenNode's (refgen/refgen_node.hpp). The main thread takes seek commands (planning allocates, so it
// is not real-time) and answers each with a seek_accepted or seek_rejected event that says why; the
// real-time thread streams references on each position sample. A bad command never stops the loop.
#include <CLI/CLI.hpp>
#include <functional>
#include <thread>

#include "processes/fault_options.hpp"
#include "processes/hot_channels.hpp"
#include "refgen/refgen_node.hpp"
#include "scenario/scenario.hpp"
#include "transport/fault_stage.hpp"
#include "transport/process.hpp"
#include "transport/timing_reporter.hpp"
#include "hddservo/event_t.hpp"
#include "transport/translators.hpp"

using namespace hddservo;

int main(int argc, char** argv) {
  CLI::App app{"hddservo reference generator"};
  std::string scenario_path;
  bool no_rt = false, lockstep = false;
  app.add_option("scenario", scenario_path, "scenario YAML")->required();
  app.add_flag("--no-rt", no_rt, "do not ask for SCHED_FIFO / mlockall");
  app.add_flag("--lockstep", lockstep, "no wall clock: the position window follows the samples only");
  HotChannelOptions hot_options;
  hot_options.add_to(app);
  LoopFaultOptions fault_options;  // reference drop/dup/reorder
  fault_options.add_to(app);
  CLI11_PARSE(app, argc, argv);
  log::setup("refgen", hot_options.log_level);
  return run_process("refgen", [&] {
    const scenario::ScenarioSpec spec = scenario::load_scenario(scenario_path, hot_options.overrides());
    transport::prepare_process_transport(hot_transport_kind(spec), "refgen");  // before any thread
    const PlantDesignModel design = scenario::build_design_model(spec);
    const std::unique_ptr<refgen::SeekPlanner> planner = scenario::build_planner(spec, design);
    refgen::RefgenNode node(*planner, design.info, scenario::refgen_node_config(spec, lockstep));
    const std::vector<transport::FaultSpec> faults = fault_options.parse("refgen");
    std::string reference_fault_counts;  // the fault stage's report, made once the loop is over
    LcmBus aux("refgen");
    TimingReporter reporter("refgen", kRefgen, 0, false);
    LoopCounters& count = reporter.counters;

    // Real-time thread: positions in, references out; it starts streaming on the launcher's go.
    std::atomic<bool> rt_ready{false}, rt_ok{true}, go{false}, streaming{false};
    std::string rt_error;
    std::thread rt_thread([&] {
      try {
        const RtStatus rt =
            enter_realtime_or_warn("refgen", spec.realtime.refgen.priority, spec.realtime.refgen.cpu, !no_rt);
        transport::FaultStage* reference_faults = nullptr;
        const auto bus = transport::with_channel_faults(
            transport::make_loop_transport(hot_transport_kind(spec), "refgen", hot_wait_policy(spec),
                                          hot_delivery(lockstep)), faults,
            transport::HotChannel::reference, spec.seed, last_faulted_seq(spec), spec.samples(), reference_faults);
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
              recv_ns = monotonic_ns();
              if (!node.on_position(m, recv_ns, emit)) return;
              y = m;
              have_position = true;
            });
        bus->advertise(transport::HotChannel::reference);
        // The controller (started first) must see the first window: wait until it is connected.
        if (!bus->wait_for_subscribers(5.0)) throw TransportError("refgen: no controller on HDD_REFERENCE within 5 s");
        reporter.set_realtime(rt.realtime());
        rt_ready = true;
        // Every start-up seek is submitted before the go: r_0 .. r_lead reach the controller before y_0.
        while (!go.load() && !g_stop_requested) std::this_thread::sleep_for(std::chrono::milliseconds(1));
        node.start_streaming(emit);
        streaming = true;
        // Clocked runs poll every lead/8 periods instead of waking for every position: the window refills at
        // lead/2, so the controller still holds at least 3/8 of the lead in hand, and at 26.4 kHz the refgen's
        // CPU drops from a quarter of a core (a futex wake per sample) to a few percent. Lockstep has no
        // clock: it waits for each position.
        const int64_t poll_ns = lockstep ? 0 : scenario::wall_period_ns(spec) * std::max(1, spec.realtime.lead_samples / 8);
        PeriodicClock poll(std::max<int64_t>(poll_ns, 1), monotonic_ns());
        alloc_counter::arm_this_thread();
        while (!g_stop_requested) {
          if (poll_ns > 0) {
            poll.wait_next();
            bus->dispatch(0);
          } else if (bus->dispatch(50'000'000) <= 0) {
            continue;
          }
          if (!have_position) continue;
          have_position = false;
          reporter.push({y.seq, recv_ns - y.t_sent_ns, monotonic_ns() - recv_ns});
          const refgen::RefgenNodeCounts& c = node.counts();
          count.store({.cycles = c.positions, .last_seq = y.seq, .refused_inputs = c.wrong_sender + c.old + c.future + c.bad_key,
                       .skipped_inputs = c.resumed_after_stall});
        }
        alloc_counter::disarm_this_thread();
        if (reference_faults != nullptr) reference_fault_counts = transport::fault_counts_json("refgen", *reference_faults);
      } catch (const std::exception& e) {
        rt_error = e.what();
        rt_ok = false;
        rt_ready = true;
      }
    });
    while (!rt_ready.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    if (!rt_ok) {
      rt_thread.join();
      throw std::runtime_error(rt_error);
    }

    // Non-real-time side: seek commands and the launcher's go.
    SeekRequest request;
    TypedSubscription<hddservo::seek_command_t, std::function<void(const hddservo::seek_command_t*, const char*, int64_t)>>
        cmd_sub(aux, channel::seek_command, [&](const hddservo::seek_command_t* m, const char*, int64_t) {
          if (m == nullptr) {
            publish_event(aux, kRefgen, "refgen", "seek_rejected",
                          std::string("a message on ") + channel::seek_command + " that is not a hddservo.seek_command_t");
            return;
          }
          transport::from_message(*m, request);
          const refgen::SeekDecision d = node.on_seek(request);
          publish_event(aux, kRefgen, "refgen", d.accepted ? "seek_accepted" : "seek_rejected", d.text, d.start_seq,
                        request.id);
        });
    TypedSubscription<hddservo::event_t, std::function<void(const hddservo::event_t*, const char*, int64_t)>> go_sub(
        aux, channel::event, [&](const hddservo::event_t* m, const char*, int64_t) {
          if (m != nullptr && m->sender_id == kLauncher && m->kind == "go") go = true;
        });
    publish_event(aux, kRefgen, "refgen", "ready",
                  planner->name() + " profiles, lead " + std::to_string(spec.realtime.lead_samples) + " samples");
    reporter.start(aux);
    bool announced = false;
    while (!g_stop_requested) {
      aux.handle_timeout(20);
      if (streaming.load() && !announced) {
        announced = true;
        publish_event(aux, kRefgen, "refgen", "streaming",
                      "first " + std::to_string(spec.realtime.lead_samples + 1) + " references sent");
      }
    }
    rt_thread.join();
    reporter.stop();
    if (!reference_fault_counts.empty()) publish_event(aux, kRefgen, "refgen", "fault_counts", reference_fault_counts);
    publish_event(aux, kRefgen, "refgen", "stopped", refgen::describe(node.counts()));
    return 0;
  });
}
