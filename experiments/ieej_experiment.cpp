#include "experiments/ieej_experiment.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "common/plot.hpp"
#include "common/progress.hpp"
#include "common/rng.hpp"
#include "experiments/ieej_batch.hpp"
#include "monitor/pes_metrics.hpp"
#include "monitor/pes_plots.hpp"
#include "plant/ieej_model.hpp"
#include "scenario/run.hpp"

namespace hddservo::experiments {
using namespace hddservo::scenario;
namespace {

constexpr int kSectors = 220;    // servo sectors per revolution (hdd_plantparam_v1.m)
constexpr double kDropS = 0.01;  // evperf.m: PES from 10 ms on
// evperf.m's plotting ranges for the example controller's 30 cases [% TP].
constexpr double kNrpeAxis[2] = {7.0, 10.0};
constexpr double kRpeppAxis[2] = {10.0, 14.0};
// A PES 3-sigma beyond one track pitch: the loop does not hold the track (in practice it diverged).
constexpr double kOffTrackPct = 100.0;
const char* const kLoopGainName[3] = {"loop gain 1", "loop gain +10 %", "loop gain -10 %"};

// Controllers scored: the benchmark's example first, then every law in config/controllers that
// tracks on ieej_v1 (its Tustin-notch variant, SMC, FSSMC with the fixed and the identified peak,
// the 2-DOF law's follower). Each with the reason it is in the table.
struct ControllerEntry {
  const char* file;
  const char* what;
  // The 2-DOF law's file is tuned on the seek-mode plant, whose rigid body gives the design its
  // acceleration constant; on the track-following plant (90 Hz spring) it is given: Kp of the
  // nominal plant.
  bool give_acceleration_constant = false;
};
const ControllerEntry kControllers[] = {
    {"ieej_baseline", "benchmark example (followdemo.m: PID + its 4 notches)"},
    {"ieej_follower", "follower designed on the benchmark's NRRO models (servo design-follower)"},
    {"ieej_baseline_tustin", "example compensator + our Tustin notches"},
    {"smc", "discrete SMC (Zheng, Chen & Tomizuka)"},
    {"fssmc", "FSSMC, peak at 1200 Hz (audio set 1)"},
    {"fssmc_adaptive", "FSSMC, peak identified online"},
    {"two_dof_ieej", "2-DOF law's follower (LQR + Kalman)", true},
};

ScenarioSpec case_spec(const std::string& scenario_path, const Config& controller, int c,
                       const IeejRunOptions& o) {
  Overrides ov;
  ov.duration_s = o.duration_s;
  ov.seed = o.seed;
  ov.variation_case = c;
  ScenarioSpec spec = load_scenario(scenario_path, ov);
  spec.controller_config = controller;
  if (o.rro_phases) {
    if (!spec.disturbances || !spec.disturbances->has("rro"))
      throw std::invalid_argument(
          scenario_path + ": rro phases asked for, but the scenario has no disturbances.rro");
    YAML::Node node = YAML::Clone(spec.disturbances->node());
    node["rro"]["phases_rad"] = *o.rro_phases;
    spec.disturbances = Config(node, spec.disturbances->file(), spec.disturbances->path());
  }
  return spec;
}

double pct(const nlohmann::json& pes, const char* key) {
  if (!pes.contains(key) || !pes[key].is_number()) return std::numeric_limits<double>::quiet_NaN();
  return pes[key].get<double>();
}

std::string fixed(double v, int digits = 2) {
  if (!std::isfinite(v)) return "diverged";
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

std::string case_name(int c, int version) {
  return plant::ieej_benchmark_label(c, version) + "; case " + std::to_string(c);
}

nlohmann::json score_json(const IeejScore& s) {
  auto num = [](double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
  };
  return {{"nrpe_3sigma_pct_tp", num(s.nrpe_3sigma)},
          {"rpe_pp_pct_tp", num(s.rpe_pp)},
          {"total_3sigma_pct_tp", num(s.total_3sigma)},
          {"finite", s.finite}};
}

// evperf.m's summary figures: NRPE 3-sigma and RPEpp against the model number, one line per loop
// gain.
void write_cases_plot(const std::string& path, const IeejLawScores& s) {
  std::vector<Series> nrpe, rpe;
  for (int g = 0; g < 3; ++g) {
    Series a{kLoopGainName[g], {}, {}}, b{kLoopGainName[g], {}, {}};
    for (int m = 1; m <= plant::ieej_model_count(s.version); ++m) {
      const IeejScore& x =
          s.cases[static_cast<size_t>(plant::ieej_case_number(m, g, s.version) - 1)];
      a.x.push_back(m), a.y.push_back(x.nrpe_3sigma);
      b.x.push_back(m), b.y.push_back(x.rpe_pp);
    }
    nrpe.push_back(a);
    rpe.push_back(b);
  }
  write_svg_panels(path,
                   s.controller + " on ieej_v" + std::to_string(s.version) + ": the benchmark's " +
                       std::to_string(s.cases.size()) + " cases (evperf.m)",
                   {{"Non-repeatable position error (NRPE)", "model number", "NRPE 3 sigma [% TP]",
                     false, false, nrpe},
                    {"Repeatable position error peak-to-peak (RPEpp)", "model number",
                     "RPEpp [% TP]", false, false, rpe}});
}

// Scores every controller of kControllers on the scenario's plant (Ver. `version`), prints the
// table and fills `rows`; the example's and the Tustin baseline's nominal PES go to `example_pes` /
// `tustin_pes`.
std::vector<IeejLawScores> score_table(const std::string& repo, const std::string& out,
                                       const std::string& scenario, int version,
                                       const IeejRunOptions& o, const ScenarioSpec& nominal,
                                       std::ostream& log, nlohmann::json& rows_out,
                                       std::vector<double>* example_pes,
                                       std::vector<double>* tustin_pes) {
  std::vector<IeejLawScores> laws;
  const int n_cases = plant::ieej_variation_count(version);
  Progress progress("IEEJ ieej_v" + std::to_string(version) + " laws x cases",
                    static_cast<int64_t>(std::size(kControllers)) * n_cases);
  int64_t scored = 0;
  for (const ControllerEntry& e : kControllers) {
    const std::string path = repo + "/config/controllers/" + e.file + ".yaml";
    Config controller = Config::load_file(path);
    if (e.give_acceleration_constant) {
      YAML::Node node = YAML::Clone(controller.node());
      node["acceleration_constant"] =
          plant::load_ieej_v1(nominal.plant_config).acceleration_constant();
      controller = Config(node, controller.file(), controller.path());
    }
    IeejLawScores s;
    s.controller = e.file;
    s.law = controller.string("law");
    s.version = version;
    // Every case on the fast path (experiments/ieej_batch.hpp): the 30 (54) cases of an
    // ieej_baseline-law controller as one batch, any other law case by case through its nodes; case
    // 1's PES kept for the plots.
    std::vector<int> all;
    for (int c = 1; c <= plant::ieej_variation_count(version); ++c) all.push_back(c);
    std::vector<double>* pes = nullptr;
    if (std::string(e.file) == "ieej_baseline") pes = example_pes;
    if (std::string(e.file) == "ieej_baseline_tustin") pes = tustin_pes;
    if (pes != nullptr) {
      s.cases =
          score_ieej_cases_fast(scenario, controller, {1}, o, pes);  // one lane, its trace kept
      const std::vector<IeejScore> rest = score_ieej_cases_fast(
          scenario, controller, std::vector<int>(all.begin() + 1, all.end()), o);
      s.cases.insert(s.cases.end(), rest.begin(), rest.end());
    } else {
      s.cases = score_ieej_cases_fast(scenario, controller, all, o);
    }
    scored += static_cast<int64_t>(all.size());
    progress.update(scored, std::string(e.file) + ": " + std::to_string(all.size()) + " cases");
    summarize_ieej_cases(s);
    if (std::string(e.file) == "ieej_baseline") {
      // evperf.m's own printout, in its order (loop gains outer, models inner).
      log << "Benchmark example (followdemo.m) on ieej_v" << version << ", evperf.m's printout:\n";
      for (int g = 0; g < 3; ++g)
        for (int m = 1; m <= plant::ieej_model_count(version); ++m) {
          const int c = plant::ieej_case_number(m, g, version);
          const IeejScore& x = s.cases[static_cast<size_t>(c - 1)];
          char line[160];
          std::snprintf(
              line, sizeof line,
              "Model No.%d, loopgain = %4.2f : NRPE 3sigma = %f, RPEpp = %f   (our case %d)\n", m,
              g == 0   ? 1.0
              : g == 1 ? 1.1
                       : 0.9,
              x.nrpe_3sigma, x.rpe_pp, c);
          log << line;
        }
      log << "\n";
    }
    laws.push_back(s);
  }
  progress.finish();

  // The score table (README's IEEJ section is this output).
  log << "ieej_v" << version << " (" << plant::ieej_variation_count(version)
      << " cases):\n\n| controller | NRPE 3σ mean | NRPE 3σ worst | RPEpp mean | RPEpp worst | "
         "total 3σ mean | total 3σ worst |\n"
      << "|---|---|---|---|---|---|---|\n";
  nlohmann::json rows = nlohmann::json::array();
  for (size_t i = 0; i < laws.size(); ++i) {
    const IeejLawScores& s = laws[i];
    auto worst = [&](double v, int c) { return fixed(v) + " (" + case_name(c, version) + ")"; };
    if (s.diverged > 0) {
      // Mean and worst are undefined; say how many cases lost the track and name the first.
      int first = 0;
      for (size_t k = 0; k < s.cases.size() && first == 0; ++k)
        if (!s.cases[k].finite) first = static_cast<int>(k) + 1;
      const std::string lost = std::to_string(s.diverged) + " of " +
                               std::to_string(s.cases.size()) +
                               " cases diverge (3σ > 1 track), first " + case_name(first, version);
      log << "| `" << s.controller << "`: " << kControllers[i].what << " | " << lost
          << " | | | | | |\n";
    } else {
      log << "| `" << s.controller << "`: " << kControllers[i].what << " | "
          << fixed(s.mean.nrpe_3sigma) << " | " << worst(s.worst.nrpe_3sigma, s.worst_nrpe_case)
          << " | " << fixed(s.mean.rpe_pp) << " | " << worst(s.worst.rpe_pp, s.worst_rpe_pp_case)
          << " | " << fixed(s.mean.total_3sigma) << " | "
          << worst(s.worst.total_3sigma, s.worst_total_case) << " |\n";
    }
    nlohmann::json cases = nlohmann::json::array();
    for (size_t k = 0; k < s.cases.size(); ++k) {
      const int c = static_cast<int>(k) + 1;
      const plant::IeejBenchmarkCase b = plant::ieej_benchmark_case(c, version);
      nlohmann::json row = score_json(s.cases[k]);
      row["case"] = c;
      row["model"] = b.model;
      row["loop_gain"] = b.loop_gain_index == 0 ? 1.0 : b.loop_gain_index == 1 ? 1.1 : 0.9;
      row["benchmark_label"] = plant::ieej_benchmark_label(c, version);
      cases.push_back(row);
    }
    auto worst_json = [&](double v, int c) {
      return nlohmann::json{
          {"value", std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr)},
          {"case", c},
          {"benchmark_label", plant::ieej_benchmark_label(c, version)}};
    };
    rows.push_back(
        {{"controller", s.controller},
         {"law", s.law},
         {"what", kControllers[i].what},
         {"diverged_cases", s.diverged},
         {"mean", score_json(s.mean)},
         {"worst",
          {{"nrpe_3sigma_pct_tp", worst_json(s.worst.nrpe_3sigma, s.worst_nrpe_case)},
           {"rpe_pp_pct_tp", worst_json(s.worst.rpe_pp, s.worst_rpe_pp_case)},
           {"total_3sigma_pct_tp", worst_json(s.worst.total_3sigma, s.worst_total_case)}}},
         {"cases", cases}});
    write_cases_plot(out + "/ieej_v" + std::to_string(version) + "_cases_" + s.controller + ".svg",
                     s);
  }
  log << "(% of track pitch over the " << plant::ieej_variation_count(version)
      << " cases; worst case named as the benchmark names it, with our case number)\n\n";
  // The designed follower beside the example, case by case (the follower's claim is every case, not
  // the mean).
  const auto find_law = [&](const char* name) -> const IeejLawScores* {
    for (const IeejLawScores& s : laws)
      if (s.controller == name) return &s;
    return nullptr;
  };
  if (const IeejLawScores* ex = find_law("ieej_baseline"), *fo = find_law("ieej_follower");
      ex != nullptr && fo != nullptr) {
    log << "ieej_v" << version << ", case by case, example -> ieej_follower [% TP]:\n\n"
        << "| case | benchmark label | NRPE 3σ | RPEpp | total 3σ |\n|---|---|---|---|---|\n";
    int better = 0;
    for (size_t k = 0; k < ex->cases.size(); ++k) {
      const IeejScore &a = ex->cases[k], &b = fo->cases[k];
      if (b.finite && a.finite && b.nrpe_3sigma < a.nrpe_3sigma) ++better;
      log << "| " << k + 1 << " | " << plant::ieej_benchmark_label(static_cast<int>(k) + 1, version)
          << " | " << fixed(a.nrpe_3sigma) << " -> " << fixed(b.nrpe_3sigma) << " | "
          << fixed(a.rpe_pp) << " -> " << fixed(b.rpe_pp) << " | " << fixed(a.total_3sigma)
          << " -> " << fixed(b.total_3sigma) << " |\n";
    }
    log << "(ieej_follower's NRPE 3σ below the example's on " << better << " of "
        << ex->cases.size() << " cases)\n\n";
  }
  rows_out = rows;
  return laws;
}

}  // namespace

IeejScore score_ieej_case(const std::string& scenario_path, const Config& controller, int c,
                          const IeejRunOptions& o, std::vector<double>* pes) {
  const ScenarioSpec spec = case_spec(scenario_path, controller, c, o);
  const SimResult r = simulate(spec);
  const nlohmann::json p = r.summary.pes.value();
  IeejScore s;
  s.nrpe_3sigma = pct(p, "nrpe_3sigma_pct_tp");
  s.rpe_pp = pct(p, "rpe_pp_pct_tp");
  s.total_3sigma = pct(p, "total_3sigma_pct_tp");
  s.finite = std::isfinite(s.nrpe_3sigma) && std::isfinite(s.rpe_pp) &&
             std::isfinite(s.total_3sigma) && s.total_3sigma <= kOffTrackPct;
  if (pes != nullptr && p.contains("benchmark")) {
    // The samples the metrics were taken on: from the first whole revolution of the following
    // window.
    const auto first = p["benchmark"]["first_sample"].get<size_t>();
    pes->clear();
    for (size_t k = first; k < r.trace.size(); ++k)
      pes->push_back(r.trace.measured[k] - r.trace.target[k]);
  }
  return s;
}

std::vector<IeejScore> score_ieej_cases_fast(const std::string& scenario_path,
                                             const Config& controller,
                                             const std::vector<int>& cases, const IeejRunOptions& o,
                                             std::vector<double>* pes) {
  const ScenarioSpec spec = case_spec(scenario_path, controller, 0, o);
  const IeejBatch batch(spec, cases);
  const DisturbanceRecord d =
      batch.record();  // one record for every case, as the benchmark runs them
  const BatchResult r = batch.run(d, {.keep_measured = pes != nullptr, .threads = o.threads});
  std::vector<IeejScore> scores;
  for (const monitor::PesMetrics& m : r.metrics) {
    IeejScore s;
    s.nrpe_3sigma = m.nrpe_3sigma_pct_tp;
    s.rpe_pp = m.rpe_pp_pct_tp;
    s.total_3sigma = m.total_3sigma_pct_tp;
    s.finite = std::isfinite(s.nrpe_3sigma) && std::isfinite(s.rpe_pp) &&
               std::isfinite(s.total_3sigma) && s.total_3sigma <= kOffTrackPct;
    scores.push_back(s);
  }
  if (pes != nullptr)
    *pes = r.measured.front();  // PES = y - 0 from sample 0 (score_ieej_case's window)
  return scores;
}

void summarize_ieej_cases(IeejLawScores& s) {
  s.diverged = 0;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  IeejScore mean, worst;
  worst.nrpe_3sigma = worst.rpe_pp = worst.total_3sigma = -std::numeric_limits<double>::infinity();
  const double n = static_cast<double>(s.cases.size());
  for (size_t i = 0; i < s.cases.size(); ++i) {
    const IeejScore& x = s.cases[i];
    const int c = static_cast<int>(i) + 1;
    // A diverged case is the worst case, and makes the mean undefined.
    auto take = [&](double v, double& m, double& w, int& wc) {
      const double val = x.finite && std::isfinite(v) ? v : std::numeric_limits<double>::infinity();
      m += val / n;
      if (val > w) w = val, wc = c;
    };
    take(x.nrpe_3sigma, mean.nrpe_3sigma, worst.nrpe_3sigma, s.worst_nrpe_case);
    take(x.rpe_pp, mean.rpe_pp, worst.rpe_pp, s.worst_rpe_pp_case);
    take(x.total_3sigma, mean.total_3sigma, worst.total_3sigma, s.worst_total_case);
    mean.finite = mean.finite && x.finite;
    if (!x.finite) ++s.diverged;
  }
  if (!mean.finite) mean.nrpe_3sigma = mean.rpe_pp = mean.total_3sigma = nan;
  worst.finite = mean.finite;
  s.mean = mean;
  s.worst = worst;
}

IeejLawScores score_ieej_law(const std::string& scenario_path, const std::string& controller_path,
                             const IeejRunOptions& o) {
  const Config controller = Config::load_file(controller_path);
  IeejLawScores s;
  s.controller = std::filesystem::path(controller_path).stem().string();
  s.law = controller.string("law");
  s.version = plant::load_ieej_v1(load_scenario(scenario_path).plant_config).benchmark_version;
  for (int c = 1; c <= plant::ieej_variation_count(s.version); ++c)
    s.cases.push_back(score_ieej_case(scenario_path, controller, c, o));
  summarize_ieej_cases(s);
  return s;
}

nlohmann::json run_ieej_experiment(const std::string& repo, const std::string& out,
                                   std::ostream& log, const IeejExperimentOptions& options) {
  std::filesystem::create_directories(out);
  const std::string scenario = repo + "/config/scenarios/ieej_follow.yaml";
  IeejRunOptions o;
  o.duration_s = options.duration_s;
  o.threads = options.threads;
  const ScenarioSpec nominal = load_scenario(scenario, Overrides{.duration_s = options.duration_s});
  const double ts = nominal.sample_time_s;
  nlohmann::json j;
  j["benchmark"] = "IEEJ NSS HDD benchmark Ver.1 (example1/evperf.m scoring)";
  j["scenario"] = scenario;
  j["samples_per_case"] = nominal.samples();
  log << "IEEJ NSS HDD benchmark Ver.1, scored as example1/evperf.m scores it: "
      << nominal.samples() << " samples per case (PES from 10 ms on, whole revolutions of "
      << kSectors << " sectors), seed " << nominal.seed
      << ", RRO = harmonics at phases 0 + the written-in sequence (SetRRO.m).\n\n";

  std::vector<double> example_pes, tustin_pes;
  const std::vector<IeejLawScores> laws = score_table(repo, out, scenario, 1, o, nominal, log,
                                                      j["controllers"], &example_pes, &tustin_pes);

  // The example against evperf.m's plotting ranges.
  const IeejLawScores& ex = laws.front();
  double nrpe_lo = 1e300, nrpe_hi = -1e300, rpe_lo = 1e300, rpe_hi = -1e300;
  for (const IeejScore& x : ex.cases) {
    nrpe_lo = std::min(nrpe_lo, x.nrpe_3sigma), nrpe_hi = std::max(nrpe_hi, x.nrpe_3sigma);
    rpe_lo = std::min(rpe_lo, x.rpe_pp), rpe_hi = std::max(rpe_hi, x.rpe_pp);
  }
  const bool nrpe_inside = nrpe_lo >= kNrpeAxis[0] && nrpe_hi <= kNrpeAxis[1];
  const bool rpe_inside = rpe_lo >= kRpeppAxis[0] && rpe_hi <= kRpeppAxis[1];
  log << "Example controller over the 30 cases: NRPE 3σ " << fixed(nrpe_lo) << " .. "
      << fixed(nrpe_hi) << " %TP (evperf.m plots 7-10: " << (nrpe_inside ? "inside" : "OUTSIDE")
      << "), RPEpp " << fixed(rpe_lo) << " .. " << fixed(rpe_hi)
      << " %TP (evperf.m plots 10-14: " << (rpe_inside ? "inside" : "OUTSIDE") << ")\n";
  j["example_in_published_ranges"] = {{"nrpe_3sigma_range", {nrpe_lo, nrpe_hi}},
                                      {"nrpe_axis", {kNrpeAxis[0], kNrpeAxis[1]}},
                                      {"nrpe_inside", nrpe_inside},
                                      {"rpe_pp_range", {rpe_lo, rpe_hi}},
                                      {"rpe_pp_axis", {kRpeppAxis[0], kRpeppAxis[1]}},
                                      {"rpe_pp_inside", rpe_inside}};

  // Spread over RRO phases: the benchmark draws them uniformly on [0, 2 pi) (SetRRO.m); nominal
  // case.
  if (options.phase_sets > 0) {
    const Config example = Config::load_file(repo + "/config/controllers/ieej_baseline.yaml");
    Rng rng(20261215);
    std::vector<double> rpe, nrpe;
    nlohmann::json sets = nlohmann::json::array();
    for (int i = 0; i < options.phase_sets; ++i) {
      IeejRunOptions po = o;
      po.rro_phases = std::vector<double>{2 * std::numbers::pi * rng.uniform(),
                                          2 * std::numbers::pi * rng.uniform(),
                                          2 * std::numbers::pi * rng.uniform()};
      const IeejScore x = score_ieej_cases_fast(scenario, example, {1}, po).front();
      rpe.push_back(x.rpe_pp);
      nrpe.push_back(x.nrpe_3sigma);
      sets.push_back({{"phases_rad", *po.rro_phases}, {"score", score_json(x)}});
    }
    const auto [rlo, rhi] = std::minmax_element(rpe.begin(), rpe.end());
    const auto [nlo, nhi] = std::minmax_element(nrpe.begin(), nrpe.end());
    double rmean = 0.0;
    for (double v : rpe) rmean += v / static_cast<double>(rpe.size());
    const IeejScore& fixed0 = ex.cases[0];
    log << "RRO phase spread (example, Model 1 loop gain 1, " << options.phase_sets
        << " phase sets uniform on [0, 2 pi)): RPEpp " << fixed(*rlo) << " .. " << fixed(*rhi)
        << " %TP (mean " << fixed(rmean) << "; phases 0: " << fixed(fixed0.rpe_pp) << "), NRPE 3σ "
        << fixed(*nlo, 3) << " .. " << fixed(*nhi, 3)
        << " %TP (phases 0: " << fixed(fixed0.nrpe_3sigma, 3) << ")\n";
    j["rro_phase_spread"] = {{"case", 1},
                             {"sets", sets},
                             {"rpe_pp_min", *rlo},
                             {"rpe_pp_max", *rhi},
                             {"rpe_pp_mean", rmean},
                             {"nrpe_3sigma_min", *nlo},
                             {"nrpe_3sigma_max", *nhi}};
  }

  // RPE over one revolution and the PES spectrum with its cumulative 3-sigma (nominal case).
  std::vector<std::string> figures;
  if (!example_pes.empty()) {
    const std::vector<double> rpe_ex = monitor::repeatable_pes(example_pes, ts, kSectors, kDropS);
    std::vector<Series> series{{"followdemo.m example", {}, {}}};
    for (size_t n = 0; n < rpe_ex.size(); ++n)
      series[0].x.push_back(static_cast<double>(n)), series[0].y.push_back(100 * rpe_ex[n]);
    if (!tustin_pes.empty()) {
      const std::vector<double> rpe_t = monitor::repeatable_pes(tustin_pes, ts, kSectors, kDropS);
      series.push_back({"Tustin-notch baseline", {}, {}});
      for (size_t n = 0; n < rpe_t.size(); ++n)
        series[1].x.push_back(static_cast<double>(n)), series[1].y.push_back(100 * rpe_t[n]);
    }
    const std::string rpe_path = out + "/ieej_rpe_revolution.svg";
    write_svg_plot(rpe_path, {"RPE over one revolution (Model 1, loop gain 1)", "sector",
                              "RPE [% TP]", false, false, series});
    figures.push_back(rpe_path);
    for (const auto& f : monitor::write_pes_plots(out, "ieej_example", example_pes, ts, "track"))
      figures.push_back(f);
    for (size_t i = 0; i < laws.size(); ++i)
      figures.push_back(out + "/ieej_v1_cases_" + laws[i].controller + ".svg");
  }
  // Ver.2 of the plant (hdd_plantparam_v2.m), the same controllers and disturbances, its 54 cases.
  if (options.plant_v2) {
    log << "\n";
    const std::string scenario_v2 = repo + "/config/scenarios/ieej_v2_follow.yaml";
    const ScenarioSpec nominal_v2 =
        load_scenario(scenario_v2, Overrides{.duration_s = options.duration_s});
    const std::vector<IeejLawScores> v2 =
        score_table(repo, out, scenario_v2, 2, o, nominal_v2, log, j["ieej_v2"]["controllers"],
                    nullptr, nullptr);
    for (const IeejLawScores& s : v2)
      figures.push_back(out + "/ieej_v2_cases_" + s.controller + ".svg");
  }
  j["figures"] = figures;
  const std::string json_path = out + "/reproduce_ieej.json";
  std::ofstream(json_path) << j.dump(2) << "\n";
  log << "\nwrote " << json_path;
  for (const auto& f : figures) log << "\nwrote " << f;
  log << "\n";
  return j;
}

}  // namespace hddservo::experiments
