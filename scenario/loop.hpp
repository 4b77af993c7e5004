#pragma once
// `servo loop SCENARIO.yaml`: the track-following loop's frequency response on the scenario's plant
// model (its sub-sample linear model with the input delay, multirate included) and its law's linear
// model (controller/loop_model.hpp): open loop L, sensitivity S = 1/(1 + L), complementary T = L/(1
// + L), crossover, gain and phase margins, peaks of |S| and |T|. The same numbers go to the tool's
// output, DIR/loop.json of every run (write_run_record) and the report's loop section. Offline;
// allocates.
#include <nlohmann/json.hpp>
#include <string>

#include "controller/loop_model.hpp"
#include "scenario/scenario.hpp"

namespace hddservo::scenario {

struct ScenarioLoop {
  std::string scenario, plant_model, law;
  bool linear =
      false;  // false: the law has no linear model (`why_not` says why), nothing else is set
  std::string why_not;
  std::string validity;  // where the law's linear model holds
  controller::LoopAnalysis analysis;
};

// Builds the scenario's plant model and law as a run does and analyses their loop.
ScenarioLoop analyze_scenario_loop(const ScenarioSpec& spec);

// loop.json: {scenario, plant, law, linear, why_not | validity, sample_time_s, substeps, orders,
// margins: {...} (NaN as null), curves: {frequency_hz, open_loop_db, open_loop_deg (unwrapped),
// sensitivity_db, complementary_db}}. report/report.hpp reads it.
nlohmann::json loop_json(const ScenarioLoop& loop);

// The lines `servo loop` prints (the margins, one per line, in the units of loop.json).
std::string loop_text(const nlohmann::json& loop);

}  // namespace hddservo::scenario
