#pragma once
// The plant process's wiring pieces (processes/plant_main.cpp stays a page): the sensor faults from
// the
// --fault specs, the non-real-time side (safety events, the reset command), the clocked wait that
// takes controls as they come, and the end-of-run reports. No loop rule is here: those are
// PlantNode's (plant/plant_node.hpp) and SampleClock's (plant/sample_clock.hpp).
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "plant/plant_node.hpp"
#include "plant/sample_clock.hpp"
#include "plant/sensor_fault.hpp"
#include "processes/fault_options.hpp"
#include "processes/hot_channels.hpp"
#include "processes/miss_log.hpp"
#include "scenario/controller_misses.hpp"
#include "transport/fault_stage.hpp"
#include "transport/process.hpp"
#include "transport/timing_reporter.hpp"
#include "transport/translators.hpp"

namespace hddservo {

struct PlantOptions {
  bool lockstep = false, no_rt = false;
  double start_delay_s = 0.2;
  ProcessOptions process;   // the launch's resolved scenario and --log-level
  LoopFaultOptions faults;  // position drop/dup/reorder, stuck sensor, glitch

  void add_to(CLI::App& app) {
    app.add_flag("--lockstep", lockstep, "wait for each control instead of the clock");
    app.add_flag("--no-rt", no_rt, "do not ask for SCHED_FIFO / mlockall");
    app.add_option("--start-delay", start_delay_s, "seconds between start-up and sample 0");
    process.add_to(app);
    faults.add_to(app);
  }
};

// What one tick sends: y_k on HDD_POSITION, and the truth in batches on HDD_TRUTH. Real-time safe.
class TickPublisher {
 public:
  TickPublisher(transport::LoopTransport& bus, uint64_t launch_key)
      : bus_(bus), truth_(kPlant, launch_key), key_(launch_key) {}
  // Sample k of tick time t_k; `answer`: the control answering k-1 if it came in time (nullptr: a
  // miss). `to_controller` false: the truth only (the controller's missed ticks before the newest,
  // run at once: published one by one, each would wake a controller above the plant on its CPU to
  // answer a sample already past, late again; it answers the newest, as after any overrun of its
  // own).
  void publish(int64_t k, int64_t t_k_ns, const plant::PlantSample& s, double measured,
               int64_t misses, const ControlAnswer* answer, bool to_controller) noexcept {
    if (to_controller) {
      transport::to_message(
          {k, kPlant, monotonic_ns(), t_k_ns, measured, static_cast<int32_t>(misses), key_}, pos_);
      bus_.publish(transport::HotChannel::position, pos_);
    }
    send(truth_.add(k, s, measured, k - 1, answer));
  }
  void flush() noexcept { send(truth_.flush()); }

 private:
  void send(hddservo::plant_truth_t* batch) noexcept {
    if (batch == nullptr) return;
    batch->t_mono_ns = monotonic_ns();
    bus_.publish(transport::HotChannel::truth, *batch);
  }
  transport::LoopTransport& bus_;
  hddservo::position_t pos_{};
  transport::TruthBatcher truth_;
  uint64_t key_;
};

inline plant::SensorFaultConfig sensor_fault_config(
    const scenario::ScenarioSpec& spec, const std::vector<transport::FaultSpec>& faults) {
  plant::SensorFaultConfig c;
  for (const auto& f : faults) {
    if (f.kind == transport::FaultKind::stuck_sensor) {
      c.stuck_from = fault_sample(spec, f.at_s);
      c.stuck_samples = std::max<int64_t>(1, fault_sample(spec, f.duration_s));
    } else if (f.kind == transport::FaultKind::glitch) {
      c.glitch_at = fault_sample(spec, f.at_s);
      c.glitch_offset = f.offset;
    }
  }
  return c;
}

// The non-real-time side on the aux bus. Safety events (the retract's latch and park) leave from a
// thread created before SCHED_FIFO, so it stays SCHED_OTHER; the loop only stores the samples in
// atomics (note()). The node's latch fields it reads are written before the release store of
// latched_seq and stay fixed until a reset. It also takes the explicit reset that releases a
// latched retract (HDD_PLANT_RESET, from the launcher's sender id) and hands it to the loop
// (take_reset()), which applies it at its next tick.
class PlantSideThread {
 public:
  PlantSideThread(LcmBus& aux, const plant::PlantNode& node, const plant::PlantEmulator& emulator)
      : resets_(aux, channel::plant_reset,
                [this](const hddservo::seek_command_t* m, const char*, int64_t) {
                  if (m != nullptr && m->sender_id == kLauncher)
                    reset_requested_.store(true, std::memory_order_release);
                }) {
    thread_ = std::thread([this, &aux, &node, &emulator] {
      int64_t told_latch = -1, told_park = -1;
      while (!done_.load(std::memory_order_acquire)) {
        aux.handle_timeout(2);
        if (const int64_t k = latched_seq_.load(std::memory_order_acquire);
            k != told_latch && k >= 0)
          publish_event(aux, kPlant, "plant", "fault", plant::describe_retract(node, emulator),
                        told_latch = k);
        if (const int64_t k = parked_seq_.load(std::memory_order_acquire); k != told_park && k >= 0)
          publish_event(aux, kPlant, "plant", "parked",
                        "the head is on the ramp at sample " + std::to_string(k), told_park = k);
      }
    });
  }
  ~PlantSideThread() { stop(); }
  // Real-time safe.
  void note(const plant::PlantNode& node) noexcept {
    latched_seq_.store(node.retracting() ? node.safety().latched_seq : -1,
                       std::memory_order_release);
    parked_seq_.store(node.safety().parked_seq, std::memory_order_release);
  }
  bool take_reset() noexcept { return reset_requested_.exchange(false, std::memory_order_acq_rel); }
  void stop() {
    done_.store(true, std::memory_order_release);
    if (thread_.joinable()) thread_.join();
  }

