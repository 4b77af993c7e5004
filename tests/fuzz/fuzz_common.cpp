#include <cstdio>
#include <cstdlib>

#include "tests/fuzz/fuzz_frames.hpp"

namespace hddservo::fuzz {

void invariant_failed(const char* what) {
  std::fprintf(stderr, "fuzz invariant violated: %s\n", what);
  std::abort();
}

const scenario::ScenarioSpec& demo_spec() {
  static const scenario::ScenarioSpec spec =
      scenario::load_scenario(HDD_SOURCE_DIR "/config/scenarios/demo.yaml");
  return spec;
}

}  // namespace hddservo::fuzz
