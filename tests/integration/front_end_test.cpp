// The shell front ends over the launcher: `servo spy`'s LCM URL (tools/spy), `servo demo
// --skeleton` with the user's --out (tools/demo), and `servo stress`'s exit status when its launch
// is refused or fails (tools/stress).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "run_support.hpp"
#include "transport/lcm_bus.hpp"

namespace hddservo::integration {
namespace {

std::string first_line(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

// The URL is the launch's own bus URL (transport/lcm_bus.hpp), so lcm-spy hears what the processes
// say: ttl=0 (nothing leaves the machine) and the 2 MB receive buffer, for the control bus of an
// LCM launch and for the bridge's observation bus of a shared-memory one (its folder has
// roudi.toml).
TEST(Spy, ItsUrlIsTheLaunchsBusUrlWithTtl0AndTheReceiveBufferForBothTransports) {
  const std::string dir = out_dir("spy_url");
  const std::string lcm_dir = dir + "/lcm", shm_dir = dir + "/shm";
  std::filesystem::create_directories(lcm_dir);
  std::filesystem::create_directories(shm_dir);
  std::ofstream(shm_dir + "/roudi.toml") << "[general]\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", kDefaultLcmUrl},
      {" --out " + lcm_dir, kDefaultLcmUrl},
      {" --out " + shm_dir, kDefaultObservationUrl}};
  for (const auto& [args, expected] : cases) {
    SCOPED_TRACE(args);
    const std::string log = dir + "/url.txt";
    ASSERT_EQ(run(kSrc + "/tools/spy " + kBuild + args + " --print-url", log), 0) << slurp(log);
    const std::string url = first_line(log);
    EXPECT_EQ(url, expected);
    EXPECT_NE(url.find("?ttl=0&"), std::string::npos) << url;
    EXPECT_NE(url.find("&recv_buf_size=2097152"), std::string::npos) << url;
  }
}

TEST(Demo, SkeletonWritesIntoTheUsersOutFolder) {
  const std::string dir = out_dir("demo_skeleton") + "/mine";
  const int status =
      run(kSrc + "/tools/netns_run " + kSrc + "/tools/demo " + kBuild + " --skeleton --out " + dir +
              " --lockstep --duration 0.2 --quiet --no-report",
          out_dir("demo_skeleton_log") + "/demo.txt");
  ASSERT_EQ(status, 0) << slurp(kBuild + "/test_out/demo_skeleton_log/demo.txt");
  const nlohmann::json summary = read_json(dir + "/summary.json");
  ASSERT_TRUE(summary.is_object());
  EXPECT_EQ(summary["samples"], 1000) << "0.2 s of config/scenarios/demo.yaml at 5 kHz";
}

// Every CPU's launch lock held by this test: the launch is refused (exit 3), and so is the stress
// run, with and without --fault.
TEST(Stress, ExitsWithTheLaunchsStatusWhenTheLaunchIsRefused) {
  const std::string dir = out_dir("stress_refused"), locks = dir + "/locks";
  std::filesystem::create_directories(locks);
  std::vector<int> held;
  for (long cpu = 0; cpu < sysconf(_SC_NPROCESSORS_CONF); ++cpu) {
    const int fd =
        open((locks + "/cpu" + std::to_string(cpu) + ".lock").c_str(), O_RDWR | O_CREAT, 0644);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(flock(fd, LOCK_EX | LOCK_NB), 0);
    held.push_back(fd);
  }
  for (const std::string extra : {"", " --fault kill:controller@0.5"}) {
    SCOPED_TRACE(extra);
    const std::string log = dir + "/stress.txt";
    const int status =
        run("HDDSERVO_LOCK_DIR=" + locks + " " + kSrc + "/tools/netns_run " + kSrc +
                "/tools/stress " + kBuild + " --out " + dir + "/run --duration 1 --no-load" + extra,
            log);
    EXPECT_EQ(status, 3) << slurp(log);
    EXPECT_NE(slurp(log).find("refused"), std::string::npos) << slurp(log);
  }
  for (int fd : held) close(fd);
}

// A launch that fails its criteria (demo.yaml's plant and law, 0.4 s of track following judged
// against a PES bound of 1e-9 track, which no noisy run meets): the stress run exits 1, and its
// stress.json row has that launch's verdict, controller misses, emulator stalls and effective rate,
// as its summary.json says.
TEST(Stress, ExitsOneWhenALaunchFailsItsCriteriaAndReportsItsRow) {
  const std::string dir = out_dir("stress_failed");
  const std::string scenario = dir + "/failing.yaml";
  std::ofstream(scenario)
      << "name: failing\nplant: " << kSrc << "/config/plants/skeleton_double_integrator.yaml\n"
      << "controller: " << kSrc << "/config/controllers/pd_lead_skeleton.yaml\n"
      << "refgen: { profile: min_jerk, max_acceleration: 5.0e7, acceleration_constant: 3.7449e9 }\n"
      << "disturbances: { sensor_noise_sigma: 0.015 }\nseed: 7\ninitial_position: 1000\n"
      << "duration_s: 0.4\nsettle_band: 0.3\ncriteria: { pes_3sigma_max: 1.0e-9 }\n"
      << "realtime: { time_scale: 1.0 }\n";
  const std::string log = dir + "/stress.txt";
  const int status = run("HDDSERVO_LOCK_DIR=" + dir + "/locks " + kSrc + "/tools/netns_run " +
                             kSrc + "/tools/stress " + kBuild + " --out " + dir +
                             "/run --duration 0 --no-load --scenario " + scenario,
                         log);
  EXPECT_EQ(status, 1) << slurp(log);
  const nlohmann::json report = read_json(dir + "/run/stress.json");
  ASSERT_TRUE(report.is_object()) << slurp(log);
  ASSERT_EQ(report["rows"].size(), 1u) << report.dump();
  const nlohmann::json& row = report["rows"][0];
  EXPECT_EQ(row["verdict"], "FAILED");
  EXPECT_EQ(row["exit"], 1);
  EXPECT_EQ(row["load"], "none");
  const nlohmann::json summary = read_json(dir + "/run/failing/none/summary.json");
  ASSERT_TRUE(summary.is_object()) << slurp(log);
  EXPECT_EQ(row["samples"], 2000) << "0.4 s at 5 kHz";
  EXPECT_EQ(row["control_misses"], summary["control_misses"]);
  EXPECT_EQ(row["emulator_stalls"], summary["plant"]["emulator_stalls"]);
  EXPECT_EQ(row["effective_rate_hz"], summary["rate"]["effective_hz"]);
  EXPECT_NEAR(row["nominal_rate_hz"].get<double>(), 5000.0, 1e-6);
  EXPECT_NE(slurp(log).find("| failing | none | FAILED |"), std::string::npos) << slurp(log);
}

}  // namespace
}  // namespace hddservo::integration
