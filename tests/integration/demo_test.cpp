// `servo demo` (tools/demo): the IEEJ benchmark plant at its real rate, each launch beside `servo
// sim` of the same scenario. Run here in lockstep, where a launch equals sim bit for bit, so every
// number the demo puts in its "live" column must be the one an independent `servo sim` of the
// scenario gives; and its bad options stop it before anything starts.
#include <gtest/gtest.h>

#include <string>

#include "run_support.hpp"

namespace hddservo::integration {
namespace {

TEST(Demo, InLockstepItsLiveColumnIsServoSimOfEachScenarioBitForBit) {
  const std::string dir = out_dir("demo");
  const int status = run(kSrc + "/tools/netns_run " + kSrc + "/tools/demo " + kBuild + " --out " +
                             dir + " --lockstep --duration 0.3 --quiet --no-report",
                         dir + "/demo.txt");
  ASSERT_EQ(status, 0) << slurp(dir + "/demo.txt");
  const nlohmann::json demo = read_json(dir + "/demo.json");
  ASSERT_TRUE(demo.is_object()) << slurp(dir + "/demo.txt");
  ASSERT_EQ(demo["parts"].size(), 2u);
  const std::pair<const char*, const char*> parts[] = {{"seek", "demo_seek_ieej.yaml"},
                                                       {"follow", "ieej_follow.yaml"}};
  for (size_t i = 0; i < 2; ++i) {
    const auto& part = demo["parts"][i];
    const std::string name = parts[i].first;
    SCOPED_TRACE(name);
    EXPECT_EQ(part["part"], name);
    EXPECT_TRUE(part["passed"].get<bool>()) << part["failures"].dump();
    EXPECT_EQ(part["samples"], 7920);  // 0.3 s at 26.4 kHz
    EXPECT_EQ(part["samples_expected"], 7920);
    // The independent answer: servo sim of the same scenario, run by this test.
    const std::string sim_dir = out_dir("demo_sim_" + name);
    ASSERT_EQ(run(kBin + "/hddservo_sim " + kSrc + "/config/scenarios/" + parts[i].second +
                      " --duration 0.3 --no-report --no-csv --out " + sim_dir,
                  sim_dir + "/sim.txt"),
              0)
        << slurp(sim_dir + "/sim.txt");
    const nlohmann::json sim = read_json(sim_dir + "/summary.json");
    EXPECT_EQ(part["pes_3sigma"]["live"].get<double>(), sim["pes"]["total_3sigma"].get<double>());
    EXPECT_EQ(part["pes_3sigma"]["sim"].get<double>(), sim["pes"]["total_3sigma"].get<double>());
    const nlohmann::json live = read_json(dir + "/" + name + "/summary.json");
    EXPECT_EQ(live["digest"], sim["digest"]) << "the launch's trace is sim's";
    ASSERT_EQ(part["seeks"].size(), sim["seeks"].size());
    for (size_t s = 0; s < sim["seeks"].size(); ++s) {
      const double sim_ms = sim["seeks"][s]["settling_time_s"].get<double>() * 1e3;
      EXPECT_EQ(part["seeks"][s]["settling_ms"]["live"].get<double>(), sim_ms) << "seek " << s + 1;
      EXPECT_EQ(part["seeks"][s]["settling_ms"]["sim"].get<double>(), sim_ms) << "seek " << s + 1;
    }
  }
  EXPECT_EQ(demo["parts"][0]["seeks"].size(), 2u) << "demo_seek_ieej's seeks at 0.05 and 0.15 s";
  const std::string text = slurp(dir + "/demo.txt");
  EXPECT_NE(text.find("live / sim 1.000"), std::string::npos) << text;
}

// `--scenario F --repeat N`: the given scenario in place of the two parts, N times;
// demo_series.json keeps every run, each part's live column again servo sim's (lockstep), and names
// the machine and the command.
TEST(Demo, RepeatedOnAGivenScenarioEveryRunIsKeptAndEachIsServoSim) {
  const std::string dir = out_dir("demo_series");
  const std::string scenario = kSrc + "/examples/pd_lead_plugin/pd_lead_plugin_ieej_follow.yaml";
  const int status = run(kSrc + "/tools/netns_run " + kSrc + "/tools/demo " + kBuild + " --out " +
                             dir + " --scenario " + scenario +
                             " --repeat 2 --lockstep --duration 0.1 --quiet --no-report",
                         dir + "/demo.txt");
  ASSERT_EQ(status, 0) << slurp(dir + "/demo.txt");
  const nlohmann::json series = read_json(dir + "/demo_series.json");
  ASSERT_TRUE(series.is_object()) << slurp(dir + "/demo.txt");
  ASSERT_EQ(series["runs"].size(), 2u);
  EXPECT_NE(series["machine"].get<std::string>().find("CPUs"), std::string::npos)
      << series["machine"];
  EXPECT_NE(series["command"].get<std::string>().find("--repeat 2"), std::string::npos)
      << series["command"];
  const std::string sim_dir = out_dir("demo_series_sim");
  ASSERT_EQ(run(kBin + "/hddservo_sim " + scenario + " --duration 0.1 --no-report --no-csv --out " +
                    sim_dir,
                sim_dir + "/sim.txt"),
            0)
      << slurp(sim_dir + "/sim.txt");
  const double sim_pes = read_json(sim_dir + "/summary.json")["pes"]["total_3sigma"].get<double>();
  for (size_t k = 0; k < 2; ++k) {
    SCOPED_TRACE("run " + std::to_string(k + 1));
    const auto& parts = series["runs"][k]["parts"];
    ASSERT_EQ(parts.size(), 1u);
    EXPECT_EQ(parts[0]["part"], "pd_lead_plugin_ieej_follow");
    EXPECT_TRUE(parts[0]["passed"].get<bool>()) << parts[0]["failures"].dump();
    EXPECT_EQ(parts[0]["pes_3sigma"]["live"].get<double>(), sim_pes);
    EXPECT_EQ(parts[0]["control_misses"], 0) << "lockstep never misses";
    EXPECT_TRUE(std::filesystem::exists(dir + "/run_" + std::to_string(k + 1) + "/demo.json"));
  }
  EXPECT_NE(slurp(dir + "/demo.txt").find("2 of 2 runs passed"), std::string::npos)
      << slurp(dir + "/demo.txt");
}

TEST(Demo, ABadOptionStopsItBeforeAnythingRuns) {
  const std::string dir = out_dir("demo_bad");
  EXPECT_EQ(run(kSrc + "/tools/demo " + kBuild + " --out " + dir + " --duration", dir + "/a.txt"),
            2);
  EXPECT_NE(slurp(dir + "/a.txt").find("--duration: expected a number of seconds"),
            std::string::npos)
      << slurp(dir + "/a.txt");
  // An option the launcher does not know: the first launch refuses it, and the second never starts.
  const int status = run(kSrc + "/tools/netns_run " + kSrc + "/tools/demo " + kBuild + " --out " +
                             dir + " --no-such-option",
                         dir + "/b.txt");
  EXPECT_NE(status, 0);
  EXPECT_NE(slurp(dir + "/b.txt").find("the seek launch wrote no summary"), std::string::npos)
      << slurp(dir + "/b.txt");
  EXPECT_FALSE(std::filesystem::exists(dir + "/follow")) << "the follow part must not have started";
  EXPECT_FALSE(std::filesystem::exists(dir + "/demo.json"));
  EXPECT_EQ(run(kSrc + "/tools/demo " + kBuild + " --out " + dir + " --repeat 0", dir + "/c.txt"),
            2);
  EXPECT_NE(
      slurp(dir + "/c.txt").find("--repeat: expected a whole number of runs, at least 1, got 0"),
      std::string::npos)
      << slurp(dir + "/c.txt");
  EXPECT_EQ(
      run(kSrc + "/tools/demo " + kBuild + " --out " + dir + " --scenario " + dir + "/none.yaml",
          dir + "/d.txt"),
      2);
  EXPECT_NE(slurp(dir + "/d.txt").find("none.yaml: no such file"), std::string::npos)
      << slurp(dir + "/d.txt");
}

}  // namespace
}  // namespace hddservo::integration
