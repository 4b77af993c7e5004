// hddservo_monitor: subscribes to every channel, prints a one-line status each second, and at the end
// (the "stopped" event of the plant, or of the bridge in a shared-memory launch, whose stream lags the
// plant's; SIGINT/SIGTERM; or --max-wait) writes summary.json. It is not a real-time
// process: it joins messages by sample index and may allocate freely. Its ingest core is the
// TraceBuilder (monitor/trace_builder.hpp: join by seq, duplicates, out-of-run seqs), fed through the
// transport's translators (transport/monitor_ingest.hpp), the same path `servo replay` takes.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>

#include "common/launch_key.hpp"
#include "common/write_gate.hpp"
#include "processes/hot_channels.hpp"
#include "transport/monitor_ingest.hpp"
#include "transport/hot_channel_intake.hpp"
#include "transport/shm_transport.hpp"
#include "scenario/run.hpp"
#include "scenario/scenario.hpp"
#include "transport/process.hpp"

using namespace hddservo;


int main(int argc, char** argv) {
  CLI::App app{"hddservo monitor"};
  std::string scenario_path, out_dir, mode = "launch";
  double max_wait_s = 3600.0;
  bool quiet = false, no_rt = false;
  std::string log_path;
  bool plots = false;
  app.add_option("scenario", scenario_path, "scenario YAML")->required();
  app.add_option("--out", out_dir, "folder for summary.json")->required();
  app.add_option("--mode", mode, "run mode recorded in the summary (launch | lockstep: lossless hot channels)")
      ->check(CLI::IsMember({"launch", "lockstep"}));
  app.add_option("--max-wait", max_wait_s, "give up after this many seconds [s]");
  app.add_flag("--quiet", quiet, "no live status line");
  app.add_flag("--no-rt", no_rt, "no SCHED_FIFO for the monitor");
  app.add_option("--log", log_path, "write every message to this LCM log file");
  app.add_flag("--plots", plots, "write SVG plots (trace, PES trace and spectrum, plant Bode) at the end");
  HotChannelOptions hot_options;  // the launcher's overrides, so that run_info records what really ran
  hot_options.add_to(app);
  CLI11_PARSE(app, argc, argv);
  log::setup("monitor", hot_options.log_level);
  return run_process("monitor", [&] {
    const scenario::ScenarioSpec spec = scenario::load_scenario(scenario_path, hot_options.overrides());
    // The plant model, for the plant's facts and its Bode plot; the monitor builds nothing else.
    const std::unique_ptr<plant::PlantModel> plant_model = plant::make_plant_model(spec.plant_config);
    monitor::RunInfo info = scenario::run_info(spec, plant_model->info(), scenario::law_name(spec), mode);
    std::filesystem::create_directories(out_dir);
    // Over shm the hot channels come from shared memory, not through the bridge's LCM copies: at 26.4 kHz
    // the loopback multicast of every position and control costs more than a core (README, "Transports").
    // Joining the launch's namespaces hides /tmp, so the output folder is pinned first.
    const bool hot_from_shm = hot_transport_kind(spec) == transport::TransportKind::shm;
    // The folder as the user named it, for messages about its files (the pinned path is /proc/self/fd/N).
    std::map<std::string, std::string> shown_as;
    if (hot_from_shm) {
      const std::filesystem::path log = log_path;
      const bool log_in_out = !log_path.empty() && std::filesystem::equivalent(log.parent_path(), out_dir);
      if (!log_path.empty() && !log_in_out) log_path = transport::pin_directory(log.parent_path().string()) + "/" + log.filename().string();
      const std::string user_out_dir = out_dir;
      out_dir = transport::pin_directory(out_dir);
      shown_as[out_dir] = user_out_dir;
      if (!log_path.empty() && !log_in_out) shown_as[log_path.substr(0, log_path.rfind('/'))] = log.parent_path().string();
      if (log_in_out) log_path = out_dir + "/" + log.filename().string();
      transport::prepare_process_transport(transport::TransportKind::shm, "monitor");
    }
    // Not a real-time loop: a low SCHED_FIFO priority only keeps it from being starved into dropping
    // packets by compilers or stress load (it blocks in poll() between messages).
    if (spec.realtime.monitor.priority > 0 && !no_rt) {
      RtRequest r;
      r.priority = spec.realtime.monitor.priority;
      r.cpu = spec.realtime.monitor.cpu;
      r.lock_memory = false;
      enter_realtime(r);
    }
    LcmBus bus("monitor");
    monitor::TraceBuilder builder(spec.sample_time_s, spec.samples());
    builder.expect_launch_key(launch_key_from_environment());  // common/launch_key.hpp
    bool plant_stopped = false;
    nlohmann::json safety = nullptr;  // the plant's safety report (its "safety" event)
    std::vector<monitor::EventRecord> events;
    monitor::LiveIngest ingest(bus, builder, [&](const monitor::EventRecord& e) {
      events.push_back(e);
      if (e.sender_id == kPlant && e.kind == "stopped") plant_stopped = true;
      if (e.sender_id == kPlant && e.kind == "safety") safety = nlohmann::json::parse(e.text, nullptr, false);
      if (e.kind == "seek_rejected" || e.kind == "fault") spdlog::warn("{}: {}", e.process, e.text);
    }, log_path, hot_from_shm ? monitor::kNonHotChannels : ".*");
    std::unique_ptr<transport::LoopTransport> hot;
    std::unique_ptr<transport::HotChannelIntake> intake;  // over shm: the hot channels' own thread and ring
    if (hot_from_shm) {
      // In lockstep its queues are lossless: the loop waits for it rather than run past it.
      hot = transport::make_loop_transport(transport::TransportKind::shm, "monitor", {},
                                           mode == "lockstep" ? transport::Delivery::lossless : transport::Delivery::drop_oldest);
      intake = std::make_unique<transport::HotChannelIntake>(*hot, size_t{64} << 20, 1'000'000,
                                                             no_rt ? 0 : spec.realtime.intake.priority, spec.realtime.intake.cpu);
      intake->start();
    }
    const auto drain_intake = [&] {
      return intake->drain([&](transport::HotChannel ch, const uint8_t* data, int size, int64_t utime) {
        ingest.on_message(transport::lcm_channel_name(ch), data, size, utime);
      });
    };
    publish_event(bus, kMonitor, "monitor", "run_info", run_info_to_json(info, spec.sample_time_s, spec.samples()).dump());
    publish_event(bus, kMonitor, "monitor", "ready", "writing to " + out_dir);
    const int64_t t_start = monotonic_ns();
    int64_t next_status = t_start + 1'000'000'000, stop_at = 0;
    int64_t last_seq_status = -1;
    // A file the monitor cannot write (a full disk) is said at once, to the launcher too (a "write_failed"
    // event): the run goes on, and its verdict names the file and the error.
    std::vector<std::string> write_failures;
    auto write_failed = [&](std::string why) {
      for (const auto& [pinned, shown] : shown_as)
        for (size_t at = why.find(pinned + "/"); at != std::string::npos; at = why.find(pinned + "/", at + shown.size()))
          why.replace(at, pinned.size(), shown);
      spdlog::error("{}", why);
      write_failures.push_back(why);
      publish_event(bus, kMonitor, "monitor", "write_failed", why);
    };
    while (true) {
      if (intake) {  // the intake thread fills its ring every millisecond; LCM brings events and timing
        const int handled = drain_intake();
        while (bus.handle_timeout(0) > 0) {
        }
        if (handled == 0) bus.handle_timeout(1);
      } else {
        bus.handle_timeout(50);
      }
      const int64_t now = monotonic_ns();
      if ((plant_stopped || g_stop_requested) && stop_at == 0) stop_at = now + 500'000'000;  // stragglers
      if (write_failures.empty() && !ingest.log_error().empty()) write_failed(ingest.log_error());
      if (stop_at != 0 && now >= stop_at) break;
      if (now - t_start > static_cast<int64_t>(max_wait_s * 1e9)) break;
      if (now >= next_status) {
        next_status += 1'000'000'000;
        const int64_t seq = builder.last_position_seq();
        const int64_t window = static_cast<int64_t>(std::llround(1.0 / spec.sample_time_s));
        const double pes3 = builder.recent_following_3sigma(window);
        // The spectrum of the last second of following: published for lcm-spy and any live view, and
        // its largest peaks on the status line.
        const std::string peaks = monitor::publish_pes_spectrum(bus, builder.recent_following_pes(window), spec.sample_time_s, seq,
                                                       info.output_unit);
        if (quiet) continue;
        const auto& c = builder.counts();
        std::string timing;
        if (info.write_fault_threshold > 0.0) {  // the write gate over the last second's following samples
          WriteGate gate(info.write_fault_threshold, info.write_reenable_samples);
          gate.restart();
          for (double e : builder.recent_following_pes(window)) gate.on_sample(e);
          timing += " | write inhibit " + std::to_string(gate.counts().inhibit_ratio() * 100.0).substr(0, 5) + " %, " +
                    std::to_string(gate.counts().writes_over_threshold) + " over threshold while enabled";
        }
        for (const auto& s : builder.timing())
          timing += " | " + s.process + " wake p99 " + std::to_string(s.wake.quantile_ns(0.99) / 1000) + " us, miss " +
                    std::to_string(s.deadline_misses);
        char line[256];
        std::snprintf(line, sizeof line, "t=%.1f s sample %lld (+%lld/s) PES 3-sigma (last 1 s following) %.4g %s",
                      static_cast<double>(seq + 1) * spec.sample_time_s, static_cast<long long>(seq),
                      static_cast<long long>(seq - last_seq_status), pes3, info.output_unit.c_str());
        spdlog::info("{}{} | pos {} ctl {} ref {}{}", line, peaks, c.positions, c.controls, c.references, timing);
        last_seq_status = seq;
      }
    }
    nlohmann::json intake_json = nullptr;
    if (intake) {
      intake->stop();
      drain_intake();
      const transport::IntakeCounts c = intake->counts();
      intake_json = {{"records", c.records}, {"ring_full", c.ring_full}, {"queue_overflows", c.queue_overflows},
                     {"peak_bytes", c.peak_bytes}, {"capacity_bytes", c.capacity_bytes}, {"realtime", intake->realtime()},
                     {"max_poll_gap_ms", static_cast<double>(intake->max_gap_ns()) * 1e-6}, {"stall_count", intake->stall_count()}};
      nlohmann::json stalls = nlohmann::json::array();
      for (int i = 0; i < std::min(intake->stall_count(), transport::HotChannelIntake::kMaxStalls); ++i) {
        const transport::IntakeStall& st = intake->stall(i);
        stalls.push_back({{"at_s", static_cast<double>(st.at_ns) * 1e-9}, {"gap_ms", static_cast<double>(st.gap_ns) * 1e-6},
                          {"run_delay_ms", static_cast<double>(st.run_delay_ns) * 1e-6}, {"minor_faults", st.minor_faults},
                          {"major_faults", st.major_faults}, {"voluntary_switches", st.voluntary_switches},
                          {"involuntary_switches", st.involuntary_switches}});
      }
      intake_json["stalls"] = stalls;
    }
    ingest.close_log();  // the log is complete before the summary's work starts (launch waits, then kills)
    if (write_failures.empty() && !ingest.log_error().empty()) write_failed(ingest.log_error());
    const monitor::Trace trace = builder.finish();
    const bool write_plots = plots;
    const auto seeks = monitor::seeks_from_trace(trace, spec.initial_position);
    nlohmann::json summary = monitor::summarize(trace, seeks, builder.timing(), info);
    monitor::add_message_counts(summary, builder);
    nlohmann::json ev = nlohmann::json::array();
    for (const auto& e : events)
      if (e.kind != "run_info") ev.push_back({{"process", e.process}, {"kind", e.kind}, {"seq", e.seq}, {"text", e.text}});
    summary["events"] = ev;
    monitor::add_safety(summary, safety);
    monitor::add_completeness(summary, builder, {.plant_stopped = plant_stopped, .source = "the run"});
    if (!intake_json.is_null()) summary["monitor_intake"] = intake_json;
    // An incomplete log fails the run by name; the trace and the summary are written after it, so their
    // own failures reach the launcher as events only.
    summary["log_write_error"] = nullptr;
    if (!ingest.log_error().empty()) {
      summary["log_write_error"] = write_failures.front();  // the log's, with the folder as the user named it
      summary["passed"] = false;
      summary["failures"].push_back(write_failures.front());
    }
    const auto attempt = [&](const std::function<void()>& write) {
      try {
        write();
        return true;
      } catch (const std::exception& e) {
        write_failed(e.what());
        return false;
      }
    };
    if (!attempt([&] { monitor::write_json(out_dir + "/summary.json", summary); })) {
      // The verdict's core goes to the launcher instead (a "summary_unwritten" event), so that the run's
      // verdict still has its measurements, the write gate and the plant's safety report.
      nlohmann::json core = nlohmann::json::object();
      for (const char* key : {"passed", "failures", "completed", "samples", "samples_expected", "samples_seen", "rt", "pes",
                              "seeks", "write_gate", "safety", "log_complete", "log_write_error", "plant"})
        if (summary.contains(key)) core[key] = summary[key];
      publish_event(bus, kMonitor, "monitor", "summary_unwritten", core.dump());
    }
    attempt([&] { scenario::write_trace_csv(out_dir + "/trace.csv", trace); });
    if (write_plots)
      attempt([&] {
        for (const auto& f : scenario::write_run_plots(out_dir, trace, seeks, info, plant_model.get()))
          if (!quiet) spdlog::info("wrote {}", f);
      });
    if (!write_failures.empty()) return 1;
    if (!quiet) spdlog::info("wrote {}/summary.json", out_dir);
    return 0;
  });
}
