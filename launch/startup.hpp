#pragma once
// The launch's start-up sequence, as data: a list of steps, each a process to start (or a message
// to send) and what must come before the next step. The order (README, "servo launch"):
//   stress-ng (--stress)          load for the whole run; waited for by nothing
//   RouDi (transport shm)         the launch's iceoryx broker; its socket must exist
//   monitor                       publishes run_info, opens run.lcmlog; its "ready" event (it has
//   subscribed) relay (--split)               creates the drive's network namespace; "ready", then
//   the launcher opens
//                                 a bus in that namespace, which the plant joins
//   bridge (transport shm)        the hot channels on the observation bus, for lcm-spy; "ready"
//   controller, refgen            each announces "ready"
//   seeks                         the scenario's seek commands, each answered seek_accepted (or
//   refused) rogue (--fault rogue:...)     ready before the plant starts; it begins at its sample
//   by itself go                            "go" to the refgen, which answers "streaming" (its
//   first window is out) plant                         the sample clock; it ends the run after
//   duration_s
// A step whose awaited event does not come within its time (or whose process dies first) stops the
// sequence: the later steps are never started, and the launch fails with the step's `fails_with`.
#include <optional>
#include <string>
#include <vector>

#include "scenario/scenario.hpp"
#include "transport/fault_spec.hpp"

namespace hddservo::launch {

enum class StepKind {
  process,  // spawn argv
  roudi,    // start the launch's RouDi (transport/roudi_launch.hpp), await its socket
  seeks,    // publish the scenario's seek commands, await each one's answer
  go,       // publish the launcher's "go" event
};

// What the next step waits for: the event `kind` from `process` (empty kind: nothing), within
// timeout_s.
struct Await {
  std::string process, kind;
  double timeout_s = 10.0;
  bool any() const { return !kind.empty(); }
};

// Where the step's process runs in a real-time launch: the scenario's realtime.<process> (the
// process pins itself and takes its priority; -1 / 0: any CPU / not real-time). A CPU shield reads
// it here.
struct Placement {
  int cpu = -1;
  int priority = 0;
};

struct Step {
  std::string
      name;  // the child's name in the run record ("monitor"), or the action's ("seeks", "go")
  StepKind kind = StepKind::process;
  std::vector<std::string> argv;
  bool own_log = true;              // stdout and stderr to OUT/NAME.log (false: the launcher's)
  bool in_drive_namespace = false;  // --split: the plant joins the relay's network namespace
  bool hosts_the_drive = false;     // --split: the relay; once ready, its namespace is the drive's
  bool without_launch_key =
      false;  // the rogue of a fault that stands for a process outside the launch
  Placement placement;
  Await await;
  std::string fails_with;  // the launch's failure when the awaited event does not come
};

// What the sequence needs of the launch: start a step, wait for what it awaits (nullopt: it came;
// else the failure, by default step.fails_with), and a hook before each step.
class StartupHost {
 public:
  virtual ~StartupHost() = default;
  virtual void before(const Step&) {}
  virtual void start(const Step& step) = 0;
  virtual std::optional<std::string> await(const Step& step) = 0;
};

// Runs the steps in order (before, start, await); the first failure ends it and is returned.
std::optional<std::string> run_startup(const std::vector<Step>& steps, StartupHost& host);

// The launcher's command line as the plan needs it (tools/launch_main.cpp parses it).
struct LaunchOptions {
  std::string scenario_abs;  // the scenario file's absolute path (the launch lock's; the processes
                             // get resolved_scenario())
  std::string out_dir = "out/launch";
  std::string bin_dir;      // the process executables (hddservo_monitor, ...)
  std::string tools_dir;    // the tools beside the launcher (hddservo_rogue)
  std::string stress_args;  // --stress: stress-ng's arguments ("" none)
  std::string log_level = "info";
  bool lockstep = false, no_rt = false, quiet = false, plots = false, split = false,
       hold_on_miss = false;
  int64_t inject_delay_every = 0, inject_delay_us = 0;
  int64_t spy_every =
      0;  // --spy-every / --spy-full: the bridge's live-view decimation (0: its default by rate)
  std::vector<std::string>
      plant_wrapper;  // HDDSERVO_PLANT_WRAPPER's words, put before the plant's argv
  // Lockstep is a correctness mode, not a timing run: the trio ping-pongs flat out, and at
  // SCHED_FIFO it would starve the monitor and the logger; so it runs without real-time priority.
  bool realtime() const { return !(no_rt || lockstep); }
  // DIR/scenario.yaml, absolute: the scenario with the launch's overrides applied
  // (prepare_run_folder writes it), the one file every process of the launch loads.
  std::string resolved_scenario() const;
};

// A double as text that parses back to the same double (std::to_string keeps 6 decimals).
std::string exact(double v);

// The start-up sequence of `spec` launched with `options` and `faults` (already checked).
std::vector<Step> startup_plan(const scenario::ScenarioSpec& spec, const LaunchOptions& options,
                               const std::vector<transport::FaultSpec>& faults);

}  // namespace hddservo::launch
