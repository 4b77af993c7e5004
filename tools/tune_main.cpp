// hddservo_tune: `servo tune LAW.yaml --param KEY[=LO:HI].. [--objective
// worst_nrpe|worst_rpepp|weighted:W1,W2]
// [--seed N] [--max-evals N] [--out TUNED.yaml] [--scenario SCENARIO.yaml]` -- tunes numbers of a
// law file on the IEEJ benchmark's plant variations (the fast simulator) under per-case margin
// constraints (experiments/law_tuning.hpp, docs/tuning.md). Writes TUNED.yaml (the law with the
// tuned values, its header saying how) and TUNED.json beside it (the scores and the margins per
// case, before and after).
#include <CLI/CLI.hpp>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "common/log.hpp"
#include "common/progress.hpp"
#include "experiments/law_tuning.hpp"
#include "monitor/summary.hpp"

int main(int argc, char** argv) {
  using namespace hddservo;
  CLI::App app{
      "Tune a law's numbers on the IEEJ plant variations (fast simulator, margin constraints)"};
  experiments::TuneOptions o;
  o.scenario_path = "config/scenarios/ieej_follow.yaml";
  o.margins_reference_law = "config/controllers/ieej_baseline.yaml";
  std::vector<std::string> params;
  std::string objective = "worst_nrpe", out_path, cases;
  std::optional<double> duration;
  bool no_margins = false;
  app.add_option("law", o.law_path, "law YAML")->required();
  app.add_option(
         "--param", params,
         "a dotted key of the law file, KEY or KEY=LO:HI (default bounds: the value +-50 %)")
      ->required();
  app.add_option("--objective", objective,
                 "worst_nrpe, worst_rpepp or weighted:W_NRPE,W_RPEPP (worst over the cases, % TP)");
  app.add_option("--seed", o.seed, "seed of NLopt's generator and of the starts after the first");
  app.add_option("--max-evals", o.max_evals, "evaluations per start")->check(CLI::PositiveNumber);
  app.add_option("--starts", o.starts, "starts: the law's own values, then uniform in the bounds")
      ->check(CLI::PositiveNumber);
  app.add_option("--method", o.method,
                 "cobyla (constraints as NLopt constraints) or bobyqa (as penalties)")
      ->check(CLI::IsMember({"cobyla", "bobyqa"}));
  app.add_option("--out", out_path,
                 "the tuned law (default: LAW_tuned.yaml beside LAW); its JSON goes beside it");
  app.add_option("--scenario", o.scenario_path, "the track-following scenario the cases run on");
  app.add_option("--duration", duration, "override the scenario's duration_s [s]")
      ->check(CLI::PositiveNumber);
  app.add_option("--cases", cases, "all (default) or a comma-separated list of variation cases");
  app.add_option("--margins-of", o.margins_reference_law,
                 "the law whose per-case margins bound the candidate's");
  app.add_flag("--no-margins", no_margins, "no margin constraints (the score alone)");
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "log level")->check(CLI::IsMember(log::level_names()));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;  // usage errors exit 2, as every config error
  }
  log::setup("tune", log_level);
  std::string command = "servo tune";
  for (int i = 1; i < argc; ++i) command += std::string(" ") + argv[i];
  try {
    for (const auto& p : params) o.params.push_back(experiments::parse_tune_param(p));
    o.objective = experiments::parse_tune_objective(objective);
    o.overrides.duration_s = duration;
    o.margin_constraints = !no_margins;
    if (!cases.empty() && cases != "all") {
      std::stringstream s(cases);
      for (std::string c; std::getline(s, c, ',');) {
        size_t used = 0;
        int v = -1;
        try {
          v = std::stoi(c, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used == 0 || used != c.size() || v < 0)
          throw std::invalid_argument("--cases: expected all or case numbers like 1,14,27, got '" +
                                      c + "'");
        o.cases.push_back(v);
      }
    }
    if (out_path.empty()) {
      std::filesystem::path p(o.law_path);
      out_path = (p.parent_path() / (p.stem().string() + "_tuned.yaml")).string();
    }
    const std::string json_path =
        (std::filesystem::path(out_path).replace_extension(".json")).string();
    const experiments::LawTuner tuner(o);  // every check before any work
    Progress progress("tuning " + std::filesystem::path(o.law_path).filename().string(),
                      static_cast<int64_t>(o.max_evals) * o.starts);
    const experiments::TuneResult r = tuner.tune([&](int done, int, double best) {
      progress.update(done, fmt::format("best {} {:.5g}", o.objective.text, best));
    });
    progress.finish();
    const std::string yaml = experiments::tuned_law_yaml(tuner, r, o, command);
    if (!std::filesystem::path(out_path).parent_path().empty())
      std::filesystem::create_directories(std::filesystem::path(out_path).parent_path());
    {
      std::ofstream f(out_path);
      f << yaml;
      if (!f) throw std::runtime_error(out_path + ": cannot write the tuned law");
    }
    monitor::write_json(json_path, experiments::tune_result_json(r, o, command));
    std::cout << fmt::format("{}: score {:.6g} -> {:.6g} ({} evaluations, {})\n", o.objective.text,
                             r.before.score, r.after.score, r.evaluations, r.stop_reason);
    for (const auto& p : r.params)
      std::cout << fmt::format("  {}: {} -> {}\n", p.key, p.before, p.after);
    std::cout << fmt::format(
        "  worst NRPE 3-sigma {:.6g} -> {:.6g} % TP, worst RPE p-p {:.6g} -> {:.6g} % TP\n",
        r.before.worst_nrpe, r.after.worst_nrpe, r.before.worst_rpepp, r.after.worst_rpepp);
    if (!r.after.margins.empty()) {
      auto worst = [](const std::vector<experiments::CaseMargins>& ms, auto get, bool smallest) {
        double w = smallest ? 1e300 : -1e300;
        for (const auto& m : ms) w = smallest ? std::min(w, get(m)) : std::max(w, get(m));
        return w;
      };
      auto pm = [](const experiments::CaseMargins& m) { return m.phase_margin_deg; };
      auto gm = [](const experiments::CaseMargins& m) { return m.gain_margin_db; };
      auto ps = [](const experiments::CaseMargins& m) { return m.peak_sensitivity_db; };
      std::cout << fmt::format(
          "  over the cases: min PM {:.4g} -> {:.4g} deg, min GM {:.4g} -> {:.4g} dB, max |S| "
          "{:.4g} -> {:.4g} dB\n",
          worst(r.before.margins, pm, true), worst(r.after.margins, pm, true),
          worst(r.before.margins, gm, true), worst(r.after.margins, gm, true),
          worst(r.before.margins, ps, false), worst(r.after.margins, ps, false));
    }
    spdlog::info("wrote {} and {}", out_path, json_path);
    return 0;
  } catch (const std::exception& e) {
    spdlog::error("servo tune: {}", e.what());
    return 2;
  }
}
