// hddservo_sim: `servo sim SCENARIO.yaml [--out DIR]` -- the scenario offline, in lockstep, as fast as the
// machine allows; writes DIR/summary.json (the schema of a real-time run) and DIR/trace.csv.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <iostream>

#include "common/plot.hpp"
#include "scenario/run.hpp"

int main(int argc, char** argv) {
  using namespace hddservo;
  CLI::App app{"Run a scenario offline in lockstep (same libraries as the real-time trio)"};
  std::string scenario_path, out_dir = "out/sim";
  std::optional<double> duration;
  std::optional<uint64_t> seed;
  bool plots = false, csv = true;
  app.add_option("scenario", scenario_path, "scenario YAML")->required()->check(CLI::ExistingFile);
  app.add_option("--out", out_dir, "output folder");
  app.add_option("--duration", duration, "override duration_s [s]")->check(CLI::PositiveNumber);
  app.add_option("--seed", seed, "override the scenario seed");
  app.add_flag("--plots", plots, "write SVG plots of the run");
  app.add_flag("!--no-csv", csv, "do not write trace.csv");
  CLI11_PARSE(app, argc, argv);
  try {
    scenario::Overrides o;
    o.duration_s = duration;
    o.seed = seed;
    const scenario::ScenarioSpec spec = scenario::load_scenario(scenario_path, o);
    std::filesystem::create_directories(out_dir);
    const scenario::SimResult r = scenario::simulate(spec);
    monitor::write_json(out_dir + "/summary.json", r.summary);
    if (csv) scenario::write_trace_csv(out_dir + "/trace.csv", r.trace);
    if (plots) {
      std::vector<double> t(r.trace.size());
      for (size_t k = 0; k < t.size(); ++k) t[k] = static_cast<double>(k) * r.trace.sample_time_s;
      const std::string unit = r.summary["plant"]["output_unit"];
      write_svg_panels(out_dir + "/trace.svg", spec.name,
                       {{"position", "time [s]", unit, false, false,
                         {{"measured", t, r.trace.measured}, {"reference", t, r.trace.reference}}},
                        {"plant input", "time [s]", r.summary["plant"]["input_unit"], false, false,
                         {{"applied u", t, r.trace.applied_u}}}});
    }
    std::cout << r.summary.dump(2) << "\n";
    std::cerr << "wrote " << out_dir << "/summary.json\n";
    return r.summary["passed"].get<bool>() ? 0 : 3;
  } catch (const std::exception& e) {
    std::cerr << "servo sim: " << e.what() << "\n";
    return 2;
  }
}