 private:
  std::atomic<int64_t> latched_seq_{-1}, parked_seq_{-1};
  std::atomic<bool> done_{false}, reset_requested_{false};
  TypedSubscription<hddservo::seek_command_t,
                    std::function<void(const hddservo::seek_command_t*, const char*, int64_t)>>
      resets_;
  std::thread thread_;
};

// Drains the control ring (every control there goes to its handler), remembering when each drain
// started: a control taken in one drain was not there when the previous one started
// (control_arrival_ns's `looked`).
struct ControlRing {
  transport::LoopTransport& bus;
  int64_t looked_ns = 0;  // the start of the previous drain
  void take() noexcept {
    const int64_t start = monotonic_ns();
    bus.dispatch(0);
    looked_ns = start;
  }
};

// The controls in: each handed to the node with its arrival time (sample_clock.hpp
// control_arrival_ns: max(looked, min(sent, taken)), `looked` the start of the drain before the one
// that took it; lockstep: always in time). The loop drains them through `ring`.
struct PlantControls {
  PlantControls(transport::LoopTransport& bus, plant::PlantNode& node, bool lockstep,
                std::atomic<int64_t>& wrong_type, scenario::PlantMissRecorder& misses)
      : ring{bus},
        subscription(
            bus, transport::HotChannel::control, wrong_type,
            [this, &node, lockstep, &misses](const ControlAnswer& c) {
              // The node's verdict goes into the run's record of controller misses.
              misses.on_control(
                  c.seq, node.last_published(),
                  node.on_control(c, lockstep ? plant::kAlwaysInTime
                                              : plant::control_arrival_ns(
                                                    c.t_sent_ns, ring.looked_ns, monotonic_ns())));
            }) {}
  ControlRing ring;
  transport::HotSubscription<hddservo::control_t, ControlAnswer> subscription;
};

// Offers y_k and the truth and waits (up to 5 s each) until the controller is on both and the plant
// on the controls; throws TransportError when it is not. Start-up only.
inline void connect_plant_channels(transport::LoopTransport& bus) {
  bus.advertise(transport::HotChannel::position);
  bus.advertise(transport::HotChannel::truth);
  if (!bus.wait_for_subscribers(5.0) || !bus.wait_for_subscriptions(5.0))
    throw TransportError("plant: no controller on the hot channels within 5 s");
}

// The calling thread's CPU time [ns] (CLOCK_THREAD_CPUTIME_ID: it stops while the thread is off its
// CPU or stopped; without steal-time accounting a frozen virtual CPU is charged to the thread that
// was on it).
inline int64_t thread_cpu_ns() noexcept {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

// Waits for t_k = tick_ns and returns the wake-up time. take() drains the control ring; it runs in
// every poll of the wait (a spinning clock's whole wait, a sleeping one's early-wake poll), so that
// a control's take-off time bounds its arrival there (plant/sample_clock.hpp control_arrival_ns).
// `wait` (begun when the last sample went out) gets the polls' time, the planned sleep, the wake-up
// and the thread's CPU time since (sample_clock.hpp held_ns). Real-time safe.
template <typename Take>
int64_t wait_for_tick(int64_t tick_ns, int64_t early_wake_ns, bool spin, Take&& take,
                      plant::PlantWait& wait) noexcept {
  int64_t now = monotonic_ns();
  if (!spin) {
    const int64_t wake_at = tick_ns - early_wake_ns;
    sleep_until_ns(wake_at);
    const int64_t after = monotonic_ns();
    wait.slept_ns += std::clamp<int64_t>(wake_at - now, 0, after - now);
    now = after;
  }
  while (now < tick_ns) {
    take();
    const int64_t next = monotonic_ns();
    if (next - now < plant::kPollGapNs) wait.polled_ns += next - now;
    now = next;
  }
  wait.woke_ns = now;
  wait.cpu_ns = thread_cpu_ns() - wait.cpu_from_ns;
  return now;
}

// The wait that starts as sample k-1 goes out at `from_ns`.
inline plant::PlantWait begin_wait(int64_t from_ns) noexcept {
  plant::PlantWait w;
  w.from_ns = from_ns;
  w.cpu_from_ns = thread_cpu_ns();
  return w;
}

// Whether the controller shares the plant's CPU (sample_clock.hpp "The hold"): unless both are
// pinned to different CPUs, it may, and only the plant's own CPU time counts as held.
inline bool controller_on_plant_cpu(const scenario::ScenarioSpec& spec, const RtStatus& rt) {
  const int plant_cpu = spec.realtime.plant.cpu, controller_cpu = spec.realtime.controller.cpu;
  return !rt.realtime() || plant_cpu < 0 || controller_cpu < 0 || plant_cpu == controller_cpu;
}

// Lockstep: waits for the control answering the last published sample, up to 5 s (a stalled
// controller is an error there, not a miss). Returns whether it came (or there is nothing to answer
// yet).
inline bool wait_for_answer(const plant::PlantNode& node, transport::LoopTransport& bus) noexcept {
  const int64_t give_up = monotonic_ns() + 5'000'000'000;
  while (node.started() && !node.answered() && !g_stop_requested && monotonic_ns() < give_up)
    bus.dispatch(100'000'000);
  return !node.started() || node.answered();
}

// Clocked: waits for t_k (wait_for_tick, taking every control as it comes, and once more on
// waking). Held a period or more since y_{k-1} (a stall, the controller maybe frozen with it): the
// world waited; it waits out the rest of the period on the re-anchored clock (sample_clock.hpp
// "The hold"), `since_sent` begun again at each wake-up. Returns the wake-up time. Real-time safe.
inline int64_t wait_for_sample(plant::SampleClock& clock, int64_t k, int64_t early_wake_ns,
                               bool spin, bool shared_cpu, ControlRing& ring,
                               plant::PlantWait& since_sent) noexcept {
  const auto take = [&] { ring.take(); };
  int64_t woke_ns = wait_for_tick(clock.tick_ns(k), early_wake_ns, spin, take, since_sent);
  ring.take();  // every control that has come
  while (clock.hold_over(k, woke_ns, plant::held_ns(since_sent, shared_cpu)) && !g_stop_requested) {
    since_sent = begin_wait(woke_ns);
    woke_ns = wait_for_tick(clock.tick_ns(k), early_wake_ns, spin, take, since_sent);
    ring.take();
  }
  return woke_ns;
}

// The ticks k..last that are due at a wake-up at `woke_ns` (one, or the controller's missed ticks
// in wall time), each run by the node and published; `arrival`: the answer's arrival (clocked,
// sample_clock.hpp control_arrival_ns). Lockstep: every tick's time is the wake-up and none has a
// deadline. Real-time safe.
struct PlantTicks {
  plant::PlantNode& node;
  plant::SampleClock& clock;
  TickPublisher& out;
  plant::SensorFault& sensor;
  TimingReporter& reporter;
  scenario::PlantMissRecorder& misses;
  bool lockstep = false;

  void run(int64_t k, int64_t last, int64_t woke_ns, int64_t arrival,
           plant::PlantWait& since_sent) noexcept {
    for (int64_t j = k; j <= last; ++j) {
      const int64_t t_j = lockstep ? woke_ns : clock.tick_ns(j);
      const plant::PlantSample* s = node.on_tick(j, lockstep ? plant::kNoDeadline : t_j);
      if (s == nullptr) break;
      misses.after_tick(j, node.in_force().seq, j == last);
      // Stamped just before y_j goes out: after it, a controller above the plant on its CPU runs,
      // and its time is its own. A stall: the world waits, and y_j carries the re-anchored t_j.
      if (!lockstep && j == last) {
        const int64_t out_ns = monotonic_ns();
        clock.settle(j, out_ns, arrival);
        since_sent = begin_wait(out_ns);
      }
      out.publish(j, lockstep ? t_j : clock.tick_ns(j), *s, sensor.apply(j, s->measured),
                  node.counts().deadline_misses,
                  node.in_force().seq == j - 1 ? &node.in_force() : nullptr, j == last);
      reporter.push({j, woke_ns - t_j, monotonic_ns() - woke_ns});
    }
  }
};

// The plant's loop counters (loop_timing_t) from its node: a cycle is a published sample, an
// overrun a skipped index, a missing input a deadline miss (the control had not come by t_k).
inline LoopCounters::Snapshot plant_loop_counts(const plant::PlantNode& node) noexcept {
  const plant::PlantNodeCounts& c = node.counts();
  return {.cycles = c.ticks,
          .overruns = c.skipped,
          .deadline_misses = c.deadline_misses,
          .missing_inputs = c.deadline_misses,
          .last_seq = node.last_published(),
          .refused_inputs = c.refused()};
}

inline void publish_started(LcmBus& aux, const scenario::ScenarioSpec& spec, bool lockstep,
                            int64_t period_ns, const RtStatus& rt, bool spin) {
  publish_event(aux, kPlant, "plant", "started",
                std::string(lockstep ? "lockstep" : "clocked") + ", " +
                    std::to_string(spec.samples()) + " samples, period " +
                    std::to_string(period_ns) + " ns, rt=" + (rt.realtime() ? "yes" : "no") +
                    (spin ? ", spinning" : ""));
}

// The end-of-run events: the safety report (summary.json's `safety`, with the emulator's stalls and
// the loop's wall time under "emulator", which the monitor files in summary.json's `plant`), the
// node's counts by cause (faults.observed .plant), the fault injectors' counts and the "stopped"
// line. loop_wall_ns: from sample 0's first scheduled time to the loop's end, the wall time the
// published samples took (a stall re-anchors the clock, so it is in it; summary.json's `rate`
// divides the samples by it).
inline void publish_end_of_run(LcmBus& aux, const plant::PlantNode& node,
                               const plant::PlantEmulator& emulator,
                               const plant::SampleClock& clock, int64_t loop_wall_ns,
                               const LoopCounters& count,
                               const transport::FaultStage* position_faults,
                               const plant::SensorFaultConfig& sensor_config,
                               const plant::SensorFault& sensor) {
  nlohmann::json safety = nlohmann::json::parse(plant::safety_report_json(node, emulator));
  safety["emulator"] = nlohmann::json::parse(plant::stall_report_json(clock.stalls()));
  safety["emulator"]["loop_samples"] = node.last_published() + 1;
  safety["emulator"]["loop_wall_s"] =
      static_cast<double>(std::max<int64_t>(loop_wall_ns, 0)) * 1e-9;
  publish_event(aux, kPlant, "plant", "safety", safety.dump(), node.last_published());
  nlohmann::json counts = nlohmann::json::parse(plant::counts_json(node.counts()));
  counts["wrong_type"] = count.wrong_type.load();
  counts["emulator_stalls"] = clock.stalls().count;
  publish_event(aux, kPlant, "plant", "counts", counts.dump(), node.last_published());
  if (position_faults != nullptr)
    publish_event(aux, kPlant, "plant", "fault_counts",
                  transport::fault_counts_json("plant", *position_faults));
  if (sensor_config.stuck_from >= 0 || sensor_config.glitch_at >= 0) {
    const plant::SensorFaultCounts& c = sensor.counts();
    publish_event(aux, kPlant, "plant", "fault_counts",
                  nlohmann::json{{"injector", "plant"},
                                 {"sensor", true},
                                 {"stuck_from", sensor_config.stuck_from},
                                 {"stuck_samples", c.stuck},
                                 {"frozen_value", c.frozen_value},
                                 {"glitch_at", sensor_config.glitch_at},
                                 {"glitch_offset", sensor_config.glitch_offset},
                                 {"glitched", c.glitched},
                                 {"glitched_seq", c.glitched_seq}}
                      .dump());
  }
  const plant::EmulatorStallRecord& st = clock.stalls();
  publish_event(aux, kPlant, "plant", "stopped",
                "last sample " + std::to_string(node.last_published()) + ", " +
                    plant::describe(node.counts()) + ", emulator stalls " +
                    std::to_string(st.count) + " (" +
                    std::to_string(static_cast<double>(st.total_ns) * 1e-6) +
                    " ms), wrong-type messages " + std::to_string(count.wrong_type.load()),
                node.last_published());
}

}  // namespace hddservo
