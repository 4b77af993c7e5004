// libFuzzer target: the scenario loader. YAML text -> scenario::load_scenario -> build_parts (what
// `servo launch` and `servo sim` do before anything starts). The text is written as
// <tmp>/config/scenarios/fuzz.yaml next to links to the repository's config/plants,
// config/controllers and data/, so the seeds' relative includes ("../plants/ieej_v1.yaml") resolve
// as in the real tree. Invariant: bad input is refused with a ConfigError (file, line, key, what
// was expected) and nothing else: any other exception escaping, a crash or a hang is a finding.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "tests/fuzz/fuzz_frames.hpp"

using namespace hddservo;
namespace fs = std::filesystem;

namespace {

std::string scenario_path() {
  static const std::string path = [] {
    const fs::path root = fs::temp_directory_path() / ("hddservo_fuzz_" + std::to_string(getpid()));
    fs::create_directories(root / "config" / "scenarios");
    for (const char* d : {"config/plants", "config/controllers", "data"}) {
      std::error_code ec;
      fs::create_directory_symlink(fs::path(HDD_SOURCE_DIR) / d, root / d, ec);
    }
    return (root / "config" / "scenarios" / "fuzz.yaml").string();
  }();
  return path;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = scenario_path();
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  try {
    const scenario::ScenarioSpec spec = scenario::load_scenario(path);
    // Long runs are refused by nothing but memory: the parts are what is fuzzed here, not the run.
    scenario::build_parts(spec);
  } catch (const ConfigError&) {
    // the expected refusal of bad input
  }
  return 0;
}
