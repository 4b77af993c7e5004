// hddservo_refgen: the reference-generator process.
//
// Non-real-time side (main thread): seek commands on HDD_SEEK_CMD are checked (finite, inside the
// stroke, a known start sample), planned by the scenario's planner into a preallocated slot and handed
// to the real-time side; each is answered with a seek_accepted or seek_rejected event that says why.
// A bad command never stops the loop.
// Real-time side (its own SCHED_FIFO thread): on each position sample k it streams references up to
// k + lead (refilled in bursts), each tagged with the samples it applies to, so the controller finds r_k
// before y_k arrives.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <thread>

#include "common/format.hpp"
#include "common/lcm_process.hpp"
#include "common/lcm_timing.hpp"
#include "hddservo/event_t.hpp"
#include "hddservo/position_t.hpp"
#include "hddservo/reference_t.hpp"
#include "hddservo/seek_command_t.hpp"
#include "refgen/streamer.hpp"
#include "scenario/scenario.hpp"

using namespace hddservo;

int main(int argc, char** argv) {
  CLI::App app{"hddservo reference generator"};
  std::string scenario_path;
  bool no_rt = false;
  app.add_option("scenario", scenario_path, "scenario YAML")->required()->check(CLI::ExistingFile);
  app.add_flag("--no-rt", no_rt, "do not ask for SCHED_FIFO / mlockall");
  app.add_flag("--lockstep", [](int64_t) {}, "accepted for symmetry: the refgen is driven by samples in both modes");
  CLI11_PARSE(app, argc, argv);
  install_stop_handlers();
  die_with_parent();
  try {
    const scenario::ScenarioSpec spec = scenario::load_scenario(scenario_path);
    scenario::ScenarioParts parts = scenario::build_parts(spec);
    const refgen::SeekPlanner& planner = *parts.planner;
    const plant::PlantInfo info = parts.plant->info();
    const int64_t lead = spec.realtime.lead_samples;
    refgen::ReferenceStreamer streamer(spec.initial_position);
    std::atomic<int64_t> next_unstreamed{0};
    LcmBus aux("refgen");
    TimingReporter reporter("refgen", kRefgen, 0, false);
    LoopCounters& count = reporter.counters;

    // Real-time thread: position in, references out.
    std::atomic<bool> rt_ready{false}, rt_ok{true}, go{false}, streaming{false};
    std::string rt_error;
    std::thread rt_thread([&] {
      try {
        const RtStatus rt =
            enter_realtime_or_warn("refgen", spec.realtime.refgen.priority, spec.realtime.refgen.cpu, !no_rt);
        LcmBus bus("refgen");
        hddservo::reference_t msg{};
        msg.sender_id = kRefgen;
        int64_t next = 0;
        // Streams r_next .. r_last. A moving profile goes out one message per sample; a run of samples
        // holding the same target goes out as one message covering the run (reference_t.last_seq).
        auto stream_to = [&](int64_t last) {
          while (next <= last) {
            const Reference r = streamer.reference(next);
            msg.seq = next;
            msg.last_seq = next;
            msg.seek_id = r.seek_id;
            msg.position = r.position;
            msg.velocity = r.velocity;
            msg.current = r.current;
            msg.feedforward = r.feedforward;
            msg.target = r.target;
            msg.seeking = r.seeking ? 1 : 0;
            ++next;
            if (!r.seeking) {
              while (next <= last) {
                const Reference h = streamer.reference(next);
                // reference(seq) is idempotent for a repeated seq: the sample that ends the run is
                // streamed again as the head of the next message.
                if (h.seeking || h.seek_id != r.seek_id || h.position != r.position || h.feedforward != 0.0) break;
                msg.last_seq = next++;
              }
            }
            msg.t_mono_ns = monotonic_ns();
            bus.publish(channel::reference, msg);
          }
          next_unstreamed.store(next, std::memory_order_release);
        };
        int64_t last_position = -1;
        int64_t recv_ns = 0, sent_ns = 0;
        using Handler = std::function<void(const hddservo::position_t*, const char*, int64_t)>;
        TypedSubscription<hddservo::position_t, Handler> sub(bus, channel::position,
                                                             [&](const hddservo::position_t* m, const char*, int64_t) {
                                                               if (m == nullptr) {
                                                                 count.wrong_type.fetch_add(1);
                                                                 return;
                                                               }
                                                               recv_ns = monotonic_ns();
                                                               last_position = m->seq;
                                                               sent_ns = m->t_mono_ns;
                                                             });
        reporter.set_realtime(rt.realtime());
        rt_ready = true;
        // Wait for the launcher's go (every start-up seek is submitted by then), then stream the first
        // window, so the controller has r_0 .. r_lead before the plant publishes y_0.
        while (!go.load() && !g_stop_requested) std::this_thread::sleep_for(std::chrono::milliseconds(1));
        stream_to(lead);
        streaming = true;
        alloc_counter::arm_this_thread();
        while (!g_stop_requested) {
          if (bus.handle_timeout(50) <= 0 || last_position < 0) continue;
          const int64_t k = last_position;
          last_position = -1;
          // Refill in bursts when less than half the lead remains, so a held target covers lead/2
          // samples per message; the controller always has at least lead/2 samples in hand.
          if (next <= k + lead / 2) stream_to(k + lead);
          reporter.push({k, recv_ns - sent_ns, monotonic_ns() - recv_ns});
          count.cycles.fetch_add(1, std::memory_order_relaxed);
          count.last_seq.store(k, std::memory_order_relaxed);
          count.allocations.store(alloc_counter::this_thread_count(), std::memory_order_relaxed);
        }
        alloc_counter::disarm_this_thread();
      } catch (const std::exception& e) {
        rt_error = e.what();
        rt_ok = false;
        rt_ready = true;
      }
    });
    while (!rt_ready.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    if (!rt_ok) throw std::runtime_error(rt_error);

    // Non-real-time side: seek commands.
    int64_t accepted = 0, rejected = 0;
    auto reject = [&](int64_t id, const std::string& why) {
      ++rejected;
      publish_event(aux, kRefgen, "refgen", "seek_rejected", why, -1, id);
    };
    using CmdHandler = std::function<void(const hddservo::seek_command_t*, const char*, int64_t)>;
    TypedSubscription<hddservo::seek_command_t, CmdHandler> cmd_sub(
        aux, channel::seek_command, [&](const hddservo::seek_command_t* m, const char*, int64_t) {
          if (m == nullptr) {
            reject(0, std::string("a message on ") + channel::seek_command + " that is not a hddservo.seek_command_t");
            return;
          }
          if (const std::string why = scenario::check_seek_target(info, m->target); !why.empty()) {
            reject(m->seq, "seek " + std::to_string(m->seq) + " refused: " + why);
            return;
          }
          refgen::PlannedSeek* slot = streamer.acquire_slot();
          if (slot == nullptr) {
            reject(m->seq, "seek " + std::to_string(m->seq) + " refused: " + std::to_string(refgen::ReferenceStreamer::kPoolSize) +
                               " seeks already queued");
            return;
          }
          const int64_t horizon = next_unstreamed.load(std::memory_order_acquire);
          slot->id = m->seq;
          slot->start_seq = m->start_seq < 0 ? horizon : std::max(m->start_seq, horizon);
          slot->from = streamer.planning_origin();
          slot->to = m->target;
          try {
            planner.plan(slot->from, slot->to, slot->samples);
          } catch (const std::exception& e) {
            streamer.release_slot(slot);
            reject(m->seq, "seek " + std::to_string(m->seq) + " refused: " + e.what());
            return;
          }
          streamer.submit(slot);
          ++accepted;
          publish_event(aux, kRefgen, "refgen", "seek_accepted",
                        "seek " + std::to_string(m->seq) + " from " + format_number(slot->from) + " to " +
                            format_number(slot->to) + " starts at sample " + std::to_string(slot->start_seq) + ", " +
                            std::to_string(slot->samples.size()) + " samples" +
                            (m->start_seq >= 0 && slot->start_seq != m->start_seq ? " (later than asked: already streamed)" : ""),
                        slot->start_seq, m->seq);
        });
    using EventHandler = std::function<void(const hddservo::event_t*, const char*, int64_t)>;
    TypedSubscription<hddservo::event_t, EventHandler> go_sub(aux, channel::event,
                                                              [&](const hddservo::event_t* m, const char*, int64_t) {
                                                                if (m != nullptr && m->sender_id == kLauncher && m->kind == "go")
                                                                  go = true;
                                                              });
    publish_event(aux, kRefgen, "refgen", "ready", planner.name() + " profiles, lead " + std::to_string(lead) + " samples");
    reporter.start(aux);
    bool announced = false;
    while (!g_stop_requested) {
      aux.handle_timeout(20);
      if (streaming.load() && !announced) {
        announced = true;
        publish_event(aux, kRefgen, "refgen", "streaming", "first " + std::to_string(lead + 1) + " references sent");
      }
    }
    rt_thread.join();
    reporter.stop();
    publish_event(aux, kRefgen, "refgen", "stopped",
                  "accepted " + std::to_string(accepted) + " seeks, rejected " + std::to_string(rejected));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "refgen: %s\n", e.what());
    return 2;
  }
}
