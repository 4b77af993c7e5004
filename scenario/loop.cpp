#include "scenario/loop.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

#include "monitor/bode.hpp"
#include "plant/model.hpp"

namespace hddservo::scenario {

using nlohmann::json;

ScenarioLoop analyze_scenario_loop(const ScenarioSpec& spec) {
  ScenarioLoop out;
  out.scenario = spec.name;
  // The model a run's emulator steps (plant_overrides and --cases merged in), and the law designed
  // on it.
  const auto model = plant::make_plant_model(spec.plant_config);
  out.plant_model = model->info().name;
  const auto law =
      controller::make_law(spec.controller_config, controller::LawContext(model->design_model()));
  out.law = law->name();
  const auto linear = controller::linear_law_model(*law, &out.why_not);
  if (!linear) return out;
  out.linear = true;
  out.validity = linear->validity;
  const controller::LiftedPlant plant =
      controller::lift_plant(model->linear_model(), model->info().control_substeps);
  out.analysis = controller::analyze_loop(plant, *linear);
  return out;
}

namespace {

json number_or_null(double v) { return std::isfinite(v) ? json(v) : json(); }

}  // namespace

json loop_json(const ScenarioLoop& loop) {
  json j = {{"scenario", loop.scenario},
            {"plant", loop.plant_model},
            {"law", loop.law},
            {"linear", loop.linear}};
  if (!loop.linear) {
    j["why_not"] = loop.why_not;
    return j;
  }
  const controller::LoopAnalysis& a = loop.analysis;
  const controller::LoopMargins& m = a.margins;
  j["validity"] = loop.validity;
  j["sample_time_s"] = a.sample_time_s;
  j["substeps"] = a.substeps;
  j["plant_order"] = a.plant_order;
  j["law_order"] = a.law_order;
  j["margins"] = {{"stable", m.stable},
                  {"spectral_radius", m.spectral_radius},
                  {"crossover_hz", number_or_null(m.crossover_hz)},
                  {"gain_crossovers", m.gain_crossovers},
                  {"phase_margin_deg", number_or_null(m.phase_margin_deg)},
                  {"phase_margin_hz", number_or_null(m.phase_margin_hz)},
                  {"gain_margin_db", number_or_null(m.gain_margin_db)},
                  {"gain_margin_hz", number_or_null(m.gain_margin_hz)},
                  {"lower_gain_margin_db", number_or_null(m.lower_gain_margin_db)},
                  {"lower_gain_margin_hz", number_or_null(m.lower_gain_margin_hz)},
                  {"peak_sensitivity_db", number_or_null(m.peak_sensitivity_db)},
                  {"peak_sensitivity_hz", number_or_null(m.peak_sensitivity_hz)},
                  {"peak_complementary_db", number_or_null(m.peak_complementary_db)},
                  {"peak_complementary_hz", number_or_null(m.peak_complementary_hz)}};
  std::vector<double> l_db, l_phase, s_db, t_db;
  for (const auto& l : a.open_loop) {
    l_db.push_back(20.0 * std::log10(std::abs(l)));
    l_phase.push_back(std::arg(l));
    s_db.push_back(-20.0 * std::log10(std::abs(1.0 + l)));
    t_db.push_back(20.0 * std::log10(std::abs(l / (1.0 + l))));
  }
  l_phase = monitor::unwrap_phase(l_phase);
  for (double& p : l_phase) p *= 180.0 / std::numbers::pi;
  j["curves"] = {{"frequency_hz", a.frequency_hz},
                 {"open_loop_db", l_db},
                 {"open_loop_deg", l_phase},
                 {"sensitivity_db", s_db},
                 {"complementary_db", t_db}};
  return j;
}

std::string loop_text(const json& j) {
  std::string s = "scenario " + j.value("scenario", "") + ": law " + j.value("law", "") +
                  " on plant " + j.value("plant", "") + "\n";
  if (!j.value("linear", false)) return s + "no loop analysis: " + j.value("why_not", "") + "\n";
  const json& m = j["margins"];
  char buf[200];
  auto line = [&](const char* what, const char* value_key, const char* unit, const char* hz_key) {
    const json& v = m[value_key];
    if (v.is_null()) {
      std::snprintf(buf, sizeof buf, "  %-26s none\n", what);
    } else if (hz_key != nullptr && !m[hz_key].is_null()) {
      std::snprintf(buf, sizeof buf, "  %-26s %.6g %s at %.6g Hz\n", what, v.get<double>(), unit,
                    m[hz_key].get<double>());
    } else {
      std::snprintf(buf, sizeof buf, "  %-26s %.6g %s\n", what, v.get<double>(), unit);
    }
    s += buf;
  };
  std::snprintf(buf, sizeof buf,
                "  sample time %.6g us, %d sub-step(s) per sample; plant order %d, law order %d\n",
                j["sample_time_s"].get<double>() * 1e6, j["substeps"].get<int>(),
                j["plant_order"].get<int>(), j["law_order"].get<int>());
  s += buf;
  s += "  linear model valid " + j.value("validity", "") + "\n";
  std::snprintf(buf, sizeof buf, "  %-26s %s (spectral radius %.9g)\n", "closed loop",
                m["stable"].get<bool>() ? "stable" : "UNSTABLE",
                m["spectral_radius"].get<double>());
  s += buf;
  line("crossover", "crossover_hz", "Hz", nullptr);
  line("phase margin", "phase_margin_deg", "deg", "phase_margin_hz");
  line("gain margin", "gain_margin_db", "dB", "gain_margin_hz");
  line("lower gain margin", "lower_gain_margin_db", "dB", "lower_gain_margin_hz");
  line("max |S|", "peak_sensitivity_db", "dB", "peak_sensitivity_hz");
  line("max |T|", "peak_complementary_db", "dB", "peak_complementary_hz");
  return s;
}

}  // namespace hddservo::scenario
