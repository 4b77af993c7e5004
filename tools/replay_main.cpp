// hddservo_replay: `servo replay LOG [--out DIR]` recomputes the monitor's summary from an LCM log,
// joining messages by their own sample indices (never by their order in the log).
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>

#include "common/launch_key.hpp"
#include "common/log.hpp"
#include "report/report.hpp"
#include "scenario/run.hpp"
#include "transport/monitor_ingest.hpp"

int main(int argc, char** argv) {
  using namespace hddservo;
  CLI::App app{"Recompute a run's summary from its LCM log"};
  std::string log_path, out_dir = "out/replay";
  app.add_option("log", log_path, "LCM log (run.lcmlog)")->required()->check(CLI::ExistingFile);
  app.add_option("--out", out_dir, "output folder");
  bool plots = false, report = true;
  app.add_flag("!--no-report", report, "do not write report.html");
  app.add_flag(
      "--plots", plots,
      "write SVG plots (trace, PES trace and spectrum; no Bode: a log has no plant model)");
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "log level")->check(CLI::IsMember(log::level_names()));
  CLI11_PARSE(app, argc, argv);
  log::setup("replay", log_level);
  try {
    const nlohmann::json info_json = monitor::find_run_info(log_path);
    monitor::RunInfo info = monitor::run_info_from_json(info_json);
    info.mode = "replay";
    monitor::TraceBuilder builder(info_json.at("sample_time_s").get<double>(),
                                  info_json.at("expected_samples").get<int64_t>());
    // The run's key (common/launch_key.hpp) from launch.key beside the log; without it the first
    // hot message's key is the run's.
    bool key_file = false;
    const uint64_t key =
        read_launch_key_file(std::filesystem::path(log_path).parent_path().string(), key_file);
    if (key_file) builder.expect_launch_key(key);
    const monitor::LogReplay r = monitor::replay_log(log_path, builder);
    const monitor::Trace trace = builder.finish();
    if (trace.size() == 0)
      throw std::runtime_error(log_path + ": the log holds no position samples");
    const auto seeks = monitor::seeks_from_trace(trace, info.initial_position);
    monitor::Summary summary = monitor::summarize(trace, seeks, builder.timing(), info);
    monitor::add_message_counts(summary, builder);
    monitor::RunEvents events;  // what the live monitor takes from the same events
    for (const auto& e : r.events) events.add(e);
    summary.events = events.to_json();
    // corrupt_bytes: bytes the reader skipped to resynchronise on the next whole event (at
    // corrupt_runs places); truncated_bytes: a last event cut off by the end of the file (the log
    // is then cut there).
    summary.log = monitor::LogSection{.path = log_path,
                                      .events = r.events_read,
                                      .other_channels = r.other_channels,
                                      .corrupt_bytes = r.corrupt_bytes,
                                      .corrupt_runs = r.corrupt_runs,
                                      .truncated_bytes = r.truncated_bytes};
    if (r.corrupt_bytes > 0)
      spdlog::warn(
          "servo replay: {}: {} corrupt bytes skipped at {} places (resynchronised on the next "
          "event)",
          log_path, r.corrupt_bytes, r.corrupt_runs);
    // A gap is reported (summary.json `gaps`, by channel and seq), never filled with zeros; a log
    // cut short (no plant stop, or short of the last sample) says so and fails.
    monitor::add_safety(summary, events.safety);
    monitor::add_completeness(
        summary, builder, {.plant_stopped = events.plant_stopped, .source = "the log " + log_path});
    std::filesystem::create_directories(out_dir);
    monitor::write_summary(out_dir + "/summary.json", summary);
    scenario::write_trace_csv(out_dir + "/trace.csv", trace);
    if (plots)
      for (const auto& f : scenario::write_run_plots(out_dir, trace, seeks, info, nullptr))
        spdlog::info("wrote {}", f);
    std::cout << summary.as_json().dump(2) << "\n";
    // The run's scenario.yaml and machine.json, when they sit next to the log, travel with the
    // replay.
    for (const char* f : {"scenario.yaml", "machine.json"}) {
      const auto from = std::filesystem::path(log_path).parent_path() / f,
                 to = std::filesystem::path(out_dir) / f;
      if (std::filesystem::exists(from) &&
          !std::filesystem::equivalent(from.parent_path(), to.parent_path()))
        std::filesystem::copy_file(from, to, std::filesystem::copy_options::overwrite_existing);
    }
    spdlog::info("wrote {}/summary.json", out_dir);
    if (report) spdlog::info("wrote {}", report::write_report(out_dir));
    if (!summary.passed()) {
      for (const auto& f : summary.failures) spdlog::error("servo replay: {}", f);
      return 1;
    }
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("servo replay: {}", e.what());
    return 2;
  }
}
