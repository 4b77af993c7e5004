// libFuzzer target: the plant's control path. LCM bytes on HDD_CONTROL -> control_t decode ->
// transport::from_message -> PlantNode::on_control (the control validation), interleaved with clock
// ticks, as plant_main does. Frames (tests/fuzz/fuzz_frames.hpp): kind 0 a control message, kind 1
// a tick (its first byte, mod 4, is how many samples the clock skips: a late wake-up). Invariants:
// every control is accepted or refused for exactly one counted cause, and the head's position stays
// finite whatever arrives (a refused control never reaches the model).
#include <cmath>
#include <cstdint>

#include "hddservo/control_t.hpp"
#include "plant/plant_node.hpp"
#include "tests/fuzz/fuzz_frames.hpp"
#include "transport/translators.hpp"

using namespace hddservo;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const scenario::ScenarioSpec& spec = fuzz::demo_spec();
  auto emulator = scenario::build_plant(spec);
  plant::PlantNode node(*emulator, scenario::plant_node_config(spec));
  node.on_tick(0);
  int64_t controls = 0, k = 0;
  hddservo::control_t m{};
  ControlAnswer answer;
  fuzz::for_each_frame(data, size, [&](const fuzz::Frame& f) {
    if (f.kind % 2 == 0) {
      if (!fuzz::decode(f, m)) return;
      transport::from_message(m, answer);
      node.on_control(answer);
      ++controls;
    } else {
      k += 1 + (f.size > 0 ? f.data[0] % 4 : 0);
      if (const plant::PlantSample* s = node.on_tick(k)) HDD_FUZZ_CHECK(std::isfinite(s->measured));
    }
  });
  const plant::PlantNodeCounts& c = node.counts();
  HDD_FUZZ_CHECK(c.accepted + c.refused() == controls);
  return 0;
}
