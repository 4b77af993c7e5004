// 2-DOF seeks with the shim profile on ieej_v1 (config/scenarios/shim_seek_ieej.yaml), offline.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "scenario/run.hpp"
#include "scenario/scenario.hpp"

namespace hddservo::scenario {
namespace {

const std::string kRoot = HDD_SOURCE_DIR;

// Measured (`servo sim config/scenarios/shim_seek_ieej.yaml`): settle 0.27 / 0.99 / 1.55 / 2.80
// / 6.06 ms, overshoot 0.095 / 0.075 / 0.065 / 0.037 / 0.034 track, no saturation. Asserted: every
// seek settles in the scenario's 7 ms with overshoot inside the 0.1-track band, and never saturates
// the 1 A amplifier.
TEST(TwoDofSeek, EverySeekOnIeejV1SettlesInsideTheBandWithoutSaturating) {
  const SimResult r = simulate(load_scenario(kRoot + "/config/scenarios/shim_seek_ieej.yaml"));
  ASSERT_EQ(r.summary.as_json()["seeks"].size(), 5u);
  for (const auto& s : nlohmann::json(r.summary.as_json()["seeks"])) {
    ASSERT_TRUE(s["settled"].get<bool>()) << s.dump();
    EXPECT_LT(s["settling_time_s"].get<double>(), 0.007) << s.dump();
    EXPECT_LT(s["overshoot"].get<double>(), 0.1) << s.dump();
  }
  EXPECT_EQ(r.summary.as_json()["saturated_samples"].get<int64_t>(), 0);
  EXPECT_TRUE(r.summary.as_json()["passed"].get<bool>()) << r.summary.as_json()["failures"].dump();
}

// The notches are what makes the rigid-body design usable: without them the feedback destabilises
// the lightly damped arm modes (measured: no seek settles, overshoot 67 to 268 tracks, 1144
// saturated samples).
TEST(TwoDofSeek, WithoutTheNotchesTheFeedbackDestabilisesTheArmModes) {
  YAML::Node law =
      YAML::Clone(Config::load_file(kRoot + "/config/controllers/two_dof_ieej.yaml").node());
  law.remove("notches");
  const std::string law_path =
      kRoot + "/config/controllers/.two_dof_no_notch_" + std::to_string(::getpid()) + ".yaml";
  const std::string scn_path =
      kRoot + "/config/scenarios/.shim_no_notch_" + std::to_string(::getpid()) + ".yaml";
  {
    std::ofstream(law_path) << law;
    YAML::Node scn =
        YAML::Clone(Config::load_file(kRoot + "/config/scenarios/shim_seek_ieej.yaml").node());
    scn["controller"] = "../controllers/" + std::filesystem::path(law_path).filename().string();
    std::ofstream(scn_path) << scn;
  }
  SimResult r;
  try {
    r = simulate(load_scenario(scn_path));
  } catch (...) {
    std::filesystem::remove(law_path);
    std::filesystem::remove(scn_path);
    throw;
  }
  std::filesystem::remove(law_path);
  std::filesystem::remove(scn_path);
  EXPECT_FALSE(r.summary.as_json()["passed"].get<bool>());
  double worst = 0.0;
  for (const auto& seek : nlohmann::json(r.summary.as_json()["seeks"]))
    worst = std::max(worst, seek["overshoot"].get<double>());
  EXPECT_GT(worst, 10.0);
}

}  // namespace
}  // namespace hddservo::scenario
