// hddservo_design_follower: `servo design-follower [--out LAW.yaml] [--scenario F] [--v2-scenario
// F]
// [--evaluations N]` -- the IEEJ benchmark's track follower designed on the benchmark's own
// disturbance models and plant cases (experiments/ieej_follower_design.hpp,
// docs/follower_design.md). Writes the law file, then checks it case by case with the project's
// loop analysis (controller/loop_model.hpp), against the scenario's controller (the benchmark's
// example): crossover, phase margin and gain margin at least the example's, max |S| at most the
// example's on every Ver.1 case, and a stable loop on every Ver.2 case. Exit 0 when every check
// holds, 3 when one fails (the file is written either way), 2 on bad input.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "controller/law.hpp"
#include "controller/loop_model.hpp"
#include "experiments/ieej_follower_design.hpp"
#include "plant/ieej_model.hpp"
#include "plant/model.hpp"
#include "scenario/scenario.hpp"

namespace {
using namespace hddservo;

controller::LoopMargins margins(const Config& plant_config, int c, const Config& law_config) {
  YAML::Node node = YAML::Clone(plant_config.node());
  node["variation_case"] = c;
  const auto model =
      plant::make_plant_model(Config(node, plant_config.file(), plant_config.path()));
  const auto law = controller::make_law(law_config, controller::LawContext(model->design_model()));
  const auto lin = controller::linear_law_model(*law);
  if (!lin) throw std::invalid_argument(law_config.file() + ": the law has no linear model");
  return controller::analyze_loop(
             controller::lift_plant(model->linear_model(), model->info().control_substeps), *lin)
      .margins;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "IEEJ track follower designed on the benchmark's disturbance models "
      "(docs/follower_design.md)"};
  std::string scenario_path = "config/scenarios/ieej_follow.yaml",
              v2_path = "config/scenarios/ieej_v2_follow.yaml";
  std::string out = "config/controllers/ieej_follower.yaml";
  experiments::FollowerDesignOptions options;
  app.add_option("--scenario", scenario_path,
                 "scenario: plant (its 30 cases), disturbances, the example law")
      ->check(CLI::ExistingFile);
  app.add_option("--v2-scenario", v2_path, "Ver.2 scenario whose 54 cases must be stable")
      ->check(CLI::ExistingFile);
  app.add_option("--out", out, "the law file to write");
  app.add_option("--evaluations", options.evaluations, "objective evaluations of the search")
      ->check(CLI::Range(10, 1000000));
  CLI11_PARSE(app, argc, argv);
  try {
    const scenario::ScenarioSpec spec = scenario::load_scenario(scenario_path);
    const scenario::ScenarioSpec v2 = scenario::load_scenario(v2_path);
    options.also_stable_on = v2.plant_config;
    const experiments::FollowerDesign d = experiments::design_ieej_follower(spec, options);
    const experiments::NrroSpectra s = experiments::nrro_spectra(spec);
    const std::string header =
        "# The IEEJ benchmark's track follower, written by `servo design-follower` "
        "(docs/follower_design.md) from\n"
        "# " +
        scenario_path +
        ": its plant's 30 variation cases, its disturbance models (sensor noise, force noise,\n"
        "# the nine flutter modes) and its controller (the example: its compensator form and four "
        "notch sections,\n"
        "# kept as given, and its margins on every case as the bounds). C(z) = numerator / "
        "denominator at Ts; the\n"
        "# sections run at Tu = Ts / 2 in list order: the designed biquads (BQ_<f_d>), then the "
        "example's notches.\n"
        "# Do not edit: rerun the command.\n";
    const std::string text = experiments::follower_law_yaml(d.params, spec.controller_config,
                                                            s.sample_time_s, s.substeps, header);
    if (const auto dir = std::filesystem::path(out).parent_path(); !dir.empty())
      std::filesystem::create_directories(dir);
    std::ofstream(out) << text;
    std::printf("wrote %s (%d evaluations, objective %.4f)\n", out.c_str(), d.evaluations,
                d.objective);
    const experiments::FollowerParams& p = d.params;
    std::printf("C(z): g %.5f, zeros r %.6f at %.2f Hz, pole %.5f\n", p.gain, p.zero_radius,
                p.zero_hz, p.pole);
    for (const auto& b : p.biquads)
      std::printf("biquad: wn %.1f Hz zn %.4f, wd %.1f Hz zd %.4f\n", b.wn_hz, b.zn, b.wd_hz, b.zd);
    const Config law = Config::load_file(out);
    bool ok = true;
    std::printf(
        "case  predicted NRPE 3s [%%TP] ex -> new | crossover [Hz] ex -> new | PM [deg] | GM [dB] "
        "| max|S| [dB]\n");
    double worst_ex = 0, worst_new = 0, sum_ex = 0, sum_new = 0;
    for (const auto& c : d.cases) {
      const controller::LoopMargins a =
          margins(spec.plant_config, c.variation_case, spec.controller_config);
      const controller::LoopMargins b = margins(spec.plant_config, c.variation_case, law);
      const bool holds = b.stable && b.crossover_hz >= a.crossover_hz &&
                         std::abs(b.phase_margin_deg) >= std::abs(a.phase_margin_deg) &&
                         b.gain_margin_db >= a.gain_margin_db &&
                         b.peak_sensitivity_db <= a.peak_sensitivity_db;
      ok = ok && holds;
      const double ne = 300 * c.example.sigma, nn = 300 * c.designed.sigma;
      worst_ex = std::max(worst_ex, ne), worst_new = std::max(worst_new, nn), sum_ex += ne,
      sum_new += nn;
      std::printf(
          "%4d  %5.2f -> %5.2f | %6.1f -> %6.1f | %5.1f -> %5.1f | %5.2f -> %5.2f | %5.2f -> %5.2f "
          "%s\n",
          c.variation_case, ne, nn, a.crossover_hz, b.crossover_hz, a.phase_margin_deg,
          b.phase_margin_deg, a.gain_margin_db, b.gain_margin_db, a.peak_sensitivity_db,
          b.peak_sensitivity_db, holds ? "" : "  <- margin below the example's");
      std::printf("      grid: %6.1f -> %6.1f | %5.1f -> %5.1f | %5.2f -> %5.2f | %5.2f -> %5.2f\n",
                  c.example.crossover_hz, c.designed.crossover_hz, c.example.phase_margin_deg,
                  c.designed.phase_margin_deg, c.example.gain_margin_db, c.designed.gain_margin_db,
                  c.example.peak_sensitivity_db, c.designed.peak_sensitivity_db);
    }
    const double n = static_cast<double>(d.cases.size());
    std::printf("predicted NRPE 3s mean %.2f -> %.2f, worst %.2f -> %.2f %%TP\n", sum_ex / n,
                sum_new / n, worst_ex, worst_new);
    int unstable = 0;
    for (int c = 1; c <= plant::ieej_variation_count(2); ++c)
      if (!margins(v2.plant_config, c, law).stable)
        ++unstable, std::printf("Ver.2 case %d: unstable\n", c);
    std::printf("Ver.2: %d of %d cases stable\n", plant::ieej_variation_count(2) - unstable,
                plant::ieej_variation_count(2));
    ok = ok && unstable == 0;
    return ok ? 0 : 3;
  } catch (const std::exception& e) {
    std::cerr << "servo design-follower: " << e.what() << "\n";
    return 2;
  }
}
