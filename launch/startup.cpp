#include "launch/startup.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

namespace hddservo::launch {
namespace fs = std::filesystem;

std::optional<std::string> run_startup(const std::vector<Step>& steps, StartupHost& host) {
  for (const Step& step : steps) {
    host.before(step);
    host.start(step);
    if (auto failure = host.await(step)) return failure;
  }
  return std::nullopt;
}

std::string LaunchOptions::resolved_scenario() const {
  return (fs::absolute(out_dir) / "scenario.yaml").string();
}

std::string exact(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

namespace {

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& extra) {
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

// A process that announces "ready" when it has started (none: fails_with empty).
Step process_step(const std::string& name, std::vector<std::string> argv,
                  const scenario::ProcessRt* rt, bool realtime, const std::string& fails_with) {
  Step s;
  s.name = name;
  s.argv = std::move(argv);
  if (rt != nullptr && realtime) s.placement = Placement{rt->cpu, rt->priority};
  if (!fails_with.empty()) s.await = Await{name, "ready"};
  s.fails_with = fails_with;
  return s;
}

Step action_step(const std::string& name, StepKind kind, Await await,
                 const std::string& fails_with) {
  Step s;
  s.name = name;
  s.kind = kind;
  s.await = std::move(await);
  s.fails_with = fails_with;
  return s;
}

}  // namespace

std::vector<Step> startup_plan(const scenario::ScenarioSpec& spec, const LaunchOptions& o,
                               const std::vector<transport::FaultSpec>& faults) {
  const auto& rt = spec.realtime;
  const bool realtime = o.realtime();
  const bool over_shm = rt.transport == TransportKind::shm;
  const std::string scenario_yaml = o.resolved_scenario();
  const std::string& bin = o.bin_dir;
  std::vector<Step> steps;
  if (!o.stress_args.empty()) {
    std::vector<std::string> a{"stress-ng"};
    std::istringstream words(o.stress_args);
    for (std::string w; words >> w;) a.push_back(w);
    // It outlives the run's wall time by 30 s, so it loads the whole run (the launcher stops it
    // after).
    a.insert(a.end(),
             {"--timeout",
              std::to_string(static_cast<int>(std::ceil(spec.duration_s * rt.time_scale)) + 30)});
    steps.push_back(process_step("stress", a, nullptr, realtime, ""));
  }
  std::vector<std::string> rt_flags;
  if (o.lockstep) rt_flags.push_back("--lockstep");
  if (!realtime) rt_flags.push_back("--no-rt");
  // Every process loads the resolved scenario, the overrides in it, so that all of them run the
  // same run.
  const std::vector<std::string> hot_flags{"--log-level", o.log_level};
  rt_flags.insert(rt_flags.end(), hot_flags.begin(), hot_flags.end());
  const std::vector<std::string> no_rt =
      realtime ? std::vector<std::string>{} : std::vector<std::string>{"--no-rt"};

  if (over_shm) {
    // The launch's own RouDi, in its own IPC and mount namespaces (transport/roudi_launch.hpp):
    // every shared-memory process (the trio, the monitor, the bridge) joins them.
    steps.push_back(action_step(
        "roudi", StepKind::roudi, Await{"roudi", "ready"},
        "iceoryx RouDi did not start (see " + (fs::path(o.out_dir) / "roudi.log").string() + ")"));
  }
  // The monitor also writes run.lcmlog (transport/monitor_ingest.hpp says why it, not lcm-logger,
  // does).
  std::vector<std::string> mon{bin + "/hddservo_monitor",
                               scenario_yaml,
                               "--out",
                               o.out_dir,
                               "--mode",
                               o.lockstep ? "lockstep" : "launch",
                               "--log",
                               (fs::path(o.out_dir) / "run.lcmlog").string()};
  if (o.quiet) mon.push_back("--quiet");
  if (!realtime) mon.push_back("--no-rt");
  if (o.plots) mon.push_back("--plots");
  steps.push_back(process_step("monitor", with(mon, hot_flags), &rt.monitor, realtime,
                               "the monitor did not start"));
  steps.back().own_log = false;
  if (o.split) {
    // The relay creates the drive's namespace and links its bus to the host's
    // (processes/relay_main.cpp).
    steps.push_back(process_step(
        "relay", with(with({bin + "/hddservo_relay", scenario_yaml}, hot_flags), no_rt), &rt.relay,
        realtime, "the relay did not start"));
    steps.back().hosts_the_drive = true;
  }
  if (over_shm) {  // the bridge puts the hot channels (and the control bus) on the observation bus,
                   // for lcm-spy
    std::vector<std::string> bridge =
        with(with({bin + "/hddservo_bridge", scenario_yaml}, hot_flags), no_rt);
    if (o.spy_every > 0) bridge.insert(bridge.end(), {"--spy-every", std::to_string(o.spy_every)});
    steps.push_back(
        process_step("bridge", bridge, &rt.bridge, realtime, "the bridge did not start"));
  }
  auto with_faults = [&](std::vector<std::string> a, const std::string& process) {
    for (const auto& f : transport::faults_for(faults, process)) a.insert(a.end(), {"--fault", f});
    return a;
  };
  std::vector<std::string> ctl = with({bin + "/hddservo_controller", scenario_yaml}, rt_flags);
  if (o.inject_delay_every > 0)
    ctl.insert(ctl.end(), {"--inject-delay-every", std::to_string(o.inject_delay_every),
                           "--inject-delay-us", std::to_string(o.inject_delay_us)});
  if (o.hold_on_miss) ctl.push_back("--hold-on-miss");
  steps.push_back(process_step("controller", with_faults(ctl, "controller"), &rt.controller,
                               realtime, "the controller did not start"));
  steps.push_back(process_step(
      "refgen", with_faults(with({bin + "/hddservo_refgen", scenario_yaml}, rt_flags), "refgen"),
      &rt.refgen, realtime, "the reference generator did not start"));
  // Each seek command is answered seek_accepted (or seek_rejected) within 5 s.
  if (!spec.seeks.empty())
    steps.push_back(
        action_step("seeks", StepKind::seeks, Await{"refgen", "seek_accepted", 5.0}, ""));
  for (const auto& f : faults) {
    if (f.kind != transport::FaultKind::rogue) continue;
    Step rogue = process_step(
        "rogue",
        with({(fs::path(o.tools_dir) / "hddservo_rogue").string(), scenario_yaml, "--count",
              std::to_string(f.count), "--kind", f.rogue_kind, "--from-sample",
              std::to_string(std::llround(f.at_s / spec.sample_time_s))},
             hot_flags),
        nullptr, realtime, "the rogue publisher did not start");
    // mixed and spoof-position stand for a process outside the launch: started without its key.
    rogue.without_launch_key = f.rogue_kind == "mixed" || f.rogue_kind == "spoof-position";
    steps.push_back(rogue);
  }
  steps.push_back(action_step("go", StepKind::go, Await{"refgen", "streaming"},
                              "the reference generator did not start streaming"));
  std::vector<std::string> plant = o.plant_wrapper;
  const std::vector<std::string> plant_argv =
      with_faults(with({bin + "/hddservo_plant", scenario_yaml}, rt_flags), "plant");
  plant.insert(plant.end(), plant_argv.begin(), plant_argv.end());
  steps.push_back(process_step("plant", plant, &rt.plant, realtime, ""));
  steps.back().in_drive_namespace = o.split;
  return steps;
}

}  // namespace hddservo::launch
