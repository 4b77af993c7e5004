// The reference-generator process refuses bad seek commands with an event that says why, and goes
// on. Runs the real process over LCM; needs the private network namespace that `./servo test` gives
// ctest.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <limits>
#include <vector>

#include "common/rt_loop.hpp"
#include "hddservo/event_t.hpp"
#include "hddservo/position_t.hpp"
#include "hddservo/seek_command_t.hpp"
#include "scenario/run.hpp"
#include "scenario/scenario.hpp"
#include "transport/lcm_bus.hpp"

namespace {

using namespace hddservo;
using EventHandler = std::function<void(const hddservo::event_t*, const char*, int64_t)>;

TEST(RefgenProcess, RefusesBadSeekCommandsWithAReasonAndKeepsRunning) {
  const char* in_ns = std::getenv("HDDSERVO_IN_NETNS");
  if (in_ns == nullptr || std::string(in_ns) != "1")
    GTEST_SKIP() << "needs a private network namespace: run under tools/netns_run";
  const std::string refgen = std::string(HDD_BINARY_DIR) + "/hddservo_refgen";
  // Alone, without a launch's RouDi: its hot channels on LCM (the seek commands are LCM either
  // way). A process takes the launch's resolved scenario, so the override is in the file it is
  // given, as a launch writes it.
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("hdd_refgen_cmds_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string scenario = (dir / "scenario.yaml").string();
  scenario::Overrides over_lcm;
  over_lcm.transport = "lcm";
  scenario::write_resolved_scenario(
      scenario, scenario::load_scenario(std::string(HDD_SOURCE_DIR) + "/config/scenarios/demo.yaml",
                                        over_lcm));
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    execl(refgen.c_str(), refgen.c_str(), scenario.c_str(), "--no-rt", static_cast<char*>(nullptr));
    _exit(127);
  }
  LcmBus bus("test");
  std::vector<hddservo::event_t> events;
  TypedSubscription<hddservo::event_t, EventHandler> sub(
      bus, channel::event, [&](const hddservo::event_t* e, const char*, int64_t) {
        if (e != nullptr && e->process == "refgen") events.push_back(*e);
      });
  auto wait_for = [&](const std::string& kind, int64_t id,
                      double seconds) -> const hddservo::event_t* {
    const int64_t until = monotonic_ns() + static_cast<int64_t>(seconds * 1e9);
    while (monotonic_ns() < until) {
      for (const auto& e : events)
        if (e.kind == kind && (id < 0 || e.ref_id == id)) return &e;
      bus.handle_timeout(20);
    }
    return nullptr;
  };
  ASSERT_NE(wait_for("ready", -1, 10.0), nullptr) << "the refgen did not start";

  hddservo::seek_command_t cmd{};
  cmd.sender_id = kLauncher;
  cmd.start_seq = 100;
  cmd.seq = 1;
  cmd.target = 250000.0;  // the demo plant's stroke is [0, 100000] tracks
  bus.lcm().publish(channel::seek_command, &cmd);
  const hddservo::event_t* beyond = wait_for("seek_rejected", 1, 5.0);
  ASSERT_NE(beyond, nullptr);
  EXPECT_NE(beyond->text.find("outside the stroke [0, 100000]"), std::string::npos) << beyond->text;

  cmd.seq = 2;
  cmd.target = std::numeric_limits<double>::quiet_NaN();
  bus.lcm().publish(channel::seek_command, &cmd);
  const hddservo::event_t* nan = wait_for("seek_rejected", 2, 5.0);
  ASSERT_NE(nan, nullptr);
  EXPECT_NE(nan->text.find("not a finite number"), std::string::npos) << nan->text;

  hddservo::position_t wrong{};  // a message of another type on the command channel
  bus.lcm().publish(channel::seek_command, &wrong);
  const hddservo::event_t* type = wait_for("seek_rejected", 0, 5.0);
  ASSERT_NE(type, nullptr);
  EXPECT_NE(type->text.find("not a hddservo.seek_command_t"), std::string::npos) << type->text;

  cmd.seq = 3;
  cmd.target = 1200.0;  // and a good one is still accepted afterwards
  bus.lcm().publish(channel::seek_command, &cmd);
  const hddservo::event_t* ok = wait_for("seek_accepted", 3, 5.0);
  ASSERT_NE(ok, nullptr);
  EXPECT_NE(ok->text.find("from 1000 to 1200"), std::string::npos) << ok->text;

  kill(pid, SIGTERM);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << "the refgen must stop cleanly on SIGTERM";
  std::filesystem::remove_all(dir);
}

}  // namespace
