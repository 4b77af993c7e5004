// The monitor's outputs (processes/live_monitor.hpp, MonitorOutputs): a message about a pinned
// folder's file names the folder as the user named it, every time it occurs.
#include <gtest/gtest.h>

#include <filesystem>

#include "processes/live_monitor.hpp"

namespace hddservo {
namespace {

TEST(MonitorOutputs, APinnedFolderIsNamedAsTheUserNamedItEveryTimeItOccurs) {
  MonitorOutputs o;
  o.shown_as = {{"/proc/self/fd/7", "/tmp/run"}, {"/proc/self/fd/8", "logs"}};
  EXPECT_EQ(o.as_user_named(
                "/proc/self/fd/7/summary.json: No space left (/proc/self/fd/7/summary.json.tmp); "
                "/proc/self/fd/8/run.lcmlog"),
            "/tmp/run/summary.json: No space left (/tmp/run/summary.json.tmp); logs/run.lcmlog");
  EXPECT_EQ(o.as_user_named("/proc/self/fd/77/x"),
            "/proc/self/fd/77/x");  // another descriptor's folder
}

TEST(MonitorOutputs, WithoutPinningTheFoldersAreTheUsersAndTheOutputFolderIsCreated) {
  const std::string dir = ::testing::TempDir() + "monitor_outputs_test/out";
  const MonitorOutputs o = MonitorOutputs::prepare(dir, dir + "/run.lcmlog", false);
  EXPECT_TRUE(std::filesystem::is_directory(dir));
  EXPECT_EQ(o.out_dir, dir);
  EXPECT_EQ(o.log_path, dir + "/run.lcmlog");
  EXPECT_TRUE(o.shown_as.empty());
}

}  // namespace
}  // namespace hddservo
