// Across the three papers, for `servo reproduce shim`: the scenario's seeks with PTOS and CNF (the
// CNF paper's laws, step reference: they plan the motion themselves) beside the 2-DOF law with the
// Shim & Morris profile, on the same plant (vcm_emf), and the design scans that picked
// config/controllers/ptos_vcm.yaml and cnf_vcm.yaml.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <map>
#include <sstream>

#include "common/progress.hpp"
#include "controller/law.hpp"
#include "experiments/shim_experiment.hpp"
#include "experiments/shim_steps.hpp"
#include "plant/disturbance.hpp"
#include "refgen/planners.hpp"

namespace hddservo::experiments {
using namespace hddservo::scenario;

namespace shim_steps {

// Settling, overshoot and peak input of each of the scenario's seeks in a trace, on the true head
// position (the measured one carries the sensor noise, whose rare 3-4 sigma samples over a long
// window would otherwise decide the "settling time"); a seek's window ends where the next one
// starts.
std::vector<monitor::SeekMetrics> per_seek_metrics(const ScenarioSpec& spec, const Trace& t) {
  std::vector<monitor::SeekMetrics> out;
  double from = spec.initial_position;
  for (size_t i = 0; i < spec.seeks.size(); ++i) {
    const int64_t start = spec.seeks[i].start_seq;
    const int64_t end =
        i + 1 < spec.seeks.size() ? spec.seeks[i + 1].start_seq : static_cast<int64_t>(t.size());
    const double to = spec.seeks[i].target;
    out.push_back(monitor::seek_metrics(t.true_position, t.applied_u, start, end, from, to,
                                        spec.settle_band, t.sample_time_s));
    from = to;
  }
  return out;
}

}  // namespace shim_steps

std::vector<monitor::SeekMetrics> run_step_law_seeks(const ScenarioSpec& spec,
                                                     const Config& law_config) {
  // A fresh plant (model, disturbances from the scenario's seed) per law, so every law sees the
  // same noise.
  auto model = plant::make_plant_model(spec.plant_config);
  const plant::PlantInfo info = model->info();
  auto law = controller::make_law(law_config, controller::LawContext(model->design_model()));
  plant::PlantEmulator emu(std::move(model),
                           plant::make_disturbances(spec.disturbances, info, spec.seed));
  const refgen::StepPlanner step;
  return shim_steps::per_seek_metrics(
      spec, run_lockstep(emu, *law, step, spec.initial_position, spec.seeks, spec.samples()));
}

AcrossScore score_across(const std::vector<monitor::SeekMetrics>& seeks) {
  AcrossScore s;
  s.all_settled = !seeks.empty();
  for (const auto& m : seeks) {
    s.all_settled = s.all_settled && m.settled;
    s.max_overshoot = std::max(s.max_overshoot, m.overshoot);
    s.worst_settle_s = std::max(s.worst_settle_s, m.settling_time_s);
    s.mean_settle_s += m.settling_time_s / static_cast<double>(seeks.size());
  }
  return s;
}

bool across_admissible(const AcrossScore& s, double band) {
  return s.all_settled && s.max_overshoot <= band;
}

bool across_better(const AcrossScore& a, const AcrossScore& b, double Ts) {
  if (a.worst_settle_s < b.worst_settle_s - 0.5 * Ts) return true;
  if (a.worst_settle_s > b.worst_settle_s + 0.5 * Ts) return false;
  return a.mean_settle_s < b.mean_settle_s;
}

namespace {

// YAML for a JSON patch of numbers and maps (the scan's overrides).
void apply_patch(YAML::Node node, const nlohmann::json& patch) {
  for (const auto& [key, value] : patch.items()) {
    if (value.is_object()) {
      if (!node[key] || !node[key].IsMap()) node[key] = YAML::Node(YAML::NodeType::Map);
      apply_patch(node[key], value);
    } else {
      node[key] = value.get<double>();
    }
  }
}

Config patched(const Config& base, const nlohmann::json& patch) {
  YAML::Node n = YAML::Clone(base.node());
  apply_patch(n, patch);
  return Config(n, base.file(), base.path());
}

AcrossScan run_scan(const ScenarioSpec& spec, const Config& base,
                    const std::vector<nlohmann::json>& grid) {
  AcrossScan scan;
  // A scan is hundreds of closed-loop seek runs (minutes): show it working, with its ETA.
  Progress progress(base.string("law", "law") + " design scan", static_cast<int64_t>(grid.size()));
  for (const auto& patch : grid) {
    AcrossCandidate c;
    c.design = patch;
    c.score = score_across(run_step_law_seeks(spec, patched(base, patch)));
    c.admissible = across_admissible(c.score, spec.settle_band);
    scan.candidates.push_back(c);
    const int i = static_cast<int>(scan.candidates.size()) - 1;
    if (c.admissible && (scan.pick < 0 || across_better(c.score, scan.candidates[scan.pick].score,
                                                        spec.sample_time_s)))
      scan.pick = i;
    progress.update(i + 1);
  }
  progress.finish();
  return scan;
}

// The estimator variants of the scan: poles dead-beat, the paper's 0.6 and between (eq. (47), L =
// (1 - p) / T), each without and with the coil's current lag tau = L / (Rc + Rs) modelled
// (velocity_estimator.hpp).
std::vector<nlohmann::json> estimator_variants(const ScenarioSpec& spec) {
  const Config& p = spec.plant_config;
  const double tau = p.number("inductance_h", 0.0, Range::non_negative()) /
                     (p.number("coil_resistance_ohm", 1.0, Range::positive()) +
                      p.number("sense_resistance_ohm", 0.0, Range::non_negative()));
  std::vector<nlohmann::json> out;
  for (double lag : {0.0, tau})
    for (double pole : {0.0, 0.3, 0.6}) out.push_back({{"pole", pole}, {"input_lag_s", lag}});
  return out;
}

}  // namespace

AcrossScan scan_ptos(const ScenarioSpec& spec, const Config& base) {
  std::vector<nlohmann::json> grid;
  for (double bw : {200.0, 300.0, 400.0, 500.0, 600.0, 800.0, 1000.0})
    for (double alpha : {0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 0.95})
      for (const auto& est : estimator_variants(spec))
        grid.push_back(
            {{"design", {{"bandwidth_hz", bw}, {"discount_factor", alpha}}}, {"estimator", est}});
  return run_scan(spec, base, grid);
}

AcrossScan scan_cnf(const ScenarioSpec& spec, const Config& base) {
  std::vector<nlohmann::json> grid;
  for (double fraction : {0.97, 1.0})
    for (double wn : {150.0, 200.0, 300.0, 400.0, 600.0, 800.0})
      for (double zeta : {0.3, 0.5, 0.7, 0.9, 0.95})
        for (double ratio : {0.5, 0.75, 1.0, 1.25})
          for (const auto& est : estimator_variants(spec))
            grid.push_back({{"design",
                             {{"input_fraction", fraction},
                              {"max_natural_freq_hz", wn},
                              {"damping", zeta},
                              {"slow_pole_ratio", ratio}}},
                            {"estimator", est}});
  return run_scan(spec, base, grid);
}

namespace {

// True when every entry of the patch equals the config's value (the configured design is the scan's
// pick).
bool config_matches(const Config& c, const nlohmann::json& patch) {
  for (const auto& [key, value] : patch.items()) {
    if (!c.has(key)) return false;
    if (value.is_object()) {
      if (!config_matches(c.at(key), value)) return false;
    } else if (std::abs(c.number(key) - value.get<double>()) >
               1e-12 * std::max(1.0, std::abs(value.get<double>()))) {
      return false;
    }
  }
  return true;
}

std::string ms_text(double s) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(2) << s * 1e3;
  return os.str();
}

// The scan as a grid over two design entries: one row per value of `row_key`, one column per value
// of `col_key` (in the scan's order); a cell holds the worst settling time [ms] of the best
// admissible design with those two values (over the other design entries and the estimator), "os"
// when every one that settles overshoots past the band, "--" when none settles every seek.
struct ScanGrid {
  std::vector<double> rows, cols;
  std::map<double, std::map<double, std::string>> cells;
};

ScanGrid scan_grid(const AcrossScan& scan, const std::string& row_key, const std::string& col_key) {
  ScanGrid g;
  std::map<double, std::map<double, double>> best;
  for (const AcrossCandidate& c : scan.candidates) {
    const double r = c.design.at("design").at(row_key).get<double>(),
                 k = c.design.at("design").at(col_key).get<double>();
    if (std::find(g.rows.begin(), g.rows.end(), r) == g.rows.end()) g.rows.push_back(r);
    if (std::find(g.cols.begin(), g.cols.end(), k) == g.cols.end()) g.cols.push_back(k);
    std::string& cell = g.cells[r][k];
    if (c.admissible) {
      if (!best[r].count(k) || c.score.worst_settle_s < best[r][k]) {
        best[r][k] = c.score.worst_settle_s;
        cell = ms_text(c.score.worst_settle_s);
      }
    } else if (!best[r].count(k) && (c.score.all_settled || cell.empty())) {
      cell = c.score.all_settled ? "os" : "--";
    }
  }
  return g;
}

void print_scan_grid(const std::string& name, const AcrossScan& scan, ScanGrid& g,
                     const std::string& row_key, const std::string& col_key, std::ostream& log) {
  const std::string corner = row_key + " \\ " + col_key;
  log << "  " << name << " design scan, " << scan.candidates.size()
      << " designs (estimator pole {0, 0.3, 0.6} x current"
      << " lag {0, L/R} included); cell: worst settle ms of the best admissible design, os: all "
         "overshoot > band,"
      << " --: none settles every seek\n  " << corner;
  for (double k : g.cols) log << std::setw(7) << k;
  log << "\n";
  for (double r : g.rows) {
    log << "  " << std::setw(static_cast<int>(corner.size())) << r;
    for (double k : g.cols) log << std::setw(7) << g.cells[r][k];
    log << "\n";
  }
}

// The scan's pick into `j` ("pick", "pick_is_configured": whether `law` already holds it), printed
// with its worst and mean settling time [ms] and max overshoot [track].
void report_pick(const AcrossScan& scan, const Config& law, nlohmann::json& j, std::ostream& log) {
  if (scan.pick >= 0) {
    const AcrossCandidate& p = scan.candidates[static_cast<size_t>(scan.pick)];
    const bool same = config_matches(law, p.design);
    j["pick"] = p.design;
    j["pick_is_configured"] = same;
    log << "  pick: " << p.design.dump() << ": worst " << ms_text(p.score.worst_settle_s)
        << " ms, mean " << ms_text(p.score.mean_settle_s) << " ms, max overshoot "
        << std::setprecision(3) << p.score.max_overshoot << " track"
        << (same ? " (the configured design)" : "  ** NOT the configured design **") << "\n";
  } else {
    j["pick"] = nullptr;
    j["pick_is_configured"] = false;
    log << "  pick: none admissible\n";
  }
}

// Compact print of a scan (scan_grid over `row_key` x `col_key`) and its pick. Returns the scan as
// JSON: the rule, every candidate with its score, and the pick.
nlohmann::json scan_report(const std::string& name, const AcrossScan& scan, const Config& law,
                           const ScenarioSpec& spec, const std::string& row_key,
                           const std::string& col_key, std::ostream& log) {
  std::ostringstream rule;
  rule << "admissible: every seek settles and overshoot <= the settle band (" << spec.settle_band
       << " track); pick: least worst settling time, ties within half a sample to the least mean";
  nlohmann::json j = {{"rule", rule.str()}, {"candidates", nlohmann::json::array()}};
  for (const AcrossCandidate& c : scan.candidates)
    j["candidates"].push_back({{"design", c.design},
                               {"admissible", c.admissible},
                               {"all_settled", c.score.all_settled},
                               {"max_overshoot_track", c.score.max_overshoot},
                               {"worst_settle_s", c.score.worst_settle_s},
                               {"mean_settle_s", c.score.mean_settle_s}});
  ScanGrid g = scan_grid(scan, row_key, col_key);
  print_scan_grid(name, scan, g, row_key, col_key, log);
  report_pick(scan, law, j, log);
  return j;
}

// The seeks of one step-reference law as JSON rows: seek length [track], settling time [s],
// settled, overshoot [track], peak |u| [V].
nlohmann::json step_law_rows(const ScenarioSpec& spec,
                             const std::vector<monitor::SeekMetrics>& ms) {
  nlohmann::json seeks = nlohmann::json::array();
  double f0 = spec.initial_position;
  for (size_t i = 0; i < ms.size(); ++i) {
    const monitor::SeekMetrics& m = ms[i];
    const double to = spec.seeks[i].target;
    seeks.push_back({{"seek_tracks", to - f0},
                     {"settling_time_s", m.settling_time_s},
                     {"settled", m.settled},
                     {"overshoot_track", m.overshoot},
                     {"peak_abs_u", m.peak_abs_u},
                     {"input_unit", "V"}});
    f0 = to;
  }
  return seeks;
}

// One law of the across-papers table ("ptos" or "cnf", from NAME_vcm.yaml in `controllers`): its
// row, and with `with_scan` its design scan printed and stored in scans[name]. A law that cannot
// run gets a null row with the reason.
nlohmann::json step_law_row(const std::string& name, const std::filesystem::path& controllers,
                            const ScenarioSpec& spec, bool with_scan, nlohmann::json& scans,
                            std::ostream& log) {
  const std::string file = (controllers / (name + "_vcm.yaml")).lexically_normal().string();
  nlohmann::json row = {{"law", name}, {"reference", "step"}, {"config", file}};
  try {
    const Config law = Config::load_file(file);
    row["seeks"] = step_law_rows(spec, run_step_law_seeks(spec, law));
    if (with_scan && name == "ptos")
      scans[name] = scan_report(name, scan_ptos(spec, law), law, spec, "bandwidth_hz",
                                "discount_factor", log);
    if (with_scan && name == "cnf")
      scans[name] =
          scan_report(name, scan_cnf(spec, law), law, spec, "max_natural_freq_hz", "damping", log);
  } catch (const std::exception& e) {
    row["seeks"] = nullptr;
    row["note"] = std::string("could not run: ") + e.what();
    log << name << ": could not run: " << e.what() << "\n";
  }
  return row;
}

// The table: settle ms / overshoot track per seek and law (* not settled within the window).
void print_across_table(const ScenarioSpec& spec, const std::string& plant_name,
                        const nlohmann::json& closed_loop, const nlohmann::json& across,
                        std::ostream& log) {
  log << "\nAcross the three papers on " << plant_name << " (settle ms / overshoot track, band "
      << spec.settle_band
      << " track; PTOS and CNF: step reference, config/controllers/{ptos,cnf}_vcm.yaml):\n"
      << std::setw(8) << "tracks";
  for (const auto& row : across) log << std::setw(20) << row.at("law").get<std::string>();
  log << "\n";
  for (size_t i = 0; i < spec.seeks.size(); ++i) {
    log << std::setw(8) << std::llround(closed_loop[i].at("seek_tracks").get<double>());
    for (const auto& row : across) {
      std::ostringstream c;
      if (row.at("seeks").is_array()) {
        const nlohmann::json& m = row.at("seeks")[i];
        c << ms_text(m.at("settling_time_s").get<double>())
          << (m.at("settled").get<bool>() ? "" : "*") << " / " << std::fixed << std::setprecision(3)
          << m.at("overshoot_track").get<double>();
      } else {
        c << "n/a";
      }
      log << std::setw(20) << c.str();
    }
    log << "\n";
  }
}

}  // namespace

