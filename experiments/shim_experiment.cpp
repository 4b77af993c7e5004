#include "experiments/shim_experiment.hpp"

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <stdexcept>

#include "common/plot.hpp"
#include "experiments/shim_steps.hpp"
#include "refgen/shim_morris.hpp"
#include "scenario/scenario.hpp"

namespace hddservo::experiments {
using namespace hddservo::scenario;

namespace {

using refgen::ShimMorrisPlanner;

// The scenario's seeks through run_lockstep with its own law and planner: per seek the profile time
// and per_seek_metrics; a table in the log, a plot at `svg_path`, the rows returned.
nlohmann::json closed_loop_seeks(const ScenarioSpec& spec, ScenarioParts& parts,
                                 const std::string& svg_path, std::ostream& log) {
  const plant::PlantInfo& info = parts.plant->info();
  const double Ts = info.sample_time_s;
  const Trace tr = run_lockstep(*parts.plant, *parts.law, *parts.planner, spec.initial_position,
                                spec.seeks, spec.samples());
  nlohmann::json cl = nlohmann::json::array();
  log << "\nClosed loop (" << parts.law->name() << " on " << info.name << ", lockstep, "
      << spec.file << ", settle band " << spec.settle_band << " track):\n"
      << std::setw(8) << "tracks" << std::setw(10) << "kf*Ts ms" << std::setw(12) << "settle ms"
      << std::setw(13) << "overshoot" << std::setw(10) << ("max|u| " + info.input_unit) << "\n";
  const std::vector<monitor::SeekMetrics> metrics = shim_steps::per_seek_metrics(spec, tr);
  double from = spec.initial_position;
  for (size_t i = 0; i < spec.seeks.size(); ++i) {
    const double to = spec.seeks[i].target;
    const monitor::SeekMetrics& m = metrics[i];
    std::vector<refgen::ReferenceSample> prof;
    parts.planner->plan(from, to, prof);
    const double kf_ms = (static_cast<double>(prof.size()) - 1.0) * Ts * 1e3;
    cl.push_back({{"seek_tracks", to - from},
                  {"profile_time_s", kf_ms * 1e-3},
                  {"settling_time_s", m.settling_time_s},
                  {"settled", m.settled},
                  {"overshoot_track", m.overshoot},
                  {"peak_abs_u", m.peak_abs_u},
                  {"input_unit", info.input_unit}});
    log << std::setw(8) << to - from << std::setw(10) << std::setprecision(4) << kf_ms
        << std::setw(12) << m.settling_time_s * 1e3 << (m.settled ? " " : "*") << std::setw(12)
        << m.overshoot << std::setw(10) << m.peak_abs_u << "\n";
    from = to;
  }
  std::vector<double> t(tr.size()), err(tr.size());
  for (size_t k = 0; k < t.size(); ++k) {
    t[k] = static_cast<double>(k) * Ts * 1e3;
    err[k] = tr.reference[k] - tr.true_position[k];
  }
  write_svg_panels(
      svg_path, parts.law->name() + " seeks on " + info.name + " with the shim profile",
      {{"position",
        "time [ms]",
        "track",
        false,
        false,
        {{"reference", t, tr.reference}, {"measured", t, tr.measured}}},
       {"tracking error r - y_true", "time [ms]", "track", false, false, {{"error", t, err}}},
       {"input",
        "time [ms]",
        info.input_unit,
        false,
        false,
        {{"applied", t, tr.applied_u}, {"feed-forward", t, tr.feedforward}}}});
  return cl;
}

// The JSON head: the paper, the scenario, the units of the table's columns, and the planner's
// limits (supply [V], velocity [track/s], Ts [s], the diagonal of the least-squares weight R of
// (11)).
nlohmann::json experiment_head(const std::string& scenario_path, const ShimMorrisPlanner& P) {
  const double Ts = P.model().sample_time_s;
  nlohmann::json out;
  out["paper"] =
      "Shim & Morris, Discrete-Time Closed-Form Solution of Time-Optimal Seek Control for HDDs";
  out["scenario"] = scenario_path;
  out["units"] = {
      {"final_pos_err_track", "track"},
      {"final_vel_err", "track/s"},
      {"final_cur_err_a", "A"},
      {"didt_max_a_per_s",
       "A/s, max |i(k+1)-i(k)|/Ts of the profile, timing re-chosen for the levels"},
      {"didt_max_fixed_timing_a_per_s", "A/s, timing of the 0-level solution, voltages re-solved"}};
  out["limits"] = {{"voltage_limit_v", P.params().voltage_limit_v},
                   {"velocity_limit_track_per_s", P.params().velocity_limit_track_per_s},
                   {"sample_time_s", Ts},
                   {"R_diagonal", {P.params().R(0, 0), P.params().R(1, 1), P.params().R(2, 2)}}};
  return out;
}

// Section 5, the closed loop: the scenario's seeks through the lockstep loop with its 2-DOF law,
// and the same profile and law structure on the IEEJ benchmark plant (current-driven: the profile
// behind a design current loop; 2-DOF on the rigid body with notches),
// config/scenarios/shim_seek_ieej.yaml beside the scenario, when it exists. Returns the JSON
// entries "closed_loop" and "closed_loop_ieej".
nlohmann::json closed_loops(const std::string& scenario_path, const ScenarioSpec& spec,
                            ScenarioParts& parts, const std::string& out_dir, std::ostream& log) {
  nlohmann::json out;
  const nlohmann::json cl = closed_loop_seeks(spec, parts, out_dir + "/closed_loop.svg", log);
  out["closed_loop"] = {
      {"law", parts.law->name()}, {"settle_band_track", spec.settle_band}, {"seeks", cl}};
  const std::string ieej_path =
      (std::filesystem::path(scenario_path).parent_path() / "shim_seek_ieej.yaml")
          .lexically_normal()
          .string();
  if (std::filesystem::exists(ieej_path)) {
    const ScenarioSpec ieej = load_scenario(ieej_path);
    ScenarioParts ieej_parts = build_parts(ieej);
    const nlohmann::json icl =
        closed_loop_seeks(ieej, ieej_parts, out_dir + "/closed_loop_ieej.svg", log);
    out["closed_loop_ieej"] = {{"law", ieej_parts.law->name()},
                               {"scenario", ieej_path},
                               {"settle_band_track", ieej.settle_band},
                               {"seeks", icl}};
  }
  return out;
}

// Writes DIR/reproduce_shim.json (2-space indented) and says so in the log.
void write_shim_json(const std::string& out_dir, const nlohmann::json& out, std::ostream& log) {
  std::ofstream f(out_dir + "/reproduce_shim.json");
  if (!f) throw std::runtime_error("cannot write " + out_dir + "/reproduce_shim.json");
  f << out.dump(2) << "\n";
  log << "\nwrote " << out_dir
      << "/reproduce_shim.json and the figures (fig4, fig5, fig6, fig8, fig9, closed_loop .svg)\n";
}

}  // namespace

nlohmann::json run_shim_experiment(const std::string& scenario_path, const std::string& out_dir,
                                   std::ostream& log, bool with_scan) {
  // The scenario is checked before anything is written: a refused one leaves no output folder.
  const ScenarioSpec spec = load_scenario(scenario_path);
  ScenarioParts parts = build_parts(spec);
  const auto* planner = dynamic_cast<const ShimMorrisPlanner*>(parts.planner.get());
  if (planner == nullptr)
    throw std::invalid_argument(scenario_path +
                                ": refgen.profile: expected shim (a Shim & Morris seek scenario, "
                                "as config/scenarios/shim_seek.yaml)");
  std::filesystem::create_directories(out_dir);
  const std::string plant_name = parts.plant->info().name;
  const double max_len = std::min(parts.plant->info().last_track, 50000.0);
  nlohmann::json out = experiment_head(scenario_path, *planner);
  out.update(shim_steps::profile_tables(*planner, plant_name, max_len, out_dir, log));
  const nlohmann::json loops = closed_loops(scenario_path, spec, parts, out_dir, log);
  out.update(loops);
  out.update(shim_steps::across_papers(scenario_path, spec, plant_name,
                                       loops.at("closed_loop").at("seeks"), with_scan, log));
  write_shim_json(out_dir, out, log);
  return out;
}

}  // namespace hddservo::experiments
