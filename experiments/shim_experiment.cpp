#include "experiments/shim_experiment.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>
#include <stdexcept>

#include "common/plot.hpp"
#include "controller/law.hpp"
#include "monitor/seek_metrics.hpp"
#include "plant/disturbance.hpp"
#include "refgen/planners.hpp"
#include "refgen/shim_morris.hpp"
#include "scenario/scenario.hpp"

namespace hddservo::experiments {
using namespace hddservo::scenario;

double max_didt(const std::vector<double>& current_a, double sample_time_s) {
  double m = 0.0;
  for (size_t k = 1; k < current_a.size(); ++k) m = std::max(m, std::abs(current_a[k] - current_a[k - 1]) / sample_time_s);
  return m;
}

namespace {

using refgen::SeekSolution;
using refgen::ShimMorrisPlanner;
using refgen::Vec3;

std::vector<double> levels(int n) {
  std::vector<double> w;
  for (int i = 1; i <= n; ++i) w.push_back(static_cast<double>(i) / (n + 1));  // a + i/(n+1) (b - a)
  return w;
}

struct Profile {
  std::vector<double> t, u, pos, vel, cur;
  Vec3 final_state = Vec3::Zero();
};

Profile profile_of(const ShimMorrisPlanner& p, const SeekSolution& s, const std::vector<double>& w) {
  std::vector<Vec3> x;
  std::vector<double> u;
  p.simulate(s, w, x, u);
  Profile r;
  const double Ts = p.model().sample_time_s;
  for (size_t k = 0; k < x.size(); ++k) {
    r.t.push_back(static_cast<double>(k) * Ts * 1e3);
    r.u.push_back(u[k]);
    r.pos.push_back(x[k](0));
    r.vel.push_back(x[k](1));
    r.cur.push_back(x[k](2));
  }
  r.final_state = x.back();
  return r;
}

nlohmann::json timing_json(const SeekSolution& s) {
  return {{"stages", s.timing.stages}, {"k_cv", s.timing.k_cv}, {"k_sw", s.timing.k_sw},
          {"k_settle", s.timing.k_settle}, {"kf", s.timing.k_f}};
}

void profile_plot(const std::string& path, const std::string& title, const std::vector<std::pair<std::string, Profile>>& ps) {
  PlotSpec u{"control voltage u_r", "time [ms]", "V", false, false, {}};
  PlotSpec pos{"position reference", "time [ms]", "track", false, false, {}};
  PlotSpec vel{"velocity reference", "time [ms]", "track/sample", false, false, {}};
  PlotSpec cur{"current reference (feed-forward current)", "time [ms]", "A", false, false, {}};
  for (const auto& [label, p] : ps) {
    u.series.push_back({label, p.t, p.u});
    pos.series.push_back({label, p.t, p.pos});
    vel.series.push_back({label, p.t, p.vel});
    cur.series.push_back({label, p.t, p.cur});
  }
  write_svg_panels(path, title, {u, pos, vel, cur});
}

}  // namespace

// Settling, overshoot and peak input of each of the scenario's seeks in a trace, on the true head position
// (the measured one carries the sensor noise, whose rare 3-4 sigma samples over a long window would
// otherwise decide the "settling time"); a seek's window ends where the next one starts.
std::vector<monitor::SeekMetrics> per_seek_metrics(const ScenarioSpec& spec, const Trace& t) {
  std::vector<monitor::SeekMetrics> out;
  double from = spec.initial_position;
  for (size_t i = 0; i < spec.seeks.size(); ++i) {
    const int64_t start = spec.seeks[i].start_seq;
    const int64_t end = i + 1 < spec.seeks.size() ? spec.seeks[i + 1].start_seq : static_cast<int64_t>(t.size());
    const double to = spec.seeks[i].target;
    out.push_back(monitor::seek_metrics(t.true_position, t.applied_u, start, end, from, to, spec.settle_band, t.sample_time_s));
    from = to;
  }
  return out;
}

std::vector<monitor::SeekMetrics> run_step_law_seeks(const ScenarioSpec& spec, const Config& law_config) {
  // A fresh plant (model, disturbances from the scenario's seed) per law, so every law sees the same noise.
  auto model = plant::make_plant_model(spec.plant_config);
  const plant::PlantInfo info = model->info();
  auto law = controller::make_law(law_config, controller::LawContext(model->design_model()));
  plant::PlantEmulator emu(std::move(model), plant::make_disturbances(spec.disturbances, info, spec.seed));
  const refgen::StepPlanner step;
  return per_seek_metrics(spec, run_lockstep(emu, *law, step, spec.initial_position, spec.seeks, spec.samples()));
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

bool across_admissible(const AcrossScore& s, double band) { return s.all_settled && s.max_overshoot <= band; }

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

AcrossScan run_scan(const ScenarioSpec& spec, const Config& base, const std::vector<nlohmann::json>& grid) {
  AcrossScan scan;
  for (const auto& patch : grid) {
    AcrossCandidate c;
    c.design = patch;
    c.score = score_across(run_step_law_seeks(spec, patched(base, patch)));
    c.admissible = across_admissible(c.score, spec.settle_band);
    scan.candidates.push_back(c);
    const int i = static_cast<int>(scan.candidates.size()) - 1;
    if (c.admissible && (scan.pick < 0 || across_better(c.score, scan.candidates[scan.pick].score, spec.sample_time_s)))
      scan.pick = i;
  }
  return scan;
}

// The estimator variants of the scan: poles dead-beat, the paper's 0.6 and between (eq. (47), L = (1 - p) / T),
// each without and with the coil's current lag tau = L / (Rc + Rs) modelled (velocity_estimator.hpp).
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
        grid.push_back({{"design", {{"bandwidth_hz", bw}, {"discount_factor", alpha}}}, {"estimator", est}});
  return run_scan(spec, base, grid);
}

AcrossScan scan_cnf(const ScenarioSpec& spec, const Config& base) {
  std::vector<nlohmann::json> grid;
  for (double fraction : {0.97, 1.0})
    for (double wn : {150.0, 200.0, 300.0, 400.0, 600.0, 800.0})
      for (double zeta : {0.3, 0.5, 0.7, 0.9, 0.95})
        for (double ratio : {0.5, 0.75, 1.0, 1.25})
          for (const auto& est : estimator_variants(spec))
            grid.push_back({{"design", {{"input_fraction", fraction}, {"max_natural_freq_hz", wn}, {"damping", zeta},
                                        {"slow_pole_ratio", ratio}}},
                            {"estimator", est}});
  return run_scan(spec, base, grid);
}

namespace {

// True when every entry of the patch equals the config's value (the configured design is the scan's pick).
bool config_matches(const Config& c, const nlohmann::json& patch) {
  for (const auto& [key, value] : patch.items()) {
    if (!c.has(key)) return false;
    if (value.is_object()) {
      if (!config_matches(c.at(key), value)) return false;
    } else if (std::abs(c.number(key) - value.get<double>()) > 1e-12 * std::max(1.0, std::abs(value.get<double>()))) {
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

// Compact print of a scan: one line per value of the design entry `row_key`, one cell per value of
// `col_key`: the worst settling time [ms] of the best admissible design with those two values (over the
// other design entries and the estimator), "os" when every one that settles overshoots past the band, "--"
// when none settles every seek. Returns the scan as JSON.
nlohmann::json scan_report(const std::string& name, const AcrossScan& scan, const Config& law, const ScenarioSpec& spec,
                           const std::string& row_key, const std::string& col_key, std::ostream& log) {
  std::ostringstream rule;
  rule << "admissible: every seek settles and overshoot <= the settle band (" << spec.settle_band
       << " track); pick: least worst settling time, ties within half a sample to the least mean";
  nlohmann::json j = {{"rule", rule.str()}, {"candidates", nlohmann::json::array()}};
  std::map<double, std::map<double, std::string>> cells;
  std::map<double, std::map<double, double>> best;
  std::vector<double> rows, cols;
  for (const AcrossCandidate& c : scan.candidates) {
    j["candidates"].push_back({{"design", c.design}, {"admissible", c.admissible}, {"all_settled", c.score.all_settled},
                               {"max_overshoot_track", c.score.max_overshoot}, {"worst_settle_s", c.score.worst_settle_s},
                               {"mean_settle_s", c.score.mean_settle_s}});
    const double r = c.design.at("design").at(row_key).get<double>(), k = c.design.at("design").at(col_key).get<double>();
    if (std::find(rows.begin(), rows.end(), r) == rows.end()) rows.push_back(r);
    if (std::find(cols.begin(), cols.end(), k) == cols.end()) cols.push_back(k);
    std::string& cell = cells[r][k];
    if (c.admissible) {
      if (!best[r].count(k) || c.score.worst_settle_s < best[r][k]) {
        best[r][k] = c.score.worst_settle_s;
        cell = ms_text(c.score.worst_settle_s);
      }
    } else if (!best[r].count(k) && (c.score.all_settled || cell.empty())) {
      cell = c.score.all_settled ? "os" : "--";
    }
  }
  const std::string corner = row_key + " \\ " + col_key;
  log << "  " << name << " design scan, " << scan.candidates.size() << " designs (estimator pole {0, 0.3, 0.6} x current"
      << " lag {0, L/R} included); cell: worst settle ms of the best admissible design, os: all overshoot > band,"
      << " --: none settles every seek\n  " << corner;
  for (double k : cols) log << std::setw(7) << k;
  log << "\n";
  for (double r : rows) {
    log << "  " << std::setw(static_cast<int>(corner.size())) << r;
    for (double k : cols) log << std::setw(7) << cells[r][k];
    log << "\n";
  }
  if (scan.pick >= 0) {
    const AcrossCandidate& p = scan.candidates[static_cast<size_t>(scan.pick)];
    const bool same = config_matches(law, p.design);
    j["pick"] = p.design;
    j["pick_is_configured"] = same;
    log << "  pick: " << p.design.dump() << ": worst " << ms_text(p.score.worst_settle_s) << " ms, mean "
        << ms_text(p.score.mean_settle_s) << " ms, max overshoot " << std::setprecision(3) << p.score.max_overshoot
        << " track" << (same ? " (the configured design)" : "  ** NOT the configured design **") << "\n";
  } else {
    j["pick"] = nullptr;
    j["pick_is_configured"] = false;
    log << "  pick: none admissible\n";
  }
  return j;
}

}  // namespace

// The scenario's seeks through run_lockstep with its own law and planner: per seek the profile time and
// per_seek_metrics; a table in the log, a plot at `svg_path`, the rows returned.
nlohmann::json closed_loop_seeks(const ScenarioSpec& spec, ScenarioParts& parts, const std::string& svg_path, std::ostream& log) {
  const plant::PlantInfo& info = parts.plant->info();
  const double Ts = info.sample_time_s;
  const Trace tr = run_lockstep(*parts.plant, *parts.law, *parts.planner, spec.initial_position, spec.seeks, spec.samples());
  nlohmann::json cl = nlohmann::json::array();
  log << "\nClosed loop (" << parts.law->name() << " on " << info.name << ", lockstep, " << spec.file << ", settle band "
      << spec.settle_band << " track):\n" << std::setw(8) << "tracks" << std::setw(10) << "kf*Ts ms" << std::setw(12)
      << "settle ms" << std::setw(13) << "overshoot" << std::setw(10) << ("max|u| " + info.input_unit) << "\n";
  const std::vector<monitor::SeekMetrics> metrics = per_seek_metrics(spec, tr);
  double from = spec.initial_position;
  for (size_t i = 0; i < spec.seeks.size(); ++i) {
    const double to = spec.seeks[i].target;
    const monitor::SeekMetrics& m = metrics[i];
    std::vector<refgen::ReferenceSample> prof;
    parts.planner->plan(from, to, prof);
    const double kf_ms = (static_cast<double>(prof.size()) - 1.0) * Ts * 1e3;
    cl.push_back({{"seek_tracks", to - from}, {"profile_time_s", kf_ms * 1e-3}, {"settling_time_s", m.settling_time_s},
                  {"settled", m.settled}, {"overshoot_track", m.overshoot}, {"peak_abs_u", m.peak_abs_u},
                  {"input_unit", info.input_unit}});
    log << std::setw(8) << to - from << std::setw(10) << std::setprecision(4) << kf_ms << std::setw(12)
        << m.settling_time_s * 1e3 << (m.settled ? " " : "*") << std::setw(12) << m.overshoot << std::setw(10)
        << m.peak_abs_u << "\n";
    from = to;
  }
  std::vector<double> t(tr.size()), err(tr.size());
  for (size_t k = 0; k < t.size(); ++k) {
    t[k] = static_cast<double>(k) * Ts * 1e3;
    err[k] = tr.reference[k] - tr.true_position[k];
  }
  write_svg_panels(svg_path, parts.law->name() + " seeks on " + info.name + " with the shim profile",
                   {{"position", "time [ms]", "track", false, false, {{"reference", t, tr.reference}, {"measured", t, tr.measured}}},
                    {"tracking error r - y_true", "time [ms]", "track", false, false, {{"error", t, err}}},
                    {"input", "time [ms]", info.input_unit, false, false,
                     {{"applied", t, tr.applied_u}, {"feed-forward", t, tr.feedforward}}}});
  return cl;
}

nlohmann::json run_shim_experiment(const std::string& scenario_path, const std::string& out_dir, std::ostream& log,
                                   bool with_scan) {
  std::filesystem::create_directories(out_dir);
  const ScenarioSpec spec = load_scenario(scenario_path);
  ScenarioParts parts = build_parts(spec);
  const auto* planner = dynamic_cast<const ShimMorrisPlanner*>(parts.planner.get());
  if (planner == nullptr) throw std::invalid_argument(scenario_path + ": refgen.profile must be shim");
  const ShimMorrisPlanner& P = *planner;
  const double Ts = P.model().sample_time_s;
  nlohmann::json out;
  out["paper"] = "Shim & Morris, Discrete-Time Closed-Form Solution of Time-Optimal Seek Control for HDDs";
  out["scenario"] = scenario_path;
  out["units"] = {{"final_pos_err_track", "track"}, {"final_vel_err", "track/s"}, {"final_cur_err_a", "A"},
                  {"didt_max_a_per_s", "A/s, max |i(k+1)-i(k)|/Ts of the profile, timing re-chosen for the levels"},
                  {"didt_max_fixed_timing_a_per_s", "A/s, timing of the 0-level solution, voltages re-solved"}};
  out["limits"] = {{"voltage_limit_v", P.params().voltage_limit_v},
                   {"velocity_limit_track_per_s", P.params().velocity_limit_track_per_s},
                   {"sample_time_s", Ts}, {"R_diagonal", {P.params().R(0, 0), P.params().R(1, 1), P.params().R(2, 2)}}};

  // --- 1. the five seek lengths ---
  log << "Shim & Morris seeks on " << parts.plant->info().name << " (Ts = " << Ts * 1e6 << " us, |u| <= "
      << P.params().voltage_limit_v << " V, |v| <= " << P.params().velocity_limit_track_per_s << " track/s)\n";
  log << "The paper gives no numeric table (Figs. 2-9 only, no axis values in the text): ours below.\n";
  log << std::setw(7) << "tracks" << std::setw(4) << "st" << std::setw(5) << "kcv" << std::setw(5) << "ksw" << std::setw(6)
      << "kset" << std::setw(5) << "kf" << std::setw(9) << "umax V" << std::setw(9) << "umin V" << std::setw(11) << "pos err"
      << std::setw(11) << "vel err/s" << std::setw(11) << "cur err A" << "   |di/dt|max A/s: 0 / 1 / 2 levels (re-chosen)"
      << "   [fixed timing]\n";
  nlohmann::json rows = nlohmann::json::array();
  const std::vector<double> lengths = {1, 10, 100, 1000, 10000};
  std::map<double, std::vector<std::pair<std::string, Profile>>> level_profiles;
  for (double D : lengths) {
    const SeekSolution s0 = P.search(D, {});
    const Profile p0 = profile_of(P, s0, {});
    nlohmann::json row;
    row["seek_tracks"] = D;
    row["stages"] = s0.timing.stages;
    row["kf"] = s0.timing.k_f;
    row["k_sw"] = s0.timing.k_sw;
    row["k_settle"] = s0.timing.k_settle;
    row["k_cv"] = s0.timing.k_cv;
    row["ucv_v"] = s0.u_cv;
    row["seek_time_s"] = s0.timing.k_f * Ts;
    row["umax_v"] = s0.u_max;
    row["umin_v"] = s0.u_min;
    row["final_pos_err_track"] = p0.final_state(0) - D;
    row["final_vel_err"] = p0.final_state(1) / Ts;
    row["final_cur_err_a"] = p0.final_state(2);
    nlohmann::json didt, didt_fixed, kf_levels, timings = nlohmann::json::object(), errs = nlohmann::json::object();
    for (int n = 0; n <= 2; ++n) {
      const auto w = levels(n);
      const SeekSolution sr = n == 0 ? s0 : P.search(D, w);
      const Profile pr = profile_of(P, sr, w);
      didt[std::to_string(n)] = max_didt(pr.cur, Ts);
      kf_levels[std::to_string(n)] = sr.timing.k_f;
      timings[std::to_string(n)] = timing_json(sr);
      timings[std::to_string(n)]["umax_v"] = sr.u_max;
      timings[std::to_string(n)]["umin_v"] = sr.u_min;
      errs[std::to_string(n)] = {pr.final_state(0) - D, pr.final_state(1) / Ts, pr.final_state(2)};
      level_profiles[D].push_back({std::to_string(n) + " levels", pr});
      // Fixed timing: the 0-level samples, voltages re-solved by (11) with the levels.
      const SeekSolution sf = P.solve(D, s0.timing, w);
      if (sf.valid) {
        const Profile pf = profile_of(P, sf, w);
        const bool within = std::abs(sf.u_max) <= P.params().voltage_limit_v && std::abs(sf.u_min) <= P.params().voltage_limit_v;
        didt_fixed[std::to_string(n)] = max_didt(pf.cur, Ts);
        didt_fixed[std::to_string(n) + "_within_supply"] = within;
      } else {
        didt_fixed[std::to_string(n)] = nullptr;  // stages too short for the levels at this timing
      }
    }
    row["didt_max_a_per_s"] = didt;
    row["didt_max_fixed_timing_a_per_s"] = didt_fixed;
    row["kf_by_levels"] = kf_levels;
    row["timing_by_levels"] = timings;
    row["final_err_by_levels"] = errs;
    rows.push_back(row);
    auto fmt = [](const nlohmann::json& j) {
      std::ostringstream os;
      if (j.is_null()) os << "n/a"; else os << std::setprecision(3) << j.get<double>();
      return os.str();
    };
    log << std::setw(7) << D << std::setw(4) << s0.timing.stages << std::setw(5) << s0.timing.k_cv << std::setw(5)
        << s0.timing.k_sw << std::setw(6) << s0.timing.k_settle << std::setw(5) << s0.timing.k_f << std::setw(9)
        << std::setprecision(4) << s0.u_max << std::setw(9) << s0.u_min << std::setw(11) << std::setprecision(2)
        << p0.final_state(0) - D << std::setw(11) << p0.final_state(1) / Ts << std::setw(11) << p0.final_state(2) << "   "
        << fmt(didt["0"]) << " / " << fmt(didt["1"]) << " / " << fmt(didt["2"]) << " (kf " << kf_levels["0"] << "/"
        << kf_levels["1"] << "/" << kf_levels["2"] << ")   [" << fmt(didt_fixed["0"]) << " / " << fmt(didt_fixed["1"])
        << " / " << fmt(didt_fixed["2"]) << "]\n";
  }
  out["rows"] = rows;

  // --- 2. seek time vs length (Fig. 4) ---
  const double max_len = std::min(parts.plant->info().last_track, 50000.0);
  nlohmann::json curve = nlohmann::json::array();
  std::vector<double> cx, cy, grid;
  for (int i = 0; i <= 40; ++i) {
    const double D = std::round(std::pow(10.0, std::log10(max_len) * i / 40.0));
    if (!grid.empty() && D == grid.back()) continue;
    grid.push_back(D);
    const SeekSolution s = P.search(D, {});
    curve.push_back({{"seek_tracks", D}, {"kf", s.timing.k_f}, {"stages", s.timing.stages},
                     {"seek_time_s", s.timing.k_f * Ts}});
    cx.push_back(D);
    cy.push_back(s.timing.k_f * Ts * 1e3);
  }
  out["seek_time_curve"] = curve;
  write_svg_plot(out_dir + "/fig4_seek_time.svg",
                 {"Fig. 4: seek time vs seek length (computed: smallest feasible k_f)", "seek length [track]",
                  "seek time [ms]", true, false, {{"k_f Ts", cx, cy}}});

  // --- 3. Section IV: transition table (grid of 16 log-spaced lengths) against the exact search ---
  {
    ShimMorrisPlanner fast(P.model(), P.params());
    std::vector<double> tgrid;
    for (int i = 0; i < 24; ++i) tgrid.push_back(std::round(std::pow(10.0, std::log10(max_len) * i / 23.0)));
    fast.build_transition_table(tgrid);
    int worst_extra = 0, count = 0, raw_worst = 0;
    double sum_extra = 0.0;
    refgen::SearchStats st_fast, st_exact;
    nlohmann::json pts = nlohmann::json::array();
    for (int i = 0; i < 60; ++i) {
      const double D = std::round(std::pow(10.0, 0.05 + (std::log10(max_len) - 0.1) * i / 59.0));
      const SeekSolution e = P.search(D, {}, &st_exact);
      const SeekSolution f = fast.fast_timing(D, {}, &st_fast);
      const refgen::SeekTiming raw = fast.transition_table()->lookup(D);
      const int extra = f.timing.k_f - e.timing.k_f;
      worst_extra = std::max(worst_extra, std::abs(extra));
      raw_worst = std::max(raw_worst, std::abs(raw.k_f - e.timing.k_f));
      sum_extra += extra;
      ++count;
      pts.push_back({{"seek_tracks", D}, {"kf_exact", e.timing.k_f}, {"kf_table_raw", raw.k_f}, {"kf_fast", f.timing.k_f}});
    }
    out["fast_timing"] = {{"grid_points", tgrid.size()}, {"test_lengths", count},
                          {"max_abs_kf_error_raw_lookup", raw_worst}, {"max_abs_kf_error_after_nudge", worst_extra},
                          {"mean_kf_error_after_nudge", sum_extra / count}, {"solves_fast", st_fast.solves},
                          {"solves_exact", st_exact.solves}, {"points", pts}};
    log << "\nSection IV transition table (" << tgrid.size() << " grid lengths) vs exact search over " << count
        << " lengths: raw lookup |dkf| <= " << raw_worst << ", after local nudge |dkf| <= " << worst_extra
        << " (mean " << sum_extra / count << "); solves " << st_fast.solves << " vs " << st_exact.solves << "\n";
  }

  // --- 4. figures ---
  profile_plot(out_dir + "/fig5_four_stage.svg", "Fig. 5: four-stage seek, 1000 tracks", {level_profiles[1000][0]});
  profile_plot(out_dir + "/fig6_five_stage.svg", "Fig. 6: five-stage seek, 10000 tracks", {level_profiles[10000][0]});
  profile_plot(out_dir + "/fig8_intermediate.svg", "Fig. 8: five-stage seek with one intermediate level (10000 tracks)",
               {level_profiles[10000][0], level_profiles[10000][1]});
  {
    PlotSpec d{"Fig. 9: rate of change of current, 10000 tracks", "time [ms]", "di/dt [A/s]", false, false, {}};
    for (const auto& [label, p] : level_profiles[10000]) {
      std::vector<double> t, v;
      for (size_t k = 1; k < p.cur.size(); ++k) {
        t.push_back(p.t[k]);
        v.push_back((p.cur[k] - p.cur[k - 1]) / Ts);
      }
      d.series.push_back({label, t, v});
    }
    write_svg_plot(out_dir + "/fig9_didt.svg", d);
  }

  // --- 5. closed loop: the scenario's seeks through the lockstep loop, 2-DOF law ---
  {
    nlohmann::json cl = closed_loop_seeks(spec, parts, out_dir + "/closed_loop.svg", log);
    out["closed_loop"] = {{"law", parts.law->name()}, {"settle_band_track", spec.settle_band}, {"seeks", cl}};
    // The same profile and law structure on the IEEJ benchmark plant (current-driven: the profile behind
    // a design current loop; 2-DOF on the rigid body with notches), config/scenarios/shim_seek_ieej.yaml.
    const std::string ieej_path =
        (std::filesystem::path(scenario_path).parent_path() / "shim_seek_ieej.yaml").lexically_normal().string();
    if (std::filesystem::exists(ieej_path)) {
      const ScenarioSpec ieej = load_scenario(ieej_path);
      ScenarioParts ieej_parts = build_parts(ieej);
      const nlohmann::json icl = closed_loop_seeks(ieej, ieej_parts, out_dir + "/closed_loop_ieej.svg", log);
      out["closed_loop_ieej"] = {{"law", ieej_parts.law->name()}, {"scenario", ieej_path},
                                 {"settle_band_track", ieej.settle_band}, {"seeks", icl}};
    }
    // Item 7: the same seeks on the same plant with PTOS and CNF (the CNF paper's laws, step reference: they
    // plan the motion themselves), designed for vcm_emf by the scan rule of score_across / across_better;
    // config/controllers/ptos_vcm.yaml and cnf_vcm.yaml say how (and hold the picks).
    nlohmann::json across = nlohmann::json::array();
    across.push_back({{"law", "two_dof+shim"}, {"seeks", cl}});
    const std::filesystem::path controllers = std::filesystem::path(scenario_path).parent_path() / "../controllers";
    nlohmann::json scans = nlohmann::json::object();
    for (const std::string name : {"ptos", "cnf"}) {
      const std::string file = (controllers / (name + "_vcm.yaml")).lexically_normal().string();
      nlohmann::json row = {{"law", name}, {"reference", "step"}, {"config", file}};
      try {
        const Config law = Config::load_file(file);
        const std::vector<monitor::SeekMetrics> ms = run_step_law_seeks(spec, law);
        nlohmann::json seeks = nlohmann::json::array();
        double f0 = spec.initial_position;
        for (size_t i = 0; i < ms.size(); ++i) {
          const monitor::SeekMetrics& m = ms[i];
          const double to = spec.seeks[i].target;
          seeks.push_back({{"seek_tracks", to - f0}, {"settling_time_s", m.settling_time_s}, {"settled", m.settled},
                           {"overshoot_track", m.overshoot}, {"peak_abs_u", m.peak_abs_u}, {"input_unit", "V"}});
          f0 = to;
        }
        row["seeks"] = seeks;
        if (with_scan && name == "ptos")
          scans[name] = scan_report(name, scan_ptos(spec, law), law, spec, "bandwidth_hz", "discount_factor", log);
        if (with_scan && name == "cnf")
          scans[name] = scan_report(name, scan_cnf(spec, law), law, spec, "max_natural_freq_hz", "damping", log);
      } catch (const std::exception& e) {
        row["seeks"] = nullptr;
        row["note"] = std::string("could not run: ") + e.what();
        log << name << ": could not run: " << e.what() << "\n";
      }
      across.push_back(row);
    }
    // The table: settle ms / overshoot track per seek and law (* not settled within the window).
    log << "\nAcross the three papers on " << parts.plant->info().name << " (settle ms / overshoot track, band "
        << spec.settle_band << " track; PTOS and CNF: step reference, config/controllers/{ptos,cnf}_vcm.yaml):\n"
        << std::setw(8) << "tracks";
    for (const auto& row : across) log << std::setw(20) << row.at("law").get<std::string>();
    log << "\n";
    for (size_t i = 0; i < spec.seeks.size(); ++i) {
      log << std::setw(8) << std::llround(cl[i].at("seek_tracks").get<double>());
      for (const auto& row : across) {
        std::ostringstream c;
        if (row.at("seeks").is_array()) {
          const nlohmann::json& m = row.at("seeks")[i];
          c << ms_text(m.at("settling_time_s").get<double>()) << (m.at("settled").get<bool>() ? "" : "*") << " / "
            << std::fixed << std::setprecision(3) << m.at("overshoot_track").get<double>();
        } else {
          c << "n/a";
        }
        log << std::setw(20) << c.str();
      }
      log << "\n";
    }
    out["across_papers"] = {{"plant", parts.plant->info().name}, {"settle_band_track", spec.settle_band},
                            {"note", "settling on the true head position; * in the log: not settled in the window"},
                            {"rows", across}};
    if (with_scan) out["across_design_scan"] = scans;
  }
  std::ofstream f(out_dir + "/reproduce_shim.json");
  if (!f) throw std::runtime_error("cannot write " + out_dir + "/reproduce_shim.json");
  f << out.dump(2) << "\n";
  log << "\nwrote " << out_dir << "/reproduce_shim.json and the figures (fig4, fig5, fig6, fig8, fig9, closed_loop .svg)\n";
  return out;
}

}  // namespace hddservo::experiments
