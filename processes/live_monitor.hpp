#pragma once
// The live monitor's run (processes/monitor_main.cpp wires it): it takes every channel of the
// launch, the hot ones over shm from shared memory through its own intake thread
// (transport/hot_channel_intake.hpp: at 26.4 kHz the loopback multicast of every position and
// control costs more than a core; README, "Transports"), feeds the TraceBuilder through the
// transport's translators (transport/monitor_ingest.hpp, the path `servo replay` takes), writes
// run.lcmlog, prints a status line each second, and at the end (monitor/live_status.hpp:
// LiveRunEnd) writes summary.json, trace.csv and, if asked, the plots.
//
// A file it cannot write (a full disk) is said at once, to the launcher too (a "write_failed"
// event), with the folder as the user named it: the run goes on, and its verdict names the file and
// the error.
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "monitor/summary.hpp"
#include "monitor/trace_builder.hpp"
#include "plant/model.hpp"
#include "scenario/scenario.hpp"
#include "transport/hot_channel_intake.hpp"
#include "transport/lcm_bus.hpp"
#include "transport/monitor_ingest.hpp"

namespace hddservo {

struct MonitorOptions {
  std::string out_dir;          // summary.json, trace.csv, plots
  std::string log_path;         // run.lcmlog ("": none)
  std::string mode = "launch";  // recorded in the summary; lockstep: lossless hot channels
  double max_wait_s = 3600.0;
  bool quiet = false, no_rt = false, plots = false;
};

// The monitor's output folder (created) and log path. Over shm the monitor joins the launch's mount
// namespace, whose private /tmp hides the user's folders: each is pinned first
// (transport::pin_directory,
// "/proc/self/fd/N"), a log in the output folder through the output folder's pin.
struct MonitorOutputs {
  std::string out_dir, log_path;
  std::map<std::string, std::string>
      shown_as;  // a pinned folder -> the folder as the user named it

  static MonitorOutputs prepare(const std::string& out_dir, const std::string& log_path, bool pin);
  // `text` with every "PINNED/" of a pinned folder replaced by the folder as the user named it.
  std::string as_user_named(std::string text) const;
};

class LiveMonitor {
 public:
  // Joins the bus, starts the ingest (and over shm the intake thread), publishes run_info and
  // "ready".
  LiveMonitor(const scenario::ScenarioSpec& spec, const monitor::RunInfo& info,
              const MonitorOptions& options, MonitorOutputs outputs);
  // Until the run is over (the plant's "stopped" event and its stragglers, a stop request or
  // max_wait_s).
  void run();
  // Writes what the run gave; returns the process's exit code: 0, or 1 when a file could not be
  // written.
  int finish(const plant::PlantModel* plant_model);

 private:
  int drain_intake();
  void write_failed(const std::string& why);
  bool attempt(const std::function<void()>& write);

  const scenario::ScenarioSpec& spec_;
  monitor::RunInfo info_;
  MonitorOptions options_;
  MonitorOutputs outputs_;
  LcmBus bus_;
  monitor::TraceBuilder builder_;
  monitor::RunEvents events_;
  monitor::LiveIngest ingest_;
  std::unique_ptr<transport::LoopTransport> hot_;
  std::unique_ptr<transport::HotChannelIntake> intake_;
  std::vector<std::string> write_failures_;
};

}  // namespace hddservo
