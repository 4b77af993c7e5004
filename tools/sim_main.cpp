// hddservo_sim: `servo sim SCENARIO.yaml [--out DIR] [--cases all|N] [--plots]
// [--controller-misses-from SUMMARY]` -- the scenario offline, in lockstep, as fast as the machine
// allows; writes DIR/summary.json (the schema of a real-time run) and DIR/trace.csv.
// --controller-misses-from replays a launch's controller misses from the record beside its summary
// (scenario/controller_misses.hpp), so the live run is the offline one bit for bit. With
// --cases it runs the IEEJ benchmark's plant variations (plant_overrides.variation_case) and adds
// `cases` (one row each), `cases_mean` and `cases_worst` to the summary. --controller runs the
// scenario with another law file in place of the one it names (a design study: the same plant,
// profile, disturbances and seed under two laws).
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>

#include "common/log.hpp"
#include "common/progress.hpp"
#include "experiments/ieej_cases.hpp"
#include "plant/ieej_model.hpp"
#include "report/report.hpp"
#include "scenario/run.hpp"

int main(int argc, char** argv) {
  using namespace hddservo;
  CLI::App app{"Run a scenario offline in lockstep (same libraries as the real-time trio)"};
  std::string scenario_path, out_dir = "out/sim", cases;
  std::optional<double> duration;
  std::optional<uint64_t> seed;
  bool plots = false, csv = true, report = true;
  app.add_option("scenario", scenario_path, "scenario YAML")->required();
  app.add_option("--out", out_dir, "output folder");
  app.add_option("--duration", duration, "override duration_s [s]")->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "override the scenario seed");
  app.add_option("--cases", cases, "IEEJ plant variations: all (1..30) or one case number");
  bool reference_path = false;
  app.add_flag("--reference-path", reference_path,
               "--cases: run every case through the nodes in lockstep (the reference) instead of "
               "the fast IEEJ simulator");
  int threads = 1;
  app.add_option("--threads", threads,
                 "--cases: threads for a law the fast simulator runs case by case")
      ->check(CLI::Range(1, 64));
  app.add_flag("--plots", plots, "write SVG plots of the run");
  std::string controller_path;
  app.add_option("--controller", controller_path,
                 "a controller YAML to run in place of the scenario's");
  std::string misses_from;
  app.add_option("--controller-misses-from", misses_from,
                 "a launch's summary.json: replay its controller's misses (the record beside it, "
                 "controller_misses.*.json), so the loop meets the same late answers offline");
  app.add_flag("!--no-csv", csv, "do not write trace.csv");
  app.add_flag("!--no-report", report, "do not write report.html");
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "log level")->check(CLI::IsMember(log::level_names()));
  CLI11_PARSE(app, argc, argv);
  log::setup("sim", log_level);
  try {
    scenario::Overrides o;
    o.duration_s = duration;
    o.seed = seed;
    scenario::ScenarioSpec spec = scenario::load_scenario(scenario_path, o);
    if (!controller_path.empty()) spec.controller_config = Config::load_file(controller_path);
    // The record is read and checked (read_controller_misses) before anything is written.
    if (!misses_from.empty() && !cases.empty())
      throw std::invalid_argument(
          "--controller-misses-from: expected no --cases (a launch ran one plant)");
    std::optional<scenario::ControllerMissRecord> misses;
    if (!misses_from.empty()) misses = scenario::read_controller_misses(misses_from, spec);
    std::filesystem::create_directories(out_dir);
    scenario::write_run_record(out_dir, spec);
    scenario::SimResult r = scenario::simulate(spec, misses ? &*misses : nullptr);
    if (csv) scenario::write_trace_csv(out_dir + "/trace.csv", r.trace);
    if (plots) {
      const std::unique_ptr<plant::PlantModel> model = plant::make_plant_model(spec.plant_config);
      for (const auto& f : scenario::write_run_plots(
               out_dir, r.trace, r.seeks,
               scenario::run_info(spec, model->info(), scenario::law_name(spec), "sim"),
               model.get()))
        spdlog::info("wrote {}", f);
    }
    if (!cases.empty()) {
      std::vector<int> which;
      // ieej_v1 has 30 cases, ieej_v2 54.
      const int version = plant::ieej_benchmark_version(plant::plant_model_kind(spec.plant_config));
      const int n_cases = plant::ieej_variation_count(version);
      if (cases == "all") {
        for (int c = 1; c <= n_cases; ++c) which.push_back(c);
      } else {
        const int c = std::stoi(cases);
        if (c < 0 || c > n_cases)
          throw std::invalid_argument("--cases: expected all or 0.." + std::to_string(n_cases) +
                                      ", got " + cases);
        which.push_back(c);
      }
      // The fast simulator where the scenario allows it (experiments/ieej_cases.hpp: the same rows
      // as the reference path to 1e-9 relative); --reference-path runs every case through the
      // nodes.
      std::optional<Config> controller;
      if (!controller_path.empty()) controller = spec.controller_config;
      Progress progress("IEEJ plant variations", static_cast<int64_t>(which.size()));
      experiments::CasesOptions co;
      co.reference_path = reference_path;
      co.threads = threads;
      co.on_case = [&](int64_t done, const nlohmann::json& row) {
        progress.update(done, row.is_null() ? std::string("fast path")
                                            : fmt::format("case {}: PES 3-sigma {:.2f} % TP",
                                                          row["case"].get<int>(),
                                                          row.value("total_3sigma_pct_tp", 0.0)));
      };
      const experiments::CasesResult cr =
          experiments::run_cases(scenario_path, o, controller, which, co);
      progress.finish();
      if (!reference_path && cr.path == "reference")
        spdlog::info("--cases on the reference path: {}", cr.why_reference);
      if (cr.reference_reruns > 0)
        spdlog::info("--cases: {} failing case(s) re-run on the reference path",
                     cr.reference_reruns);
      // The rows through the summary record (monitor/summary_record.hpp): the keys are checked as
      // they are filed.
      r.summary.cases_path = cr.path;
      r.summary.cases =
          monitor::summary_detail::read_as<std::vector<monitor::CaseRow>>(cr.rows, "cases");
      r.summary.cases_mean =
          monitor::summary_detail::read_as<monitor::CaseScores>(cr.mean, "cases_mean");
      r.summary.cases_worst =
          monitor::summary_detail::read_as<monitor::CaseScores>(cr.worst, "cases_worst");
    }
    monitor::write_summary(out_dir + "/summary.json", r.summary);
    std::cout << r.summary.as_json().dump(2) << "\n";
    spdlog::info("wrote {}/summary.json", out_dir);
    if (report) spdlog::info("wrote {}", report::write_report(out_dir));
    return r.summary.passed() ? 0 : 3;
  } catch (const std::exception& e) {
    spdlog::error("servo sim: {}", e.what());
    return 2;
  }
}
