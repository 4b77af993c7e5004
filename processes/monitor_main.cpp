// hddservo_monitor: subscribes to every channel, prints a one-line status each second, and at the
// end (the "stopped" event of the plant, or of the bridge in a shared-memory launch, whose stream
// lags the plant's; SIGINT/SIGTERM; or --max-wait) writes summary.json. It is not a real-time
// process: it joins messages by sample index and may allocate freely. Wiring only: the run is
// LiveMonitor's (processes/live_monitor.hpp); its ingest core is the TraceBuilder
// (monitor/trace_builder.hpp: join by seq, duplicates, out-of-run seqs), fed through the
// transport's translators (transport/monitor_ingest.hpp), the same path `servo replay` takes.
#include <CLI/CLI.hpp>

#include "processes/hot_channels.hpp"
#include "processes/live_monitor.hpp"
#include "scenario/scenario.hpp"
#include "transport/process.hpp"

using namespace hddservo;

int main(int argc, char** argv) {
  CLI::App app{"hddservo monitor"};
  MonitorOptions options;
  app.add_option("--out", options.out_dir, "folder for summary.json")->required();
  app.add_option("--mode", options.mode,
                 "run mode recorded in the summary (launch | lockstep: lossless hot channels)")
      ->check(CLI::IsMember({"launch", "lockstep"}));
  app.add_option("--max-wait", options.max_wait_s, "give up after this many seconds [s]");
  app.add_flag("--quiet", options.quiet, "no live status line");
  app.add_flag("--no-rt", options.no_rt, "no SCHED_FIFO for the monitor");
  app.add_option("--log", options.log_path, "write every message to this LCM log file");
  app.add_flag("--plots", options.plots,
               "write SVG plots (trace, PES trace and spectrum, plant Bode) at the end");
  ProcessOptions process_options;  // the launch's resolved scenario and --log-level
  process_options.add_to(app);
  CLI11_PARSE(app, argc, argv);
  log::setup("monitor", process_options.log_level);
  return run_process("monitor", [&] {
    const scenario::ScenarioSpec spec = scenario::load_scenario(process_options.scenario_path);
    // The plant model, for the plant's facts and its Bode plot; the monitor builds nothing else.
    const std::unique_ptr<plant::PlantModel> plant_model =
        plant::make_plant_model(spec.plant_config);
    const monitor::RunInfo info =
        scenario::run_info(spec, plant_model->info(), scenario::law_name(spec), options.mode);
    // Over shm the hot channels come from shared memory, not through the bridge's LCM copies;
    // joining the launch's namespaces hides /tmp, so the output folders are pinned first.
    const bool hot_from_shm = hot_transport_kind(spec) == transport::TransportKind::shm;
    MonitorOutputs outputs =
        MonitorOutputs::prepare(options.out_dir, options.log_path, hot_from_shm);
    if (hot_from_shm)
      transport::prepare_process_transport(transport::TransportKind::shm, "monitor");
    // Not a real-time loop: a low SCHED_FIFO priority only keeps it from being starved into
    // dropping packets by compilers or stress load (it blocks in poll() between messages).
    if (spec.realtime.monitor.priority > 0 && !options.no_rt)
      enter_realtime({.priority = spec.realtime.monitor.priority,
                      .cpu = spec.realtime.monitor.cpu,
                      .lock_memory = false});
    LiveMonitor monitor(spec, info, options, std::move(outputs));
    monitor.run();
    return monitor.finish(plant_model.get());
  });
}
