// hddservo_loop: `servo loop SCENARIO.yaml [--out DIR] [--case N]` -- the track-following loop's
// frequency response without a run (scenario/loop.hpp): prints crossover, phase and gain margins,
// max |S| and |T|, writes DIR/loop.json (the numbers and curves the run report shows) and
// DIR/loop_open.svg (|L|, arg L) and DIR/loop_sensitivity.svg (|S|, |T|). Exit 0 stable, 3
// unstable, 4 no linear model, 2 on error.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>

#include "common/log_cli.hpp"
#include "common/plot.hpp"
#include "monitor/summary.hpp"
#include "report/report.hpp"
#include "scenario/loop.hpp"

int main(int argc, char** argv) {
  using namespace hddservo;
  CLI::App app{"Loop analysis of a scenario: open loop, sensitivity, margins (no run)"};
  std::string scenario_path, out_dir = "out/loop";
  std::optional<int> variation_case;
  app.add_option("scenario", scenario_path, "scenario YAML")->required();
  app.add_option("--out", out_dir, "output folder");
  app.add_option("--case", variation_case, "IEEJ plant variation (plant_overrides.variation_case)");
  std::string log_level = "info";
  log::add_level_option(app, log_level);
  CLI11_PARSE(app, argc, argv);
  log::setup("loop", log_level);
  try {
    scenario::Overrides o;
    o.variation_case = variation_case;
    const scenario::ScenarioSpec spec = scenario::load_scenario(scenario_path, o);
    const nlohmann::json j = scenario::loop_json(scenario::analyze_scenario_loop(spec));
    std::cout << scenario::loop_text(j);
    std::filesystem::create_directories(out_dir);
    monitor::write_json(out_dir + "/loop.json", j);
    spdlog::info("wrote {}/loop.json", out_dir);
    if (!j["linear"].get<bool>()) return 4;
    const std::vector<PlotSpec> panels = report::loop_panels(j);
    write_svg_panels(out_dir + "/loop_open.svg", spec.name + ": open loop L",
                     {panels[0], panels[1]});
    write_svg_panels(out_dir + "/loop_sensitivity.svg", spec.name + ": sensitivity", {panels[2]});
    spdlog::info("wrote {}/loop_open.svg and {}/loop_sensitivity.svg", out_dir, out_dir);
    return j["margins"]["stable"].get<bool>() ? 0 : 3;
  } catch (const std::exception& e) {
    spdlog::error("servo loop: {}", e.what());
    return 2;
  }
}
