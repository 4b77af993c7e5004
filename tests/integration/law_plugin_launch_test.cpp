// law: plugin in a launch: the controller process loads the example plugin once at start-up, and a
// lockstep launch with it equals `servo sim` of pd_lead bit for bit (digest); a plugin that
// allocates in update() fails the launch on the controller loop's allocation count, and the
// controller's log names the plugin.
#include <gtest/gtest.h>

#include <regex>

#include "tests/integration/run_support.hpp"

namespace hddservo::integration {
namespace {

// The example's demo scenario with the plant and the law named absolutely and `law_file` as the
// law.
std::string scenario_with_law(const std::string& dir, const std::string& law_file) {
  std::string text = slurp(kSrc + "/examples/pd_lead_plugin/pd_lead_plugin_demo.yaml");
  text = std::regex_replace(text, std::regex("plant: \\.\\./\\.\\./config"),
                            "plant: " + kSrc + "/config");
  text = std::regex_replace(text, std::regex("controller: pd_lead_plugin\\.yaml"),
                            "controller: " + law_file);
  const std::string path = dir + "/scenario_in.yaml";
  std::ofstream(path) << text;
  return path;
}

TEST(LawPluginLaunch, ALockstepLaunchWithTheExamplePluginEqualsServoSimOfPdLead) {
  const std::string dir = out_dir("law_plugin_lockstep");
  const std::string law = dir + "/pd_lead_plugin.yaml";
  std::string text = slurp(kSrc + "/examples/pd_lead_plugin/pd_lead_plugin.yaml");
  text = std::regex_replace(text, std::regex("library: [^ ]+"),
                            "library: " + kBuild + "/examples/pd_lead_plugin/libpd_lead_plugin.so");
  std::ofstream(law) << text;
  const std::string plugin_scenario = scenario_with_law(dir, law);
  ASSERT_EQ(run(kSrc + "/tools/netns_run " + kBin + "/hddservo_launch " + plugin_scenario +
                    " --lockstep --quiet --no-report --duration 1 --out " + dir + "/launch",
                dir + "/launch.txt"),
            0)
      << slurp(dir + "/launch.txt");
  const std::string builtin_scenario = dir + "/builtin.yaml";
  std::ofstream(builtin_scenario) << std::regex_replace(
      slurp(plugin_scenario), std::regex("controller: .*"),
      "controller: " + kSrc + "/config/controllers/pd_lead_skeleton.yaml");
  ASSERT_EQ(run(kBin + "/hddservo_sim " + builtin_scenario + " --duration 1 --no-report --out " +
                    dir + "/sim",
                dir + "/sim.txt"),
            0)
      << slurp(dir + "/sim.txt");
  const nlohmann::json l = read_json(dir + "/launch/summary.json"),
                       s = read_json(dir + "/sim/summary.json");
  ASSERT_TRUE(l.is_object() && s.is_object());
  EXPECT_EQ(l["control_misses"], 0);
  EXPECT_EQ(l["digest"], s["digest"]) << "the plugin's launch differs from pd_lead's sim";
  EXPECT_EQ(s["law"], "pd_lead");
  // The launch's summary (the monitor's name) names the plugin as the controller process does.
  EXPECT_EQ(l["law"], "plugin:pd_lead_plugin");
  EXPECT_EQ(l["law_library"], kBuild + "/examples/pd_lead_plugin/libpd_lead_plugin.so");
  // The controller process's own name for its law: its "ready" event, "LAW on PLANT, ...".
  std::string ready;
  for (const auto& e : l["events"])
    if (e["process"] == "controller" && e["kind"] == "ready") ready = e["text"].get<std::string>();
  EXPECT_EQ(ready.rfind(l["law"].get<std::string>() + " on ", 0), 0u) << ready;
}

// The same on the IEEJ benchmark plant at 26.4 kHz: the example plugin's scenario
// (examples/pd_lead_plugin/pd_lead_plugin_ieej_follow.yaml) in a lockstep launch equals `servo sim`
// of config/scenarios/ieej_follow_pd_lead.yaml (pd_lead) bit for bit, over 1 s.
TEST(LawPluginLaunch, ALockstepIeejLaunchWithTheExamplePluginEqualsServoSimOfPdLead) {
  const std::string dir = out_dir("law_plugin_lockstep_ieej");
  const std::string law = dir + "/pd_lead_plugin_ieej.yaml";
  std::string text = slurp(kSrc + "/examples/pd_lead_plugin/pd_lead_plugin_ieej.yaml");
  text = std::regex_replace(text, std::regex("library: [^ ]+"),
                            "library: " + kBuild + "/examples/pd_lead_plugin/libpd_lead_plugin.so");
  std::ofstream(law) << text;
  std::string scenario = slurp(kSrc + "/examples/pd_lead_plugin/pd_lead_plugin_ieej_follow.yaml");
  // Its plant and its shared realtime block, named relative to examples/pd_lead_plugin/.
  scenario = std::regex_replace(scenario, std::regex("\\.\\./\\.\\./config/"), kSrc + "/config/");
  scenario = std::regex_replace(scenario, std::regex("controller: pd_lead_plugin_ieej\\.yaml"),
                                "controller: " + law);
  const std::string plugin_scenario = dir + "/scenario_in.yaml";
  std::ofstream(plugin_scenario) << scenario;
  ASSERT_EQ(run(kSrc + "/tools/netns_run " + kBin + "/hddservo_launch " + plugin_scenario +
                    " --lockstep --quiet --no-report --duration 1 --out " + dir + "/launch",
                dir + "/launch.txt"),
            0)
      << slurp(dir + "/launch.txt");
  ASSERT_EQ(run(kBin + "/hddservo_sim " + kSrc +
                    "/config/scenarios/ieej_follow_pd_lead.yaml --duration 1 --no-report --no-csv "
                    "--out " +
                    dir + "/sim",
                dir + "/sim.txt"),
            0)
      << slurp(dir + "/sim.txt");
  const nlohmann::json l = read_json(dir + "/launch/summary.json"),
                       s = read_json(dir + "/sim/summary.json");
  ASSERT_TRUE(l.is_object() && s.is_object());
  EXPECT_EQ(l["samples"], 26400);
  EXPECT_EQ(l["control_misses"], 0);
  EXPECT_EQ(l["digest"], s["digest"]) << "the plugin's lockstep launch differs from pd_lead's sim";
  EXPECT_EQ(l["law"], "plugin:pd_lead_plugin");
  EXPECT_EQ(s["law"], "pd_lead");
}

TEST(LawPluginLaunch, APluginThatAllocatesFailsTheLaunchAndIsNamed) {
  const std::string dir = out_dir("law_plugin_allocating");
  const std::string lib = kBuild + "/tests/libtest_allocating_plugin.so";
  const std::string law = dir + "/allocating.yaml";
  std::ofstream(law) << "law: plugin\nlibrary: " << lib << "\n";
  const std::string scenario = scenario_with_law(dir, law);
  EXPECT_NE(run(kSrc + "/tools/netns_run " + kBin + "/hddservo_launch " + scenario +
                    " --quiet --no-report --duration 0.3 --out " + dir + "/launch",
                dir + "/launch.txt"),
            0);
  const nlohmann::json summary = read_json(dir + "/launch/summary.json");
  ASSERT_TRUE(summary.is_object()) << slurp(dir + "/launch.txt");
  EXPECT_FALSE(summary["passed"].get<bool>());
  const std::string failures = summary["failures"].dump();
  EXPECT_NE(failures.find("controller: "), std::string::npos) << failures;
  EXPECT_NE(failures.find("heap allocations in the real-time loop (law plugin:allocating_plugin)"),
            std::string::npos)
      << failures;
  const std::string log = slurp(dir + "/launch/controller.log");
  EXPECT_NE(log.find("law plugin:allocating_plugin (" + lib + ")"), std::string::npos) << log;
}

}  // namespace
}  // namespace hddservo::integration
