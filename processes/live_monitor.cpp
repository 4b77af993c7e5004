#include "processes/live_monitor.hpp"

#include <spdlog/spdlog.h>

#include <filesystem>

#include "common/launch_key.hpp"
#include "monitor/live_status.hpp"
#include "processes/hot_channels.hpp"
#include "scenario/run.hpp"
#include "transport/process.hpp"
#include "transport/shm_transport.hpp"

namespace hddservo {

MonitorOutputs MonitorOutputs::prepare(const std::string& out_dir, const std::string& log_path,
                                       bool pin) {
  MonitorOutputs o{out_dir, log_path, {}};
  std::filesystem::create_directories(out_dir);
  if (!pin) return o;
  const std::filesystem::path log = log_path;
  const bool log_in_out =
      !log_path.empty() && std::filesystem::equivalent(log.parent_path(), out_dir);
  if (!log_path.empty() && !log_in_out)
    o.log_path =
        transport::pin_directory(log.parent_path().string()) + "/" + log.filename().string();
  o.out_dir = transport::pin_directory(out_dir);
  o.shown_as[o.out_dir] = out_dir;
  if (!log_path.empty() && !log_in_out)
    o.shown_as[o.log_path.substr(0, o.log_path.rfind('/'))] = log.parent_path().string();
  if (log_in_out) o.log_path = o.out_dir + "/" + log.filename().string();
  return o;
}

std::string MonitorOutputs::as_user_named(std::string text) const {
  for (const auto& [pinned, shown] : shown_as)
    for (size_t at = text.find(pinned + "/"); at != std::string::npos;
         at = text.find(pinned + "/", at + shown.size()))
      text.replace(at, pinned.size(), shown);
  return text;
}

LiveMonitor::LiveMonitor(const scenario::ScenarioSpec& spec, const monitor::RunInfo& info,
                         const MonitorOptions& options, MonitorOutputs outputs)
    : spec_(spec),
      info_(info),
      options_(options),
      outputs_(std::move(outputs)),
      bus_("monitor"),
      builder_(spec.sample_time_s, spec.samples()),
      ingest_(
          bus_, builder_,
          [this](const monitor::EventRecord& e) {
            events_.add(e);
            if (e.kind == "seek_rejected" || e.kind == "fault")
              spdlog::warn("{}: {}", e.process, e.text);
          },
          outputs_.log_path,
          hot_transport_kind(spec) == transport::TransportKind::shm ? monitor::kNonHotChannels
                                                                    : ".*") {
  builder_.expect_launch_key(launch_key_from_environment());  // common/launch_key.hpp
  if (hot_transport_kind(spec) == transport::TransportKind::shm) {
    // In lockstep its queues are lossless: the loop waits for it rather than run past it.
    hot_ = transport::make_loop_transport(transport::TransportKind::shm, "monitor", {},
                                          options_.mode == "lockstep"
                                              ? transport::Delivery::lossless
                                              : transport::Delivery::drop_oldest);
    intake_ = std::make_unique<transport::HotChannelIntake>(
        *hot_, size_t{64} << 20, 1'000'000, options_.no_rt ? 0 : spec.realtime.intake.priority,
        spec.realtime.intake.cpu);
    intake_->start();
  }
  publish_event(bus_, kMonitor, "monitor", "run_info",
                run_info_to_json(info_, spec.sample_time_s, spec.samples()).dump());
  publish_event(bus_, kMonitor, "monitor", "ready", "writing to " + outputs_.out_dir);
}

int LiveMonitor::drain_intake() {
  return intake_->drain(
      [&](transport::HotChannel ch, const uint8_t* data, int size, int64_t utime) {
        ingest_.on_message(transport::lcm_channel_name(ch), data, size, utime);
      });
}

void LiveMonitor::write_failed(const std::string& what) {
  const std::string why = outputs_.as_user_named(what);
  spdlog::error("{}", why);
  write_failures_.push_back(why);
  publish_event(bus_, kMonitor, "monitor", "write_failed", why);
}

bool LiveMonitor::attempt(const std::function<void()>& write) {
  try {
    write();
    return true;
  } catch (const std::exception& e) {
    write_failed(e.what());
    return false;
  }
}

namespace {
constexpr int kDrainPeriodMs = 10;  // [ms]
}  // namespace

void LiveMonitor::run() {
  const int64_t t_start = monotonic_ns();
  monitor::LiveRunEnd end(t_start, options_.max_wait_s);
  int64_t next_status = t_start + 1'000'000'000, last_seq_status = -1;
  while (true) {
    if (intake_) {  // the intake thread fills its ring every millisecond; LCM brings events and
                    // timing
      // The ring holds seconds, so it is emptied every kDrainPeriodMs (or when an LCM message wakes
      // the thread) in batches of ~260 messages at 26.4 kHz, not every millisecond: each wake-up
      // costs tens of microseconds on a 2-CPU VM, and the monitor is not in the loop.
      drain_intake();
      while (bus_.handle_timeout(0) > 0) {
      }
      bus_.handle_timeout(kDrainPeriodMs);
    } else {
      bus_.handle_timeout(50);
    }
    const int64_t now = monotonic_ns();
    const bool end_seen = events_.plant_stopped || g_stop_requested;
    if (write_failures_.empty() && !ingest_.log_error().empty()) write_failed(ingest_.log_error());
    if (end.over(now, end_seen)) break;
    if (now < next_status) continue;
    next_status = monitor::next_status_due(next_status, now, 1'000'000'000);
    // The spectrum of the last second of following: published for lcm-spy and any live view, and
    // its largest peaks on the status line.
    const int64_t window = monitor::status_window_samples(spec_.sample_time_s);
    const std::string peaks = monitor::publish_pes_spectrum(
        bus_, builder_.recent_following_pes(window), spec_.sample_time_s,
        builder_.last_position_seq(), info_.output_unit);
    if (options_.quiet) continue;
    spdlog::info(
        "{}", monitor::status_line(builder_, info_, spec_.sample_time_s, last_seq_status, peaks));
    last_seq_status = builder_.last_position_seq();
  }
}

int LiveMonitor::finish(const plant::PlantModel* plant_model) {
  nlohmann::json intake_json = nullptr;
  if (intake_) {
    intake_->stop();
    drain_intake();
    intake_json = transport::intake_report_json(*intake_);
    // Before the summary's work: the launcher puts it in summary.json's cpu.monitor.
    publish_event(bus_, kMonitor, "monitor", "cpu_in_run", intake_->cpu_in_run().to_json_text());
  }
  ingest_.close_log();  // the log is complete before the summary's work starts (launch waits, then
                        // kills)
  if (write_failures_.empty() && !ingest_.log_error().empty()) write_failed(ingest_.log_error());
  const monitor::Trace trace = builder_.finish();
  const auto seeks = monitor::seeks_from_trace(trace, spec_.initial_position);
  monitor::Summary summary = monitor::summarize(trace, seeks, builder_.timing(), info_);
  monitor::add_message_counts(summary, builder_);
  summary.events = events_.to_json();
  monitor::add_safety(summary, events_.safety);
  monitor::add_completeness(summary, builder_,
                            {.plant_stopped = events_.plant_stopped, .source = "the run"});
  if (!intake_json.is_null()) summary.monitor_intake = intake_json;
  // An incomplete log fails the run by name; the trace and the summary are written after it, so
  // their own failures reach the launcher as events only.
  summary.log_write_error = monitor::Nullable<std::string>();
  if (!ingest_.log_error().empty()) {
    summary.log_write_error =
        write_failures_.front();  // the log's, with the folder as the user named it
    summary.fail(write_failures_.front());
  }
  const std::string& out_dir = outputs_.out_dir;
  if (!attempt([&] { monitor::write_summary(out_dir + "/summary.json", summary); }))
    // The verdict's core goes to the launcher instead (a "summary_unwritten" event), so that the
    // run's verdict still has its measurements, the write gate and the plant's safety report.
    publish_event(bus_, kMonitor, "monitor", "summary_unwritten",
                  monitor::summary_core(nlohmann::json(summary)).dump());
  attempt([&] { scenario::write_trace_csv(out_dir + "/trace.csv", trace); });
  if (options_.plots)
    attempt([&] {
      for (const auto& f : scenario::write_run_plots(out_dir, trace, seeks, info_, plant_model))
        if (!options_.quiet) spdlog::info("wrote {}", f);
    });
  if (!write_failures_.empty()) return 1;
  if (!options_.quiet) spdlog::info("wrote {}/summary.json", out_dir);
  return 0;
}

}  // namespace hddservo
