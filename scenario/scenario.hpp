#pragma once
// A scenario file names a plant, a controller, a reference profile, disturbances, seeks and pass
// criteria (format: README, "Scenario files"). Loading checks everything once, before any process
// starts; every process and `servo sim` build their parts from the same file, so the math is the
// same.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/config.hpp"
#include "common/realtime_kinds.hpp"
#include "controller/controller_node.hpp"
#include "controller/law.hpp"
#include "monitor/summary.hpp"
#include "plant/emulator.hpp"
#include "plant/plant_node.hpp"
#include "refgen/planner.hpp"
#include "refgen/refgen_node.hpp"
#include "scenario/lockstep.hpp"

namespace hddservo::scenario {

struct ProcessRt {
  int priority = 0;  // SCHED_FIFO priority 1..99 (0: leave the scheduler alone)
  int cpu = -1;      // CPU to pin to (-1: any)
};

// The keys of a realtime: section (and of a file it includes: docs/scenarios.md, "include").
const std::vector<std::string>& realtime_keys();

struct RealtimeSpec {
  double time_scale =
      1.0;  // wall-clock period = T * time_scale (>= 1 slows the loop for slow machines)
  // The plant has CPU 1; the controller and refgen share CPU 0. The monitor is not real-time
  // (priority 0: SCHED_OTHER, any CPU): its 10,000-message subscription queue absorbs delays, and
  // at SCHED_FIFO it took a quarter of CPU 0's real-time budget, which brought RT throttling within
  // reach.
  ProcessRt plant{80, 1}, controller{79, 0}, refgen{70, 0}, monitor{0, -1};
  // The shm launch's observation bridge (shm -> LCM for lcm-spy; the monitor reads shm itself): not
  // real-time (SCHED_OTHER, any CPU). At SCHED_FIFO 1 its 0.29 of a core at 10 kHz counts against
  // the real-time budget with the loops': a 10-minute soak so meets stalls of 18 to 60 ms in every
  // process and a watchdog retract; a 3-minute soak with the bridge at SCHED_OTHER, none (README
  // "Soak"). Under a load that starves it, it drops and counts (timing.bridge), which costs only
  // the live view.
  ProcessRt bridge{0, -1};
  // The monitor's shared-memory intake thread (transport/hot_channel_intake.hpp: it empties the
  // subscriber queues, 256 messages each, into the monitor's 64 MB ring every millisecond):
  // SCHED_FIFO 1, on the monitor's CPUs unless placed. Measured in soaks at 10 kHz (README "Soak"):
  // on CPU 0 its polls come 5 to 130 ms late 53 times in 10 minutes, with no time waiting for the
  // CPU (its own schedstat), at priority 60 too, and three of them overflow a queue; on the loop's
  // CPU, under the loops, at most 8 ms late. The soak's one-CPU placement puts it there.
  ProcessRt intake{1, -1};
  // The relay of a split launch (`servo launch --split`: processes/relay_main.cpp), which carries
  // every position to the controller and every control back: SCHED_FIFO 82 on the controller's CPU,
  // above it, so that a datagram never waits for the law. Measured on ieej_follow at 5 kHz in LCM's
  // placement
  // (`servo bench rt`'s, 5 s each): at 82 on CPU 0, 4.5 to 7.3 % plant misses in 4 runs; at 78
  // (under the controller), 1.7 to 18.6 %; at 81 on the plant's CPU 1, 35 %; at SCHED_OTHER on CPU
  // 0, 39 % and the head lost.
  ProcessRt relay{82, 0};
  int lead_samples = 64;  // how far ahead of the plant the reference generator streams
  // The hot channels' middleware (README, "Transports"): "shm" (iceoryx shared memory, one host) or
  // "lcm" (UDP multicast: multi-host, and the comparison runs). Events, timing and the monitor stay
  // on LCM.
  TransportKind transport = TransportKind::shm;
  // How a real-time loop waits for its input (README, "Wake-up strategy"): block at once (0, a
  // futex wake) or poll for up to spin_us first.
  double spin_us = 0.0;
  // The plant's clock wakes this long before each sample and polls the clock for the rest (common/
  // rt_loop.hpp): the VM's timer wake-ups come 20 us late at the median (README, "Wake-up
  // strategy").
  double early_wake_us = 0.0;
  // The controller's wait for y_{k+1}: unset, block on the transport at once (a futex wake by the
  // plant's publish); set, a clocked wait: sleep until t_{k+1} + controller_wake_us (negative:
  // before t_{k+1}), poll until t_{k+1} + kClockedPollAfterNs, then block (README, "Wake-up
  // strategy").
  std::optional<double> controller_wake_us;
  // Keep the plant's CPU for the loop: the launcher moves itself, and so every process it starts
  // (the monitor, the bridge, RouDi), off the plant's CPU; only a process configured onto it runs
  // there. On this VM a timer wake-up that has to switch from another process costs more than one
  // from idle, and a SCHED_OTHER task left on a CPU that SCHED_FIFO keeps busy is what the kernel's
  // RT throttling serves.
  bool reserve_plant_cpu = false;
  // The CPU shield (launch/cpu_shield.hpp): for a real-time launch with a reserved plant CPU, that
  // CPU becomes an exclusive cpuset of the loop's threads for the run, every other task and IRQ off
  // it, all put back at the end. Off unless asked for (realtime.shield: true or --shield): on this
  // 2-CPU machine, shielded 26.4 kHz launches ended with the bridge and the monitor ignoring
  // SIGTERM until SIGKILL. True without reserve_plant_cpu and a plant.cpu is an error. --lockstep
  // and --no-rt launches never shield.
  bool shield = false;
  // How the plant's clock waits for each sample (common/rt_loop.hpp; README, "Wake-up strategy"):
  // "sleep" (SCHED_FIFO at plant.priority, clock_nanosleep, then the early wake's poll) or "spin"
  // (poll the clock at SCHED_OTHER, nice -20: no timer wake-up, and none of the wait counted
  // against the kernel's real-time budget). spin needs reserve_plant_cpu and a plant.cpu, and takes
  // no early_wake_us. A lockstep or --no-rt run always sleeps: it has no CPU of its own to spin on.
  PlantClock plant_clock = PlantClock::sleep;
};

// The most seeks a scenario lists: the reference generator plans every seek into its fixed pool of
// 64 before the plant starts (refgen/streamer.hpp), and `servo launch` takes at most 63 per run
// (one fewer than the pool), so a scenario that loads runs both in `servo sim` and live.
inline constexpr std::size_t kMaxSeeks = refgen::ReferenceStreamer::kPoolSize - 1;

struct ScenarioSpec {
  std::string file;
  std::string name;
  std::string description{};
  Config plant_config;
  Config controller_config;
  Config refgen_config;
  std::optional<Config> disturbances;
  uint64_t seed = 1;
  double initial_position = 0.0;
  double duration_s = 1.0;
  std::vector<SeekSpec> seeks{};  // start_seq from at_s, rounded to samples
  double settle_band = 0.1;
  double settle_window_s = 0.02;
  monitor::Criteria criteria{};
  RealtimeSpec realtime{};
  double sample_time_s = 0.0;
  int64_t samples() const;
};

// A launch's or a run's command-line values of scenario keys. load_scenario puts each in the
// scenario's tree where the file's key would be, so that it is read, range-checked and refused by
// the same code as the file's, its errors naming the file and the flag ("demo.yaml: --time-scale:
// realtime.time_scale: ...").
struct Overrides {
  std::optional<double> duration_s{};
  std::optional<std::string> transport{};  // realtime.transport
  std::optional<double> spin_us{};         // realtime.spin_us
  std::optional<double> early_wake_us{};   // realtime.early_wake_us
  std::optional<double> time_scale{};      // realtime.time_scale
  std::optional<uint64_t> seed{};
  std::optional<int> variation_case{};  // plant_overrides.variation_case
  std::optional<bool> shield{};         // realtime.shield (servo launch --shield / --no-shield)
};

// Throws ConfigError naming the file, line and key.
ScenarioSpec load_scenario(const std::string& path, const Overrides& overrides = {});

// Each process builds only its own part: the plant its emulator (model and disturbances, which may
// read CSV files), the controller its law and the refgen its planner, both designed on the plant's
// design model (the plant model alone, no disturbances, never a running emulator).
std::unique_ptr<plant::PlantEmulator> build_plant(const ScenarioSpec& spec);
PlantDesignModel build_design_model(const ScenarioSpec& spec);
std::unique_ptr<controller::ControlLaw> build_law(const ScenarioSpec& spec,
                                                  const PlantDesignModel& design);
std::unique_ptr<refgen::SeekPlanner> build_planner(const ScenarioSpec& spec,
                                                   const PlantDesignModel& design);

struct ScenarioParts {
  std::unique_ptr<plant::PlantEmulator> plant;
  std::unique_ptr<controller::ControlLaw> law;
  std::unique_ptr<refgen::SeekPlanner> planner;
};
// All three (servo sim, the launcher's up-front check, the experiments).
ScenarioParts build_parts(const ScenarioSpec& spec);

// The wall-clock sample period T' = T * time_scale [ns].
int64_t wall_period_ns(const ScenarioSpec& spec);

// The nodes' configurations for this scenario. `lockstep`: no wall clock (period 0, no deadlines).
plant::PlantNodeConfig plant_node_config(const ScenarioSpec& spec);
controller::ControllerNodeConfig controller_node_config(const ScenarioSpec& spec, bool lockstep,
                                                        bool send_predictions = true);
refgen::RefgenNodeConfig refgen_node_config(const ScenarioSpec& spec, bool lockstep);

// The law's name as ControlLaw::name() gives it, read from the controller YAML without designing
// it.
std::string law_name(const ScenarioSpec& spec);

monitor::RunInfo run_info(const ScenarioSpec& spec, const PlantInfo& plant,
                          const std::string& law_name, const std::string& mode);

}  // namespace hddservo::scenario
