#pragma once
// Helpers for the integration tests: running a command with its output in a file, reading what a
// run wrote, and a fresh output folder under the build tree.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace hddservo::integration {

inline const std::string kSrc = HDD_SOURCE_DIR;
inline const std::string kBuild = HDD_BINARY_DIR;
inline const std::string kBin = std::string(HDD_BINARY_DIR) + "/tools";

// Runs `cmd` through the shell with stdout and stderr to `log`; its exit status (-1: killed by a
// signal).
inline int run(const std::string& cmd, const std::string& log) {
  const int rc = std::system((cmd + " >" + log + " 2>&1").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

// The file's JSON, or null when it is missing or not JSON.
inline nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) return nullptr;
  return nlohmann::json::parse(in, nullptr, false);
}

inline std::string slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// BUILD/test_out/NAME, emptied.
inline std::string out_dir(const std::string& name) {
  const std::string d = kBuild + "/test_out/" + name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

}  // namespace hddservo::integration