// The same seeks on the same plant with PTOS and CNF (the CNF paper's laws, step reference: they
// plan the motion themselves), designed for vcm_emf by the scan rule of score_across /
// across_better; config/controllers/ptos_vcm.yaml and cnf_vcm.yaml say how (and hold the picks).
nlohmann::json shim_steps::across_papers(const std::string& scenario_path, const ScenarioSpec& spec,
                                         const std::string& plant_name,
                                         const nlohmann::json& closed_loop, bool with_scan,
                                         std::ostream& log) {
  nlohmann::json across = nlohmann::json::array();
  across.push_back({{"law", "two_dof+shim"}, {"seeks", closed_loop}});
  const std::filesystem::path controllers =
      std::filesystem::path(scenario_path).parent_path() / "../controllers";
  nlohmann::json scans = nlohmann::json::object();
  for (const std::string name : {"ptos", "cnf"})
    across.push_back(step_law_row(name, controllers, spec, with_scan, scans, log));
  print_across_table(spec, plant_name, closed_loop, across, log);
  nlohmann::json out;
  out["across_papers"] = {
      {"plant", plant_name},
      {"settle_band_track", spec.settle_band},
      {"note", "settling on the true head position; * in the log: not settled in the window"},
      {"rows", across}};
  if (with_scan) out["across_design_scan"] = scans;
  return out;
}

}  // namespace hddservo::experiments
