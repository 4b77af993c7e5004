#pragma once
// One launch, from a checked scenario to its verdict: the run folder prepared, the start-up
// sequence (launch/startup.hpp) run, the plant watched to its end (faults carried out, placement
// recorded), every process stopped in order, summary.json completed (launch/run_record.hpp) and
// written once, the verdict printed. Stop order: SIGTERM to the loop processes, the bridge, the
// rogue and the relay (last: it still carries the plant's last truth batch and "stopped" event);
// the monitor writes summary.json on the plant's "stopped" event; RouDi goes last, since it must
// outlive every application registered with it.
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "launch/startup.hpp"
#include "scenario/scenario.hpp"
#include "transport/fault_spec.hpp"

namespace hddservo::launch {

struct RunFacts;  // launch/run_record.hpp

// Where the launch lets its caller in. A CPU shield goes here: before_step sees each step's
// placement (the plant's CPU before the plant starts), loop_stopped runs once the loop's processes
// (plant and controller) have exited and before the observers (refgen, bridge, monitor, RouDi) are
// told to stop, after_stop once every process has been stopped; both on every path out of a launch
// that started (a clean end, a failure, an interruption), loop_stopped first.
struct LaunchHooks {
  std::function<void(const Step&)> before_step;
  std::function<void()> loop_stopped;
  std::function<void()> after_stop;
  // What the caller adds to the run's facts (the CPU shield's report) once after_stop has run,
  // before summary.json's sections are made from them.
  std::function<void(RunFacts&)> add_facts;
  // The run's report page once summary.json is written (its path; nullopt when it could not be
  // made); empty: no report (--no-report).
  std::function<std::optional<std::string>()> write_report;
};

// Exit 2 material, checked before anything starts: a scenario with more seeks than the reference
// generator's pool holds (refgen::ReferenceStreamer::kPoolSize - 1). Throws std::runtime_error
// naming the file and the key.
void check_launchable(const scenario::ScenarioSpec& spec, const std::string& scenario_path);

// A launch's scenario and faults, checked before anything starts (exit 2 material).
struct CheckedLaunch {
  scenario::ScenarioSpec spec;
  std::vector<transport::FaultSpec> faults;
};
// Loads the scenario with the command line's `overrides` (a --split launch's hot channels on LCM:
// the relay is LCM on both sides; another --transport is refused), designs every part once (a bad
// law or model), parses and checks the --fault specs (naming the spec and what was expected: none
// with `options.lockstep`) and check_launchable. Throws std::runtime_error on the first problem.
CheckedLaunch check_launch(const std::string& scenario_path, scenario::Overrides overrides,
                           const std::vector<std::string>& fault_texts,
                           const LaunchOptions& options);

// HDDSERVO_PLANT_WRAPPER's value (e.g. "heaptrack -o /tmp/plant": a measuring tool the plant runs
// under) as the words put before the plant's argv; none for nullptr or blanks.
std::vector<std::string> plant_wrapper_words(const char* wrapper);

// realtime.reserve_plant_cpu: this thread, and so every process forked from it, leaves the plant's
// CPU to the loop; the plant (and a controller configured onto that CPU) pins itself there. The
// error (naming the file and key) when the CPU or no other CPU is available; nullopt when done or
// not asked for.
std::optional<std::string> reserve_plant_cpu(const scenario::ScenarioSpec& spec,
                                             const std::string& scenario_path, bool realtime);

// The run folder: created, the last run's summary.json and run.lcmlog removed, launcher.pid (which
// `servo spy` joins), scenario.yaml and machine.json for the report, and this launch's key
// (common/launch_key.hpp) in the environment every child inherits and in launch.key (0600) for
// replays.
void prepare_run_folder(const std::string& out_dir, const scenario::ScenarioSpec& spec);

// The launch itself; returns the launcher's exit status: 0 only if every process ran to the end and
// the scenario's criteria held, 1 otherwise, 130 when interrupted (Ctrl-C or SIGTERM to the
// launcher).
int run_launch(const scenario::ScenarioSpec& spec, const LaunchOptions& options,
               const std::vector<transport::FaultSpec>& faults, const LaunchHooks& hooks = {});

}  // namespace hddservo::launch
