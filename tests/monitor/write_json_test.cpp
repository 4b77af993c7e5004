// monitor::write_json writes atomically: a write that fails part-way (here the file-size limit,
// RLIMIT_FSIZE, standing in for a full disk) leaves the previous file whole and no temporary file,
// and the error names the file and the system's error.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "monitor/summary.hpp"

namespace hddservo::monitor {
namespace {

namespace fs = std::filesystem;

TEST(WriteJson, AFailedWriteLeavesThePreviousFileWholeAndNamesTheFileAndTheError) {
  const fs::path dir =
      fs::temp_directory_path() / ("hddservo_write_json_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string path = (dir / "summary.json").string();
  write_json(path, nlohmann::json{{"passed", true}});
  const std::string before = [&] {
    std::ifstream in(path);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }();
  EXPECT_EQ(nlohmann::json::parse(before), (nlohmann::json{{"passed", true}}));

  // A document of 100 kB against a 4 kB limit: write(2) fails with EFBIG (SIGXFSZ ignored).
  nlohmann::json big = {{"failures", nlohmann::json::array()}};
  for (int i = 0; i < 2000; ++i)
    big["failures"].push_back("failure number " + std::to_string(i) + " of many");
  struct rlimit old_limit {};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old_limit), 0);
  const struct rlimit small = {4096, old_limit.rlim_max};
  auto* old_handler = signal(SIGXFSZ, SIG_IGN);
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string error;
  try {
    write_json(path, big);
  } catch (const std::runtime_error& e) {
    error = e.what();
  }
  setrlimit(RLIMIT_FSIZE, &old_limit);
  signal(SIGXFSZ, old_handler);

  EXPECT_EQ(error.rfind(path + ": cannot write (", 0), 0u) << error;
  EXPECT_NE(error.find(std::strerror(EFBIG)), std::string::npos) << error;
  std::ifstream in(path);
  const std::string after(std::istreambuf_iterator<char>(in), {});
  EXPECT_TRUE(after == before) << "the previous summary.json (" << before.size()
                               << " bytes) is now " << after.size() << " bytes";
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 1) << "no temporary file is left";
  fs::remove_all(dir);
}

}  // namespace
}  // namespace hddservo::monitor
