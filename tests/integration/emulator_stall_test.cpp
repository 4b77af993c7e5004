// The emulator's stalls are not the controller's deadline misses (plant/sample_clock.hpp;
// docs/timing.md, "Timing semantics"). A real-time launch of the demo scenario (5 kHz, the plant on
// CPU 1 and the controller on CPU 0):
//   - with the plant SIGSTOPped for 50 ms mid-run (the launcher's stop:plant fault; at --time-scale
//   5), the run counts one
//     emulator stall as long as the stop, skips no sample, and the controller misses nothing for
//     it: the live trace equals `servo sim` of the scenario bit for bit (digest), as wherever the
//     controller met its deadlines;
//   - with the plant and the controller both stopped for 50 ms, one stall and no controller's miss;
//     with the controller stopped alone, the controller's misses and no stall;
//   - with the controller's answer to every 500th sample delayed by 1 ms (5 periods), the
//   controller
//     counts its late answers, the plant its misses, and none of them is an emulator stall.
// Launched under tools/netns_run, one at a time (RUN_SERIAL). A loaded VM can add misses of its
// own; the assertions are on what the injected fault must do.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "run_support.hpp"

namespace hddservo::integration {
namespace {

using nlohmann::json;

json launch_demo(const std::string& name, const std::string& extra) {
  const std::string dir = out_dir(name);
  const int status =
      run(kSrc + "/tools/netns_run " + kBin + "/hddservo_launch " + kSrc +
              "/config/scenarios/demo.yaml --quiet --no-report --duration 1.5 --out " + dir + " " +
              extra,
          dir + "/launch.txt");
  const json s = read_json(dir + "/summary.json");
  EXPECT_TRUE(s.is_object()) << "status " << status << ": " << slurp(dir + "/launch.txt");
  return s;
}

// trace.csv's control_missed column (the monitor's trace: seq, t_s, ..., control_missed last), by
// seq.
std::vector<int> missed_by_seq(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  std::vector<int> missed;
  while (std::getline(in, line)) missed.push_back(line.empty() ? 0 : line.back() - '0');
  return missed;
}

int misses_in(const std::vector<int>& missed, int64_t from, int64_t to) {
  int n = 0;
  for (int64_t k = std::max<int64_t>(from, 0); k <= to && k < static_cast<int64_t>(missed.size());
       ++k)
    n += missed[static_cast<size_t>(k)];
  return n;
}

// `servo sim` of the demo scenario's 1.5 s; with `misses_from` (a launch's summary.json), with that
// launch's record of controller misses replayed (`--controller-misses-from`).
json sim_demo(const std::string& name, const std::string& misses_from = "") {
  const std::string dir = out_dir(name);
  const std::string replay = misses_from.empty() ? "" : " --controller-misses-from " + misses_from;
  EXPECT_EQ(run(kBin + "/hddservo_sim " + kSrc +
                    "/config/scenarios/demo.yaml --duration 1.5 --no-report --no-csv --out " + dir +
                    replay,
                dir + "/sim.txt"),
            0)
      << slurp(dir + "/sim.txt");
  return read_json(dir + "/summary.json");
}

// At --time-scale 5 (1 ms a period on the wall, so that the loaded VM's own lateness of the
// controller on CPU 0 rarely reaches a deadline): the stop is 0.01 s of run time, 50 ms on the
// wall.
TEST(EmulatorStall, APlantStoppedFor50msIsOneStallOfThatLengthAndTheRunStillEqualsServoSim) {
  const std::string dir = kBuild + "/test_out/stall_stop_plant";
  const json s = launch_demo("stall_stop_plant", "--time-scale 5 --fault stop:plant@0.8+0.01");
  ASSERT_TRUE(s.is_object());
  ASSERT_EQ(s["faults"]["process"].size(), 1u) << s["faults"].dump();
  const json& f = s["faults"]["process"][0];
  ASSERT_TRUE(f["done"].get<bool>() && f["resumed"].get<bool>()) << f.dump();
  // The launcher reports run seconds; on the wall they last 5 times longer.
  const double stopped_s = 5.0 * (f["resumed_at_s"].get<double>() - f["done_at_s"].get<double>());
  const json& plant = s["plant"];
  ASSERT_TRUE(plant.contains("emulator_stalls")) << plant.dump();
  EXPECT_GE(plant["emulator_stalls"].get<int64_t>(), 1);
  ASSERT_GE(plant["emulator_stall_longest"].size(), 1u);
  const json& longest = plant["emulator_stall_longest"][0];
  // The world waited as long as the plant was stopped, within the launcher's and the VM's
  // scheduling (10 ms), at the sample of the stop: 0.8 s of the launcher's clock = sample 4,000,
  // within the launcher's 50 ms poll (10 samples here) and 60 samples in all, less one sample per
  // T' = 1 ms of wall time the world waited in the VM's own stalls before it (each dilated time, so
  // the wall clock ran ahead of the sample index by their length). The stalls after the stop are in
  // that sum too, so it bounds the shift from above.
  EXPECT_NEAR(longest["wall_s"].get<double>(), stopped_s, 0.01) << plant.dump();
  const int64_t at = longest["seq"].get<int64_t>();
  const double other_stalls_s =
      plant["emulator_stall_wall_s"].get<double>() - longest["wall_s"].get<double>();
  EXPECT_LE(static_cast<double>(at), 4000.0 + 60.0) << plant.dump();
  EXPECT_GE(static_cast<double>(at), 4000.0 - 1000.0 * other_stalls_s - 60.0) << plant.dump();
  EXPECT_DOUBLE_EQ(plant["emulator_stall_max_s"].get<double>(), longest["wall_s"].get<double>());
  if (plant["emulator_stall_longest"].size() > 1) {
    EXPECT_LT(plant["emulator_stall_longest"][1]["wall_s"].get<double>(), 0.5 * stopped_s)
        << "one stall of about the stop";
  }
  // Nothing skipped, and no controller's miss from the stop: none around its sample in the
  // monitor's trace.
  EXPECT_EQ(s["skipped_samples"], 0);
  EXPECT_EQ(s["samples"], 7500);
  EXPECT_EQ(s["faults"]["observed"]["plant"]["skipped"], 0);
  EXPECT_EQ(misses_in(missed_by_seq(dir + "/trace.csv"), at - 5, at + 50), 0)
      << "the plant's stall is not the controller's miss";
  EXPECT_EQ(s["timing"]["plant"]["allocations"], 0);
  // summary.json's `rate`: the plant's 7,500 samples over its loop's wall time. The clock waits out
  // each stall (t_0 += the stall) and otherwise ticks every T' = 1 ms, so that wall time is 7,500
  // T' plus the stalls' total, within the last sample's lateness and the launcher's stop (20 ms);
  // the 50 ms stop alone takes the effective rate at least 0.5 % under the nominal 1000 Hz.
  const json& rate = s["rate"];
  ASSERT_TRUE(rate.is_object() && rate["effective_hz"].is_number()) << s.dump().substr(0, 400);
  EXPECT_NEAR(rate["nominal_hz"].get<double>(), 1000.0, 1e-9);
  EXPECT_EQ(rate["loop_samples"], 7500);
  const double stall_wall_s = plant["emulator_stall_wall_s"].get<double>();
  EXPECT_NEAR(rate["loop_wall_s"].get<double>(), 7.5 + stall_wall_s, 0.02) << rate.dump();
  EXPECT_NEAR(rate["effective_hz"].get<double>(), 7500.0 / (7.5 + stall_wall_s), 3.0)
      << rate.dump();
  EXPECT_LT(rate["effective_over_nominal"].get<double>(), 1.0 - 0.04 / 7.55) << rate.dump();
  EXPECT_EQ(rate["emulator_stalls"], plant["emulator_stalls"]);
  EXPECT_EQ(rate["control_misses"], s["control_misses"]);
  // Where the controller met every deadline the live run is `servo sim` bit for bit, the stall
  // included. Where the VM made the controller late elsewhere, it is `servo sim` with the run's
  // record of those misses replayed: the stall still changes no sample.
  const bool missed = s["control_misses"] != 0;
  const json sim = sim_demo("stall_stop_plant_sim", missed ? dir + "/summary.json" : std::string());
  ASSERT_TRUE(sim.is_object());
  EXPECT_EQ(s["digest"], sim["digest"])
      << "measured positions and controls differ from sim"
      << (missed ? " with the run's controller misses replayed" : "");
  EXPECT_EQ(s["pes"], sim["pes"]);
}

// Both stopped (the controller first, then the plant, resumed in the same order within the
// launcher's one poll: a host freezing the VM, or a stopped process group): nothing in the emulated
// world was late, so it is one stall of about the stop and no controller's miss, whichever answer
// the stop caught half made. At 1 ms a period the stop catches an answer half made (the case the
// hold decides) in few launches: the rule itself, on that sequence, is
// tests/plant/sample_clock_test.cpp's.
TEST(EmulatorStall, PlantAndControllerStoppedTogetherAreOneStallAndNoControllersMiss) {
  const std::string dir = kBuild + "/test_out/stall_stop_both";
  const json s =
      launch_demo("stall_stop_both",
                  "--time-scale 5 --fault stop:controller@0.8+0.01 --fault stop:plant@0.8+0.01");
  ASSERT_TRUE(s.is_object());
  ASSERT_EQ(s["faults"]["process"].size(), 2u) << s["faults"].dump();
  for (const json& f : s["faults"]["process"])
    ASSERT_TRUE(f["done"].get<bool>() && f["resumed"].get<bool>()) << f.dump();
  const json& plant_stop = s["faults"]["process"][1];
  ASSERT_EQ(plant_stop["process"], "plant");
  const double stopped_s =
      5.0 * (plant_stop["resumed_at_s"].get<double>() - plant_stop["done_at_s"].get<double>());
  const json& plant = s["plant"];
  ASSERT_GE(plant["emulator_stall_longest"].size(), 1u) << plant.dump();
  const json& longest = plant["emulator_stall_longest"][0];
  EXPECT_NEAR(longest["wall_s"].get<double>(), stopped_s, 0.01) << plant.dump();
  const int64_t at = longest["seq"].get<int64_t>();
  EXPECT_NEAR(static_cast<double>(at), 4000.0, 60.0) << plant.dump();
  EXPECT_EQ(s["skipped_samples"], 0);
  EXPECT_EQ(misses_in(missed_by_seq(dir + "/trace.csv"), at - 5, at + 50), 0)
      << "a stall that froze the controller with the plant is not the controller's miss: "
      << s["gaps"].dump();
}

// The controller stopped alone for 50 ms: the plant runs on and every period it had no answer for
// is the controller's miss (50 periods at 1 ms), none of them an emulator stall.
TEST(EmulatorStall, AControllerStoppedAloneIsTheControllersMisses) {
  const std::string dir = kBuild + "/test_out/stall_stop_controller";
  const json s =
      launch_demo("stall_stop_controller", "--time-scale 5 --fault stop:controller@0.8+0.01");
  ASSERT_TRUE(s.is_object());
  ASSERT_EQ(s["faults"]["process"].size(), 1u) << s["faults"].dump();
  const json& f = s["faults"]["process"][0];
  ASSERT_TRUE(f["done"].get<bool>() && f["resumed"].get<bool>()) << f.dump();
  const double stopped_s = 5.0 * (f["resumed_at_s"].get<double>() - f["done_at_s"].get<double>());
  const int64_t from = std::llround(f["done_at_s"].get<double>() / 2e-4);  // demo.yaml: T = 0.2 ms
  // Within the launcher's scheduling (10 ms: 10 periods) of the stop's 50.
  EXPECT_GE(misses_in(missed_by_seq(dir + "/trace.csv"), from - 20, from + 80), 40)
      << s["gaps"].dump();
  for (const json& stall : s["plant"]["emulator_stall_longest"])
    EXPECT_LT(stall["wall_s"].get<double>(), 0.5 * stopped_s)
        << "the controller's stop is no emulator stall: " << stall.dump();
  EXPECT_EQ(s["skipped_samples"], 0);
}

TEST(EmulatorStall, AnInjectedControllerDelayIsCountedAsTheControllersMissesAndNeverAsAStall) {
  const std::string dir = kBuild + "/test_out/stall_inject_delay";
  const json s =
      launch_demo("stall_inject_delay", "--inject-delay-every 500 --inject-delay-us 1000");
  ASSERT_TRUE(s.is_object());
  // Answers to 0, 500, ..., 7,000: 15 delayed by 1 ms, five periods each; the controller counts
  // them late.
  EXPECT_GE(s["timing"]["controller"]["deadline_misses"].get<int64_t>(), 15)
      << s["timing"]["controller"].dump();
  // The plant counts the periods each late answer missed, right after the delayed sample (500 n + 1
  // ..).
  // Where the VM also held the plant next to a delayed answer, the world waited that long (the
  // hold, plant/sample_clock.hpp) and fewer of the delay's periods are the controller's: such an
  // answer is not judged here, but most of the fourteen must be.
  const std::vector<int> missed = missed_by_seq(dir + "/trace.csv");
  ASSERT_EQ(missed.size(), 7500u);
  ASSERT_TRUE(s["plant"].contains("emulator_stall_longest")) << s["plant"].dump();
  const auto held_near = [&](int64_t k) {
    for (const json& stall : s["plant"]["emulator_stall_longest"])
      if (const int64_t q = stall["seq"].get<int64_t>(); q >= k - 5 && q <= k + 8) return true;
    return false;
  };
  int judged = 0;
  for (int64_t n = 1; n <= 14; ++n) {
    if (held_near(500 * n)) continue;
    ++judged;
    EXPECT_GE(misses_in(missed, 500 * n + 1, 500 * n + 8), 3) << "delayed answer to " << 500 * n;
  }
  EXPECT_GE(judged, 10) << "the VM held the plant next to most delayed answers: "
                        << s["plant"].dump();
  // None of them is an emulator stall: no stall at a delayed sample among the longest (a 1 ms delay
  // taken for a stall would be one of the longest: this VM's own stalls of the plant are mostly
  // shorter).
  ASSERT_TRUE(s["plant"].contains("emulator_stalls")) << s["plant"].dump();
  // The 1 ms delay booked as a stall would be one of about its length, at the samples right after
  // the delayed one; the VM's own stalls (0.2 to 0.6 ms in idle runs) land there by chance in about
  // one run in ten, so a stall counts against the rule only with at least half the delay's length.
  for (const json& stall : s["plant"]["emulator_stall_longest"]) {
    const int64_t k = stall["seq"].get<int64_t>() % 500;
    const bool as_long_as_the_delay = stall["wall_s"].get<double>() >= 0.5e-3;
    EXPECT_TRUE(k > 8 || k == 0 || !as_long_as_the_delay)
        << "a stall at the delayed answer's sample: " << stall.dump();
  }
  EXPECT_EQ(s["skipped_samples"], 0);
  EXPECT_EQ(s["samples"], 7500);
  EXPECT_EQ(s["timing"]["plant"]["allocations"], 0);
  EXPECT_EQ(s["timing"]["controller"]["allocations"], 0);
}

}  // namespace
}  // namespace hddservo::integration
