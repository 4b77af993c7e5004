// The shell front ends over the launcher: `servo spy`'s LCM URL (tools/spy), `servo demo --skeleton`
// with the user's --out (tools/demo), and `servo stress`'s exit status when its launch is refused
// (tools/stress).
#include <gtest/gtest.h>
#include <fcntl.h>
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

// The URL is the launch's own bus URL (transport/lcm_bus.hpp), so lcm-spy hears what the processes say:
// ttl=0 (nothing leaves the machine) and the 2 MB receive buffer, for the control bus of an LCM launch
// and for the bridge's observation bus of a shared-memory one (its folder has roudi.toml).
TEST(Spy, ItsUrlIsTheLaunchsBusUrlWithTtl0AndTheReceiveBufferForBothTransports) {
  const std::string dir = out_dir("spy_url");
  const std::string lcm_dir = dir + "/lcm", shm_dir = dir + "/shm";
  std::filesystem::create_directories(lcm_dir);
  std::filesystem::create_directories(shm_dir);
  std::ofstream(shm_dir + "/roudi.toml") << "[general]\n";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", kDefaultLcmUrl}, {" --out " + lcm_dir, kDefaultLcmUrl}, {" --out " + shm_dir, kDefaultObservationUrl}};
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
  const int status = run(kSrc + "/tools/netns_run " + kSrc + "/tools/demo " + kBuild + " --skeleton --out " + dir +
                             " --lockstep --duration 0.2 --quiet --no-report",
                         out_dir("demo_skeleton_log") + "/demo.txt");
  ASSERT_EQ(status, 0) << slurp(kBuild + "/test_out/demo_skeleton_log/demo.txt");
  const nlohmann::json summary = read_json(dir + "/summary.json");
  ASSERT_TRUE(summary.is_object());
  EXPECT_EQ(summary["samples"], 1000) << "0.2 s of config/scenarios/demo.yaml at 5 kHz";
}

// Every CPU's launch lock held by this test: the launch is refused (exit 3), and so is the stress run,
// with and without --fault.
TEST(Stress, ExitsWithTheLaunchsStatusWhenTheLaunchIsRefused) {
  const std::string dir = out_dir("stress_refused"), locks = dir + "/locks";
  std::filesystem::create_directories(locks);
  std::vector<int> held;
  for (long cpu = 0; cpu < sysconf(_SC_NPROCESSORS_CONF); ++cpu) {
    const int fd = open((locks + "/cpu" + std::to_string(cpu) + ".lock").c_str(), O_RDWR | O_CREAT, 0644);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(flock(fd, LOCK_EX | LOCK_NB), 0);
    held.push_back(fd);
  }
  for (const std::string extra : {"", " --fault kill:controller@0.5"}) {
    SCOPED_TRACE(extra);
    const std::string log = dir + "/stress.txt";
    const int status = run("HDDSERVO_LOCK_DIR=" + locks + " " + kSrc + "/tools/netns_run " + kSrc + "/tools/stress " + kBuild +
                               " --out " + dir + "/run --duration 1 --no-load" + extra,
                           log);
    EXPECT_EQ(status, 3) << slurp(log);
    EXPECT_NE(slurp(log).find("refused"), std::string::npos) << slurp(log);
  }
  for (int fd : held) close(fd);
}

}  // namespace
}  // namespace hddservo::integration
