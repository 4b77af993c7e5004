// A real-time launch whose controller misses deadlines (an injected delay of its answers) against
// `servo sim --controller-misses-from` its summary: with the record of its misses replayed
// (scenario/controller_misses.hpp), the offline run is the live one bit for bit (digest: every
// measured position and control), on both placements:
//   - the controller on the plant's CPU above it (ieej_follow at 26.4 kHz): a late answer holds
//     the plant, which then runs the overdue ticks at once and publishes only the newest;
//   - the split placement (the skeleton demo, the controller on CPU 0): the plant publishes every
//     tick, and the late controller finds a backlog and answers its newest position.
// A run the replay cannot judge is skipped, saying why: the monitor lost messages (its trace is
// then not the run's), or the controller held a reference or refused a position (the VM starved
// the refgen or the transport: the replay's nodes always have every reference). Launched under
// tools/netns_run, one at a time (RUN_SERIAL).
#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "run_support.hpp"

namespace hddservo::integration {
namespace {

using nlohmann::json;

struct Launched {
  json live, offline;
  std::string skip;  // why the run cannot be judged ("" : judged)
};

Launched launch_and_replay(const std::string& name, const std::string& scenario,
                           const std::string& options) {
  const std::string dir = out_dir(name);
  Launched r;
  const int launched = run(kSrc + "/tools/netns_run " + kBin + "/hddservo_launch " + scenario +
                               " --quiet --no-report --out " + dir + "/live " + options,
                           dir + "/launch.txt");
  r.live = read_json(dir + "/live/summary.json");
  // Another launch on the machine holding the CPUs this one reserves (its shield): nothing ran.
  if (launched == 2 &&
      slurp(dir + "/launch.txt").find("available to this launch") != std::string::npos) {
    r.skip = "the launch could not reserve its CPUs: " + slurp(dir + "/launch.txt");
    return r;
  }
  EXPECT_TRUE(r.live.is_object()) << "status " << launched << ": " << slurp(dir + "/launch.txt");
  if (!r.live.is_object()) return r;
  EXPECT_TRUE(r.live["completed"].get<bool>()) << slurp(dir + "/launch.txt");
  const json& controller = r.live["timing"]["controller"];
  if (r.live["monitor_lost_samples"] != 0)
    r.skip = "the monitor lost " + r.live["monitor_lost_samples"].dump() + " samples";
  else if (controller["missing_inputs"] != 0)
    r.skip = "the controller held a missing reference " + controller["missing_inputs"].dump() +
             " times (the VM starved the refgen)";
  else if (controller["refused_inputs"] != 0)
    r.skip = "the controller refused " + controller["refused_inputs"].dump() + " inputs";
  // The duration as the launch ran it: the resolved scenario beside the summary.
  EXPECT_EQ(
      run(kBin + "/hddservo_sim " + dir + "/live/scenario.yaml --no-report --no-csv " +
              "--controller-misses-from " + dir + "/live/summary.json --out " + dir + "/offline",
          dir + "/sim.txt") == 2,
      false)
      << slurp(dir + "/sim.txt");
  r.offline = read_json(dir + "/offline/summary.json");
  EXPECT_TRUE(r.offline.is_object()) << slurp(dir + "/sim.txt");
  return r;
}

void expect_the_replay_is_the_run(const Launched& r) {
  ASSERT_TRUE(r.live.is_object() && r.offline.is_object());
  const json& replayed = r.offline["controller_misses_replayed"];
  ASSERT_TRUE(replayed.is_object()) << r.offline.dump().substr(0, 600);
  // The plant's deadline misses are in the live trace; the replay's plant makes its own.
  EXPECT_GT(r.live["control_misses"].get<int64_t>(), 0) << "the injected delay made no miss";
  EXPECT_EQ(r.offline["control_misses"], r.live["control_misses"]) << replayed.dump();
  EXPECT_EQ(r.offline["digest"], r.live["digest"])
      << "measured positions and controls differ from the replay: " << replayed.dump();
  EXPECT_EQ(r.offline["pes"], r.live["pes"]);
}

// 26.4 kHz (T = 37.9 us), the controller above the plant on CPU 1: every 97th answer 150 us late
// (about 4 periods).
TEST(ControllerMissesReplay, ALaunchOnTheSharedCpuWithLateAnswersIsItsReplayBitForBit) {
  const Launched r =
      launch_and_replay("misses_shared", kSrc + "/config/scenarios/ieej_follow.yaml",
                        "--duration 0.5 --inject-delay-every 97 --inject-delay-us 150");
  if (!r.skip.empty()) GTEST_SKIP() << r.skip;
  ASSERT_TRUE(r.live.is_object());
  expect_the_replay_is_the_run(r);
  EXPECT_GT(r.offline["controller_misses_replayed"]["late_answers"].get<int64_t>(), 0);
  EXPECT_GT(r.offline["controller_misses_replayed"]["unpublished_ticks"].get<int64_t>(), 0)
      << "the overdue ticks run at once, the newest published";
}

// The skeleton demo at 5 kHz (T = 200 us), the plant on CPU 1 and the controller on CPU 0: every
// 97th answer 600 us late (3 periods), so the controller finds positions waiting.
TEST(ControllerMissesReplay, ASplitLaunchWithLateAnswersIsItsReplayBitForBit) {
  const Launched r =
      launch_and_replay("misses_split", kSrc + "/config/scenarios/demo.yaml",
                        "--duration 1.5 --inject-delay-every 97 --inject-delay-us 600");
  if (!r.skip.empty()) GTEST_SKIP() << r.skip;
  ASSERT_TRUE(r.live.is_object());
  expect_the_replay_is_the_run(r);
  EXPECT_GT(r.offline["controller_misses_replayed"]["superseded_positions"].get<int64_t>(), 0)
      << "the late controller answers the newest of its backlog";
}

// `servo sim --controller FILE` runs the scenario with that law in place of the one it names: the
// same run as the scenario rewritten to name that file, and another run than the scenario's own
// law. A law file with a bad key is refused naming its file, line and key.
TEST(SimController, AnotherLawFileRunsInPlaceOfTheScenariosOwn) {
  const std::string scenario = kSrc + "/config/scenarios/demo_seek_ieej.yaml";
  const std::string law = kSrc + "/config/controllers/two_dof_ieej.yaml";
  const std::string with_other = out_dir("sim_controller_other"),
                    with_own = out_dir("sim_controller_own"),
                    rewritten = out_dir("sim_controller_rewritten");
  const std::string sim = kBin + "/hddservo_sim ";
  const std::string common = " --duration 0.3 --no-csv --no-report --out ";
  ASSERT_NE(
      run(sim + scenario + " --controller " + law + common + with_other, with_other + "/sim.txt"),
      2)
      << slurp(with_other + "/sim.txt");
  ASSERT_NE(run(sim + scenario + common + with_own, with_own + "/sim.txt"), 2)
      << slurp(with_own + "/sim.txt");
  // The scenario with its controller line naming the other law (and its plant by absolute path).
  std::string text = slurp(scenario);
  const auto replace = [&](const std::string& from, const std::string& to) {
    const size_t at = text.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
  };
  replace("../plants/ieej_v1.yaml", kSrc + "/config/plants/ieej_v1.yaml");
  replace("../controllers/two_dof_ieej_live.yaml", law);
  replace("../realtime/ieej_26k4.yaml", kSrc + "/config/realtime/ieej_26k4.yaml");
  { std::ofstream(rewritten + "/scenario.yaml") << text; }
  ASSERT_NE(run(sim + rewritten + "/scenario.yaml" + common + rewritten, rewritten + "/sim.txt"), 2)
      << slurp(rewritten + "/sim.txt");
  const json other = read_json(with_other + "/summary.json"),
             own = read_json(with_own + "/summary.json"),
             named = read_json(rewritten + "/summary.json");
  ASSERT_TRUE(other.is_object() && own.is_object() && named.is_object());
  EXPECT_EQ(other["law"], "two_dof");
  EXPECT_EQ(other["digest"], named["digest"]);
  EXPECT_NE(other["digest"], own["digest"]);

  const std::string bad_dir = out_dir("sim_controller_bad");
  { std::ofstream(bad_dir + "/law.yaml") << "law: two_dof\nlqr: {q_position: -1}\n"; }
  EXPECT_EQ(run(kBin + "/hddservo_sim " + scenario + " --controller " + bad_dir +
                    "/law.yaml --out " + bad_dir,
                bad_dir + "/sim.txt"),
            2);
  EXPECT_NE(slurp(bad_dir + "/sim.txt")
                .find(bad_dir + "/law.yaml:2: lqr.q_position: expected a number > 0, got -1"),
            std::string::npos)
      << slurp(bad_dir + "/sim.txt");
}

}  // namespace
}  // namespace hddservo::integration
