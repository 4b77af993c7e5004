// law: plugin in `servo sim`: the example plugin (examples/pd_lead_plugin) runs the skeleton demo
// bit for bit as pd_lead does (trace digests), also through late answers where the plant applies
// the laws' control-ahead predictions; a plugin that allocates in update() fails the run naming it;
// a plugin built against another interface version stops `servo sim` before it starts, exit 2,
// naming the file and the version expected.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "controller/law_plugin_api.hpp"
#include "monitor/summary.hpp"
#include "plant/model.hpp"
#include "scenario/run.hpp"

namespace hddservo::scenario {
namespace {

const std::string kBin = HDD_BINARY_DIR;
const std::string kSrc = HDD_SOURCE_DIR;
const std::string kDemo = kSrc + "/examples/pd_lead_plugin/pd_lead_plugin_demo.yaml";

// The scenario's law file with its library taken from this build (the example names
// ../../build/...).
ScenarioSpec with_library(ScenarioSpec spec, const std::string& library) {
  YAML::Node node = YAML::Clone(spec.controller_config.node());
  node["library"] = library;
  spec.controller_config = Config(node, spec.controller_config.file(), "");
  return spec;
}

// Answers late as on a shared CPU, replayed (scenario/controller_misses.hpp): the answer to s, m
// periods late, in force from tick s + m + 1; the overdue ticks run at once and only the newest of
// them is published.
ControllerMissRecord late_answers(const std::vector<std::pair<int64_t, int64_t>>& late) {
  ControllerMissRecord r;
  r.source = "late answers";
  for (const auto& [s, m] : late) {
    r.controls.push_back({.seq = s, .delivered_after = s, .in_force_at = s + m + 1});
    if (m > 1) r.unpublished.emplace_back(s + 1, m - 1);
  }
  return r;
}

TEST(LawPluginSim, TheExamplePluginRunsTheDemoAsPdLeadBitForBit) {
  const ScenarioSpec plugin =
      with_library(load_scenario(kDemo), kBin + "/examples/pd_lead_plugin/libpd_lead_plugin.so");
  // A scenario of its own: a Config copy shares its YAML node, and assigning one writes through it.
  ScenarioSpec builtin = load_scenario(kDemo);
  builtin.controller_config = Config::load_file(kSrc + "/config/controllers/pd_lead_skeleton.yaml");
  const SimResult a = simulate(builtin), b = simulate(plugin);
  EXPECT_EQ(a.summary.as_json()["law"], "pd_lead");
  EXPECT_EQ(b.summary.as_json()["law"], "plugin:pd_lead_plugin");
  EXPECT_EQ(monitor::trace_digest(a.trace), monitor::trace_digest(b.trace));
  EXPECT_TRUE(b.summary.as_json()["passed"].get<bool>()) << b.summary.as_json()["failures"].dump();
  // Answers 3 and 7 periods late in following and 2 in the seek: the plant runs the predictions.
  const ControllerMissRecord late = late_answers({{2550, 3}, {4000, 7}, {6100, 2}});
  const SimResult c = simulate(builtin, &late), d = simulate(plugin, &late);
  EXPECT_EQ(monitor::trace_digest(c.trace), monitor::trace_digest(d.trace));
  EXPECT_NE(monitor::trace_digest(a.trace),
            monitor::trace_digest(c.trace));  // the misses changed the run
}

// The same on the IEEJ benchmark plant at 26.4 kHz
// (examples/pd_lead_plugin/pd_lead_plugin_ieej_follow.yaml against
// config/scenarios/ieej_follow_pd_lead.yaml, 1 s of track following with every benchmark
// disturbance), also through late answers: there neither law predicts (ieej_v1 is not a rigid
// body at low frequency: the plant holds), and both take the same gap rule.
TEST(LawPluginSim, TheExamplePluginRunsIeejFollowAsPdLeadBitForBit) {
  Overrides one_second;
  one_second.duration_s = 1.0;
  const ScenarioSpec plugin = with_library(
      load_scenario(kSrc + "/examples/pd_lead_plugin/pd_lead_plugin_ieej_follow.yaml", one_second),
      kBin + "/examples/pd_lead_plugin/libpd_lead_plugin.so");
  const ScenarioSpec builtin =
      load_scenario(kSrc + "/config/scenarios/ieej_follow_pd_lead.yaml", one_second);
  ASSERT_EQ(builtin.controller_config.string("law"), "pd_lead");
  const SimResult a = simulate(builtin), b = simulate(plugin);
  EXPECT_EQ(a.summary.as_json()["law"], "pd_lead");
  EXPECT_EQ(b.summary.as_json()["law"], "plugin:pd_lead_plugin");
  EXPECT_EQ(a.summary.as_json()["samples"], 26400);
  EXPECT_EQ(monitor::trace_digest(a.trace), monitor::trace_digest(b.trace));
  EXPECT_EQ(a.summary.as_json()["pes"]["total_3sigma"], b.summary.as_json()["pes"]["total_3sigma"]);
  EXPECT_TRUE(a.summary.as_json()["passed"].get<bool>()) << a.summary.as_json()["failures"].dump();
  const ControllerMissRecord late = late_answers({{5000, 3}, {12000, 7}, {20000, 1}});
  const SimResult c = simulate(builtin, &late), d = simulate(plugin, &late);
  EXPECT_EQ(monitor::trace_digest(c.trace), monitor::trace_digest(d.trace));
  EXPECT_NE(monitor::trace_digest(a.trace),
            monitor::trace_digest(c.trace));  // the misses changed the run
}

// A plugin law has one name: "plugin:" and the name its entry gives. `servo sim`'s summary (the law
// it built), the controller process's (ControlLaw::name(), which it logs and reports in its "ready"
// event) and the monitor's (scenario::law_name, which loads no law but reads the library's entry)
// say the same, and the summary names the library apart, as an absolute path.
TEST(LawPluginSim, SimAndMonitorNameThePluginAsTheControllerDoes) {
  Overrides short_run;
  short_run.duration_s = 0.05;
  const std::string library = kBin + "/examples/pd_lead_plugin/libpd_lead_plugin.so";
  const ScenarioSpec spec =
      load_scenario(kDemo, short_run);  // its law file names ../../build/...: relative
  const ScenarioSpec built_here = with_library(spec, library);
  const std::unique_ptr<plant::PlantModel> model = plant::make_plant_model(built_here.plant_config);
  const controller::LawContext ctx(model->design_model());
  const std::unique_ptr<controller::ControlLaw> law =
      controller::make_law(built_here.controller_config, ctx);
  EXPECT_EQ(law->name(), "plugin:pd_lead_plugin");  // the controller process's name
  EXPECT_EQ(law_name(built_here), law->name());     // the monitor's
  const SimResult r = simulate(built_here);
  EXPECT_EQ(r.summary.as_json()["law"], law->name());  // servo sim's
  EXPECT_EQ(r.summary.as_json()["law_library"],
            std::filesystem::path(library).lexically_normal().string());
  const monitor::RunInfo info = run_info(built_here, model->info(), law_name(built_here), "launch");
  EXPECT_EQ(info.law, "plugin:pd_lead_plugin");
  EXPECT_EQ(info.law_library, r.summary.as_json()["law_library"]);
  // Through the log's run_info event (what a replay reads) the library is kept.
  EXPECT_EQ(monitor::run_info_from_json(monitor::run_info_to_json(info, 2e-4, 10)).law_library,
            info.law_library);
  // The relative `library:` of the example's file resolves against the file's folder, absolutely.
  EXPECT_EQ(run_info(spec, model->info(), "x", "sim").law_library,
            (std::filesystem::path(kSrc) / "build/examples/pd_lead_plugin/libpd_lead_plugin.so")
                .lexically_normal()
                .string());
  // A built-in law has no library.
  ScenarioSpec builtin = load_scenario(kDemo, short_run);
  builtin.controller_config = Config::load_file(kSrc + "/config/controllers/pd_lead_skeleton.yaml");
  EXPECT_EQ(law_name(builtin), "pd_lead");
  EXPECT_FALSE(simulate(builtin).summary.as_json().contains("law_library"));
}

TEST(LawPluginSim, APluginThatAllocatesFailsTheRunByName) {
  Overrides short_run;
  short_run.duration_s = 0.2;
  const ScenarioSpec spec =
      with_library(load_scenario(kDemo, short_run), kBin + "/tests/libtest_allocating_plugin.so");
  YAML::Node node = YAML::Clone(spec.controller_config.node());
  node.remove("params");
  ScenarioSpec bare = spec;
  bare.controller_config = Config(node, "allocating.yaml", "");
  const SimResult r = simulate(bare);
  EXPECT_FALSE(r.summary.as_json()["passed"].get<bool>());
  const std::string failures = r.summary.as_json()["failures"].dump();
  EXPECT_NE(failures.find("plugin:allocating_plugin"), std::string::npos) << failures;
  EXPECT_NE(failures.find("heap allocations in update()"), std::string::npos) << failures;
}

// The scenario as run (DIR/scenario.yaml of a launch, which the processes load) names the library
// absolutely, so a law file's relative `library:` still finds it from the run's folder.
TEST(LawPluginSim, TheResolvedScenarioNamesTheLibraryAbsolutely) {
  namespace fs = std::filesystem;
  const ScenarioSpec spec = load_scenario(kDemo);
  ASSERT_EQ(spec.controller_config.string("library"),
            "../../build/examples/pd_lead_plugin/libpd_lead_plugin.so");
  const fs::path dir =
      fs::temp_directory_path() / ("hddservo_plugin_resolved_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "scenario.yaml") << resolved_scenario_yaml(spec);
  const ScenarioSpec back = load_scenario((dir / "scenario.yaml").string());
  const std::string library = back.controller_config.string("library");
  EXPECT_TRUE(fs::path(library).is_absolute()) << library;
  EXPECT_EQ(
      fs::path(library),
      (fs::path(kSrc) / "build/examples/pd_lead_plugin/libpd_lead_plugin.so").lexically_normal());
  fs::remove_all(dir);
}

int run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(LawPluginSim, AnotherInterfaceVersionStopsServoSimWithExitTwo) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() / ("hddservo_plugin_sim_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string lib = kBin + "/tests/libtest_other_version_plugin.so";
  std::ofstream(dir / "other.yaml") << "law: plugin\nlibrary: " << lib << "\n";
  const std::string log = (dir / "err.txt").string();
  EXPECT_EQ(
      run(kBin + "/tools/hddservo_sim " + kDemo + " --controller " + (dir / "other.yaml").string() +
          " --out " + (dir / "out").string() + " --no-report 2>" + log + " >/dev/null"),
      2);
  std::ifstream in(log);
  const std::string err((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(err.find(lib), std::string::npos) << err;
  EXPECT_NE(err.find("expected version " + std::to_string(HDDSERVO_LAW_PLUGIN_API_VERSION)),
            std::string::npos)
      << err;
  EXPECT_FALSE(fs::exists(dir / "out" / "summary.json"));  // nothing started
  fs::remove_all(dir);
}

}  // namespace
}  // namespace hddservo::scenario
