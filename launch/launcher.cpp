#include "launch/launcher.hpp"

#include <sched.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>

#include "common/launch_key.hpp"
#include "common/rt_loop.hpp"
#include "hddservo/event_t.hpp"
#include "hddservo/seek_command_t.hpp"
#include "launch/launch_faults.hpp"
#include "launch/run_record.hpp"
#include "launch/supervisor.hpp"
#include "monitor/summary.hpp"
#include "refgen/streamer.hpp"
#include "scenario/run.hpp"
#include "transport/network_namespace.hpp"
#include "transport/process.hpp"
#include "transport/roudi_launch.hpp"
#include "transport/shm_transport.hpp"

namespace hddservo::launch {
namespace fs = std::filesystem;

void check_launchable(const scenario::ScenarioSpec& spec, const std::string& scenario_path) {
  if (spec.seeks.size() >= refgen::ReferenceStreamer::kPoolSize)
    throw std::runtime_error(scenario_path + ": seeks: " + std::to_string(spec.seeks.size()) +
                             " seeks, at most " +
                             std::to_string(refgen::ReferenceStreamer::kPoolSize - 1) + " per run");
}

CheckedLaunch check_launch(const std::string& scenario_path, scenario::Overrides overrides,
                           const std::vector<std::string>& fault_texts,
                           const LaunchOptions& options) {
  const char* lcm = transport_names().name(TransportKind::lcm);
  if (options.split && overrides.transport && *overrides.transport != lcm)
    throw std::runtime_error(
        "--split: the link between the drive and the host is LCM udpm; expected --transport lcm "
        "or none, got --transport " +
        *overrides.transport);
  if (options.split) overrides.transport = lcm;
  CheckedLaunch c{scenario::load_scenario(scenario_path, overrides), {}};
  scenario::build_parts(c.spec);
  c.faults = transport::parse_faults(fault_texts);
  transport::check_faults(c.faults, c.spec.duration_s,
                          c.spec.realtime.transport == TransportKind::shm, options.split);
  if (!c.faults.empty() && options.lockstep)
    throw transport::FaultSpecError("--fault: expected a clocked launch, not --lockstep");
  check_launchable(c.spec, scenario_path);
  return c;
}

std::vector<std::string> plant_wrapper_words(const char* wrapper) {
  std::vector<std::string> words;
  std::istringstream in(wrapper != nullptr ? wrapper : "");
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

std::optional<std::string> reserve_plant_cpu(const scenario::ScenarioSpec& spec,
                                             const std::string& scenario_path, bool realtime) {
  if (!spec.realtime.reserve_plant_cpu || spec.realtime.plant.cpu < 0 || !realtime)
    return std::nullopt;
  cpu_set_t set;
  CPU_ZERO(&set);
  const int plant_cpu = spec.realtime.plant.cpu;
  if (sched_getaffinity(0, sizeof set, &set) != 0 || !CPU_ISSET(plant_cpu, &set) ||
      CPU_COUNT(&set) < 2)
    return scenario_path + ": realtime.reserve_plant_cpu: expected CPU " +
           std::to_string(plant_cpu) + " and at least one other CPU available to this launch";
  CPU_CLR(plant_cpu, &set);
  if (sched_setaffinity(0, sizeof set, &set) != 0)
    return std::string("realtime.reserve_plant_cpu: sched_setaffinity failed: ") +
           std::strerror(errno);
  return std::nullopt;
}

void prepare_run_folder(const std::string& out_dir, const scenario::ScenarioSpec& spec) {
  fs::create_directories(out_dir);
  for (const char* stale : {"summary.json", "run.lcmlog"}) fs::remove(fs::path(out_dir) / stale);
  {
    std::ofstream(fs::path(out_dir) / "launcher.pid") << getpid() << "\n";
  }                                           // `servo spy` joins this namespace
  scenario::write_run_record(out_dir, spec);  // scenario.yaml and machine.json, for the report
  const uint64_t launch_key = draw_launch_key();
  setenv(kLaunchKeyEnv, format_launch_key(launch_key).c_str(), 1);
  write_launch_key_file(out_dir, launch_key);
}

namespace {

using EventSubscription =
    TypedSubscription<hddservo::event_t,
                      std::function<void(const hddservo::event_t*, const char*, int64_t)>>;

class Launch final : public StartupHost {
 public:
  Launch(const scenario::ScenarioSpec& spec, const LaunchOptions& o,
         const std::vector<transport::FaultSpec>& faults, const LaunchHooks& hooks)
      : spec_(spec),
        o_(o),
        hooks_(hooks),
        schedule_(faults, spec.sample_time_s, spec.realtime.time_scale),
        summary_path_(fs::path(o.out_dir) / "summary.json") {
    facts_.launch_started_ns = monotonic_ns();
    facts_.samples_expected = spec.samples();
    facts_.split = o.split;
  }

  int run() {
    try {
      bus_ = std::make_unique<LcmBus>("launch");
      // --split: the plant's events are taken from the drive's bus (opened after the relay's step);
      // over the relay they are only marked as relayed.
      sub_ = std::make_unique<EventSubscription>(
          *bus_, channel::event, [this](const hddservo::event_t* e, const char*, int64_t) {
            if (e == nullptr) return;
            if (o_.split && e->process == "plant")
              facts_.relayed_plant_events.insert({e->t_mono_ns, e->kind});
            else
              facts_.events.push_back(*e);
          });
      if (const auto failure = run_startup(startup_plan(spec_, o_, schedule_.faults()), *this))
        return fail(*failure);
      const double run_s = spec_.duration_s * spec_.realtime.time_scale;
      if (!o_.quiet)
        std::cerr << "launch: running " << spec_.name << " for " << run_s << " s ("
                  << spec_.samples() << " samples" << (o_.lockstep ? ", lockstep" : "")
                  << "); logs in " << o_.out_dir << "\n";
      if (const auto status = watch_the_plant(run_s)) return *status;
      stop_after_the_plant();
      // The verdict: the monitor's summary (or the launcher's own, when there is none) with the
      // launcher's sections, written once; printed on stdout whether or not it could be written.
      pump_events();  // the relay's counts, the monitor's last events
      monitor::Summary summary =
          summary_or_launchers_own(monitors_summary(), facts_.events, facts_.samples_expected);
      finish_summary(summary, record(), schedule_, false, std::cout);
      const bool written = write_summary(summary);
      return verdict(summary, written, hooks_.write_report);
    } catch (const std::exception& e) {
      buses_usable_ = false;  // a bus that threw is not pumped again
      return fail(e.what());
    }
  }

  void before(const Step& step) override {
    if (hooks_.before_step) hooks_.before_step(step);
  }

  void start(const Step& step) override {
    switch (step.kind) {
      case StepKind::process:
        sup_.start(
            step.name, step.argv,
            {.log_path = step.own_log ? (fs::path(o_.out_dir) / (step.name + ".log")).string() : "",
             .network_namespace = step.in_drive_namespace ? drive_namespace_ : -1,
             .without_launch_key = step.without_launch_key});
        if (step.name == "plant") facts_.plant_started_ns = monotonic_ns();
        break;
      case StepKind::roudi:
        roudi_ = start_roudi(o_.out_dir);
        sup_.adopt(step.name, roudi_.pid);
        break;
      case StepKind::seeks:
        break;  // the hand-shake is one command and its answer at a time (await)
      case StepKind::go:
        publish_event(*bus_, kLauncher, "launch", "go", "start streaming");
        break;
    }
  }

  std::optional<std::string> await(const Step& step) override {
    if (step.kind == StepKind::roudi) {
      if (!wait_roudi_ready(roudi_, step.await.timeout_s, [&] { return sup_.reap(step.name); }))
        return step.fails_with;
      setenv(transport::kShmNamespaceEnv, std::to_string(roudi_.pid).c_str(), 1);
      return std::nullopt;
    }
    if (step.kind == StepKind::seeks) return seek_hand_shake(step.await.timeout_s);
    if (step.await.any() && !wait_for(step.await.process, step.await.kind, step.await.timeout_s))
      return step.fails_with;
    if (step.hosts_the_drive) open_the_drive_bus(sup_[step.name].pid);
    return std::nullopt;
  }

 private:
  void handle_buses(int timeout_ms) {
    bus_->handle_timeout(timeout_ms);
    if (drive_bus_)
      while (drive_bus_->handle_timeout(0) > 0) {
      }
  }

  void pump_events() {
    if (!bus_ || !buses_usable_) return;
    for (int i = 0; i < 10; ++i) handle_buses(20);
  }

  bool seen(const std::string& process, const std::string& kind, int64_t ref_id = -1) const {
    return std::any_of(facts_.events.begin(), facts_.events.end(), [&](const hddservo::event_t& e) {
      return e.process == process && e.kind == kind && (ref_id < 0 || e.ref_id == ref_id);
    });
  }

  // The event, within `seconds`; false also when a process (stress-ng aside) died first.
  bool wait_for(const std::string& process, const std::string& kind, double seconds) {
    const int64_t until = monotonic_ns() + static_cast<int64_t>(seconds * 1e9);
    while (monotonic_ns() < until && !g_stop_requested) {
      if (seen(process, kind)) return true;
      for (const auto& [name, c] : sup_.children())
        if (name != "stress" && sup_.reap(name)) return false;  // a process died during start-up
      handle_buses(20);
    }
    return false;
  }

  // This thread visits the drive's namespace only to open a bus there: the sockets stay in it.
  void open_the_drive_bus(pid_t relay) {
    drive_namespace_ = transport::open_network_namespace(relay);
    transport::in_network_namespace(drive_namespace_, [&] {
      drive_bus_ = std::make_unique<LcmBus>("launch");
      drive_sub_ = std::make_unique<EventSubscription>(
          *drive_bus_, channel::event, [this](const hddservo::event_t* e, const char*, int64_t) {
            if (e != nullptr && e->process == "plant") facts_.events.push_back(*e);
          });
    });
  }

  // Each of the scenario's seeks, answered seek_accepted (or seek_rejected: the launch fails)
  // within `seconds` of its command.
  std::optional<std::string> seek_hand_shake(double seconds) {
    hddservo::seek_command_t cmd{};
    cmd.sender_id = kLauncher;
    for (size_t i = 0; i < spec_.seeks.size(); ++i) {
      cmd.seq = static_cast<int64_t>(i + 1);
      cmd.t_mono_ns = monotonic_ns();
      cmd.start_seq = spec_.seeks[i].start_seq;
      cmd.target = spec_.seeks[i].target;
      bus_->lcm().publish(channel::seek_command, &cmd);
      const int64_t until = monotonic_ns() + static_cast<int64_t>(seconds * 1e9);
      bool answered = false;
      while (!answered && monotonic_ns() < until && !g_stop_requested) {
        handle_buses(20);
        for (const auto& e : facts_.events)
          if (e.process == "refgen" && e.ref_id == cmd.seq &&
              (e.kind == "seek_accepted" || e.kind == "seek_rejected")) {
            answered = true;
            if (e.kind == "seek_rejected")
              return "the reference generator refused seek " + std::to_string(cmd.seq) + ": " +
                     e.text;
          }
      }
      if (!answered)
        return "no answer from the reference generator to seek " + std::to_string(cmd.seq);
    }
    return std::nullopt;
  }

  // Where each process may run once the plant's loop runs (every loop has pinned itself by then)
  // and how the kernel schedules its threads, for summary.json's cpu section; split, each one's
  // network namespace.
  void record_placement() {
    for (const auto& [name, c] : sup_.children()) {
      if (c.exited) continue;
      facts_.cpus_allowed[name] = cpus_allowed_list(c.pid);
      facts_.scheduling[name] = describe_scheduling(c.pid);
      if (o_.split) facts_.namespaces[name] = transport::network_namespace_of(c.pid);
    }
    if (o_.split && !sup_["plant"].exited)
      facts_.plant_interfaces = transport::interfaces_of(sup_["plant"].pid);
    // Under a CPU shield (launch/launch_shield.hpp): which of each process's threads are in the
    // loop's cpuset.
    const char* loop_tasks_file = std::getenv(kShieldLoopTasksEnv);
    if (loop_tasks_file == nullptr) return;
    std::set<std::string> in_loop;
    std::ifstream loop_tasks(loop_tasks_file);
    for (std::string tid; loop_tasks >> tid;) in_loop.insert(tid);
    facts_.loop_threads.clear();
    for (const auto& [name, c] : sup_.children()) {
      std::error_code ec;
      if (!c.exited)
        for (const auto& task :
             fs::directory_iterator("/proc/" + std::to_string(c.pid) + "/task", ec))
          if (in_loop.count(task.path().filename().string())) ++facts_.loop_threads[name];
    }
  }

  // Until the plant ends: faults at their times, placement recorded, every other process watched.
  // An exit status when the launch ends otherwise (a process died, the plant overran its time, an
  // interruption).
  std::optional<int> watch_the_plant(double run_s) {
    const int64_t give_up =
        monotonic_ns() +
        static_cast<int64_t>((o_.lockstep ? 20.0 * run_s + 60.0 : run_s + 30.0) * 1e9);
    // Fault times count from sample 0: the plant's "started" event plus its start delay (0.2 s).
    int64_t t0_ns = -1, next_fault_ns = std::numeric_limits<int64_t>::max();
    int recorded = 0;
    while (!sup_.reap("plant")) {
      // Once when the plant starts, and again half a second into its loop, when every helper thread
      // a loop created has left its CPU and priority (a run shorter than that keeps the first
      // record).
      if (recorded < 2)
        for (const auto& e : facts_.events)
          if (e.process == "plant" && e.kind == "started" &&
              (recorded == 0 || monotonic_ns() > e.t_mono_ns + 700'000'000)) {
            record_placement();
            ++recorded;
            break;
          }
      if (!schedule_.faults().empty()) {
        if (t0_ns < 0)
          for (const auto& e : facts_.events)
            if (e.process == "plant" && e.kind == "started") t0_ns = e.t_mono_ns + 200'000'000;
        if (t0_ns >= 0)
          next_fault_ns = schedule_.poll(
              monotonic_ns(), t0_ns, [this](const std::string& n) { return sup_.running_pid(n); });
      }
      if (g_stop_requested) {
        std::cerr << "launch: interrupted; stopping every process\n";
        stop_all();
        return 130;
      }
      if (monotonic_ns() > give_up) return fail("the plant did not finish in time");
      for (const char* n : {"controller", "refgen", "monitor", "bridge", "roudi", "relay"})
        if (sup_.has(n) && sup_.reap(n)) {
          // Without its controller (or, split, the relay to it) the plant's watchdog retracts the
          // head: let it reach the ramp (up to 2 s) before everything stops, so the run's record
          // has the park (the drive's bus has it when the relay is gone:
          // split.plant_events_not_relayed).
          const bool loop_cut = std::string(n) == "controller" || std::string(n) == "relay";
          const int64_t until = monotonic_ns() + (loop_cut ? 2'000'000'000 : 0);
          while (monotonic_ns() < until && !seen("plant", "parked") && !sup_.reap("plant"))
            handle_buses(20);
          return fail(std::string("the ") + n +
                      " stopped during the run: " + describe_exit(sup_[n]));
        }
      const int64_t to_next_fault_ms = (next_fault_ns - monotonic_ns()) / 1'000'000;
      handle_buses(static_cast<int>(std::clamp<int64_t>(to_next_fault_ms, 1, 50)));
    }
    facts_.plant_done_ns = monotonic_ns();
    return std::nullopt;
  }

  // The plant is done: the others stop now; the monitor writes its summary on the plant's stop
  // event.
  void stop_after_the_plant() {
    schedule_.resume_all(monotonic_ns());
    // A plant that did not exit by itself (killed) sent no "stopped" event: the monitor is told at
    // once. And its shm peers may then hang in their iceoryx teardown after their last report (seen
    // in 2 of 4
    // `--fault kill:plant` runs: SIGTERM ignored until SIGKILL), so they get 1 s, not 3.
    const bool plant_exited = WIFEXITED(sup_["plant"].status);
    if (sup_.has("controller")) sup_.stop("controller", SIGTERM, plant_exited ? 3.0 : 1.0);
    loop_stopped();
    // The relay goes after the others: it still carries the plant's last truth batch and "stopped"
    // event.
    for (const char* n : {"refgen", "bridge", "rogue", "relay"})
      if (sup_.has(n)) sup_.stop(n, SIGTERM, plant_exited ? 3.0 : 1.0);
    // The monitor's summary of a long run takes a while: 12.8 s for a 10-minute soak's 6,000,000
    // samples (2026-12-16), and a 15 s wait once killed it mid-way. Its log is closed before that
    // work starts (processes/monitor_main.cpp), so only a hung monitor is killed, and it loses no
    // logged message.
    const double monitor_finish_s = 10.0 + 4e-6 * static_cast<double>(spec_.samples());
    if (!sup_.wait_exit("monitor", plant_exited ? monitor_finish_s : 0.0))
      sup_.stop("monitor", SIGTERM, 5.0);
    if (sup_.has("roudi")) sup_.stop("roudi", SIGTERM, 5.0);
    if (sup_.has("stress")) sup_.stop("stress", SIGTERM, 3.0);
    after_stop();
  }

  // RouDi goes last: it must outlive every application registered with it (the monitor included).
  void stop_all() {
    schedule_.resume_all(
        monotonic_ns());  // a stopped process takes SIGTERM only once it runs again
    for (const char* n : {"plant", "controller"})
      if (sup_.has(n)) sup_.stop(n, SIGTERM, 3.0);
    loop_stopped();
    for (const char* n : {"refgen", "bridge", "rogue", "relay"})
      if (sup_.has(n)) sup_.stop(n, SIGTERM, 3.0);
    if (sup_.has("monitor")) sup_.stop("monitor", SIGTERM, 5.0);
    if (sup_.has("roudi")) sup_.stop("roudi", SIGTERM, 5.0);
    if (sup_.has("stress")) sup_.stop("stress", SIGTERM, 3.0);
    after_stop();
  }

  // The loop's CPU is given back (the shield) as soon as the loop is gone: the observers stop, and
  // the monitor writes its summary, with every CPU, not on the one that held the whole machine's
  // load for the run.
  void loop_stopped() {
    if (hooks_.loop_stopped && !loop_stopped_done_) hooks_.loop_stopped();
    loop_stopped_done_ = true;
  }

  void after_stop() {
    loop_stopped();
    if (hooks_.after_stop && !after_stop_done_) hooks_.after_stop();
    after_stop_done_ = true;
  }

  // The run's summary.json as the monitor wrote it (a non-object when there is none).
  nlohmann::json monitors_summary() const {
    nlohmann::json s;
    if (std::ifstream in(summary_path_); in) s = nlohmann::json::parse(in, nullptr, false);
    return s;
  }

  const RunFacts& record() {
    facts_.processes = sup_.children();
    facts_.now_ns = monotonic_ns();
    if (o_.split) facts_.host_namespace = transport::network_namespace_of(getpid());
    if (hooks_.add_facts) hooks_.add_facts(facts_);
    return facts_;
  }

  // One atomic write; a file it cannot write is named with the system's error on stderr and in the
  // verdict (the run then fails, whatever it measured).
  bool write_summary(const monitor::Summary& summary) {
    try {
      monitor::write_summary(summary_path_.string(), summary);
      return true;
    } catch (const std::exception& e) {
      std::cerr << "servo launch: " << e.what() << "\n";
      write_errors_.push_back(e.what());
      return false;
    }
  }

  int verdict(const monitor::Summary& summary, bool written,
              const std::function<std::optional<std::string>()>& report) {
    return print_verdict(std::cout, summary, spec_.name,
                         {summary_path_.string(), (fs::path(o_.out_dir) / "run.lcmlog").string()},
                         written, write_errors_, report);
  }

  int fail(const std::string& why) {
    std::cerr << "servo launch: " << why << " (process logs in " << o_.out_dir << ")\n";
    stop_all();
    pump_events();
    // The monitor wrote its summary on SIGTERM; a run cut short never passes, whatever it measured.
    monitor::Summary s =
        summary_or_launchers_own(monitors_summary(), facts_.events, facts_.samples_expected);
    s.fail(why);
    try {
      finish_summary(s, record(), schedule_, true, std::cout);
    } catch (const std::exception&
                 e) {  // a summary the launcher cannot complete still leaves its verdict
      s.fail(std::string("the launcher could not complete the summary: ") + e.what());
    }
    const bool written = write_summary(s);
    verdict(s, written, {});
    return 1;
  }

  const scenario::ScenarioSpec& spec_;
  const LaunchOptions& o_;
  const LaunchHooks& hooks_;
  FaultSchedule schedule_;
  Supervisor sup_;
  RunFacts facts_;
  RoudiNamespace roudi_;
  std::unique_ptr<LcmBus> bus_, drive_bus_;
  std::unique_ptr<EventSubscription> sub_, drive_sub_;
  int drive_namespace_ = -1;  // --split: the relay's network namespace, which the plant joins
  bool buses_usable_ = true;
  bool loop_stopped_done_ = false;
  bool after_stop_done_ = false;
  std::vector<std::string> write_errors_;
  const fs::path summary_path_;
};

}  // namespace

int run_launch(const scenario::ScenarioSpec& spec, const LaunchOptions& options,
               const std::vector<transport::FaultSpec>& faults, const LaunchHooks& hooks) {
  Launch launch(spec, options, faults, hooks);
  return launch.run();
}

}  // namespace hddservo::launch
