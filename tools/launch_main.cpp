// hddservo_launch: `servo launch SCENARIO.yaml [--out DIR] [--duration S]` -- the real-time trio,
// the monitor (which also writes the LCM log), started in order and stopped cleanly
// (launch/launcher.hpp; the order is launch/startup.hpp's). `./servo` runs it inside a private
// network namespace (lo up, multicast on, 224.0.0.0/4 routed to lo), so nothing leaves the machine.
// Ctrl-C or SIGTERM stops everything.
// --split (README, "Split launch"): the plant, the "drive", runs in a network namespace of its own
// and the rest, the "host", in the launch's; the relay is the only link between the two LCM buses.
// Exit status: 0 only if every process ran to the end and the scenario's criteria held; 1 when not;
// 2 for a bad command line, scenario or fault spec; 3 when another launch holds these CPUs or this
// folder; 130 when interrupted.
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "common/log.hpp"
#include "common/log_cli.hpp"
#include "launch/launch_lock.hpp"
#include "launch/launch_shield.hpp"
#include "launch/launcher.hpp"
#include "report/report.hpp"
#include "scenario/scenario.hpp"
#include "transport/fault_spec.hpp"
#include "transport/process.hpp"

using namespace hddservo;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
  CLI::App app{"Launch the real-time trio and the monitor on a scenario"};
  launch::LaunchOptions o;
  // The scenario's command-line overrides: applied here once (load_scenario), written with the rest
  // of the scenario into DIR/scenario.yaml, which every process of the launch loads.
  scenario::Overrides overrides;
  std::string scenario_path;
  std::vector<std::string> fault_texts;
  bool report = true;
  app.add_option("scenario", scenario_path, "scenario YAML")->required();
  app.add_option("--out", o.out_dir, "output folder: summary.json, run.lcmlog, process logs");
  log::add_level_option(app, o.log_level);
  app.add_option("--duration", overrides.duration_s, "override duration_s [s]")
      ->check(CLI::PositiveNumber);
  app.add_option("--transport", overrides.transport,
                 "hot channels over shm or lcm (overrides realtime.transport)");
  app.add_option("--spin-us", overrides.spin_us,
                 "poll this long before blocking [us] (overrides realtime.spin_us)");
  app.add_option(
      "--early-wake-us", overrides.early_wake_us,
      "the plant's clock wakes this early and polls [us] (overrides realtime.early_wake_us)");
  app.add_option("--time-scale", overrides.time_scale,
                 "wall period = T x this (overrides realtime.time_scale)");
  app.add_flag("--lockstep", o.lockstep,
               "the plant waits for each control instead of the clock (equals servo sim)");
  app.add_flag("--no-rt", o.no_rt, "run without SCHED_FIFO / mlockall");
  app.add_flag("--quiet", o.quiet, "no live status line");
  app.add_flag("--plots", o.plots, "the monitor writes SVG plots at the end");
  app.add_flag("!--no-report", report, "do not write report.html");
  app.add_option("--bin", o.bin_dir,
                 "folder of the hddservo executables (default: next to this one)");
  app.add_option("--stress", o.stress_args,
                 "run stress-ng with these arguments for the whole run (e.g. \"--cpu 2\")");
  app.add_option("--inject-delay-every", o.inject_delay_every,
                 "controller: every N samples spend extra time")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--inject-delay-us", o.inject_delay_us, "controller: the extra time [us]")
      ->check(CLI::Range(0, 100000));
  app.add_flag("--hold-on-miss", o.hold_on_miss,
               "controller: send no control-ahead prediction (the plant holds the last input on a "
               "miss; for A/B runs)");
  app.add_flag("--split", o.split,
               "the plant (the drive) in a network namespace of its own, linked to the host's over "
               "LCM udpm by the relay "
               "(hot channels on lcm)");
  bool shield = false, no_shield = false;  // realtime.shield's overrides (launch/launch_shield.hpp)
  auto* shield_flag = app.add_flag("--shield", shield,
                                   "CPU shield on the reserved plant CPU (realtime.shield: true)");
  app.add_flag("--no-shield", no_shield, "no CPU shield for this launch (realtime.shield: false)")
      ->excludes(shield_flag);
  // The bridge's live view on the observation bus (transport/observation_bridge.hpp LiveView);
  // run.lcmlog is complete either way.
  auto* spy_every =
      app.add_option(
             "--spy-every", o.spy_every,
             "lcm-spy's view: the position, control and truth of every Nth sample (default: "
             "the smallest N that keeps it at 500 Hz or less; 26.4 kHz: 53)")
          ->check(CLI::PositiveNumber);
  bool spy_full = false;
  app.add_flag("--spy-full", spy_full, "lcm-spy's view: every sample (--spy-every 1)")
      ->excludes(spy_every);
  app.add_option("--fault", fault_texts,
                 "inject a fault (servo stress --fault; README, \"Fault injection\"); repeatable");
  CLI11_PARSE(app, argc, argv);
  if (spy_full) o.spy_every = 1;
  log::setup("launch", o.log_level);
  install_stop_handlers();

  // Everything is checked before anything starts: a bad law or model (every part is designed once
  // here), a bad fault spec (naming the spec and what was expected) or too many seeks exits 2.
  std::optional<launch::CheckedLaunch> checked;
  try {
    if (shield || no_shield) overrides.shield = shield;
    checked = launch::check_launch(scenario_path, overrides, fault_texts, o);
  } catch (const std::exception& e) {
    std::cerr << "servo launch: " << e.what() << "\n";
    return 2;
  }
  const scenario::ScenarioSpec& spec = checked->spec;
  const fs::path self = fs::canonical("/proc/self/exe");
  if (o.bin_dir.empty()) o.bin_dir = self.parent_path().parent_path().string();
  o.tools_dir = self.parent_path().string();
  o.scenario_abs = fs::absolute(scenario_path).string();
  // HDDSERVO_PLANT_WRAPPER (e.g. "heaptrack -o /tmp/plant") runs the plant under a measuring tool.
  o.plant_wrapper = launch::plant_wrapper_words(std::getenv("HDDSERVO_PLANT_WRAPPER"));
  // Before anything is created: refused (exit 3) while another launch holds these CPUs or this
  // folder.
  const launch::LaunchLocks locks =
      launch::launch_locks_or_exit(spec, o.out_dir, o.scenario_abs, o.realtime(), o.split);
  if (const auto why = launch::reserve_plant_cpu(spec, scenario_path, o.realtime())) {
    std::cerr << "servo launch: " << *why << "\n";
    return 2;
  }
  // Whatever the launch, a dead launcher's shield goes back first; a shielded one starts its
  // guardian.
  launch::LaunchShield cpu_shield(spec.realtime.plant.cpu, spec.realtime.shield && o.realtime(),
                                  self.parent_path() / "hddservo_shield");
  cpu_shield.start();
  launch::prepare_run_folder(o.out_dir, spec);

  launch::LaunchHooks hooks;
  cpu_shield.hook_into(hooks);
  if (report)
    hooks.write_report = [&]() -> std::optional<std::string> {
      try {
        return report::write_report(o.out_dir);
      } catch (const std::exception& e) {  // the run's verdict stands without its page
        spdlog::warn("no report: {}", e.what());
        return std::nullopt;
      }
    };
  return launch::run_launch(spec, o, checked->faults, hooks);
}
