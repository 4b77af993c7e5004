// libFuzzer target: the controller's input paths. LCM bytes on HDD_POSITION and HDD_REFERENCE ->
// position_t / reference_t decode -> transport::from_message -> ControllerNode::on_position /
// on_reference (the validation: sender, finiteness, run bounds, the seq window), and the law's
// answer, as controller_main does. Frames: kind 0 a position, kind 1 a reference, kind 2 the clock
// advancing (first two bytes: by how many periods T'), kind 3 answer the pending sample now.
// Invariants: every input is accepted or refused for exactly one counted cause; an answer is to a
// sample that was accepted, and every control value it carries is finite (what the plant would
// accept).
#include <cmath>
#include <cstdint>

#include "controller/controller_node.hpp"
#include "hddservo/position_t.hpp"
#include "hddservo/reference_t.hpp"
#include "tests/fuzz/fuzz_frames.hpp"
#include "transport/translators.hpp"

using namespace hddservo;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const scenario::ScenarioSpec& spec = fuzz::demo_spec();
  static const PlantDesignModel design = scenario::build_design_model(spec);
  auto law = scenario::build_law(spec, design);
  const controller::ControllerNodeConfig config = scenario::controller_node_config(spec, false);
  controller::ControllerNode node(*law, config);
  int64_t now_ns = 0, positions = 0, references = 0;
  hddservo::position_t pm{};
  hddservo::reference_t rm{};
  MeasuredPosition y;
  ReferenceRun r;
  auto answer = [&] {
    if (!node.has_pending()) return;
    const int64_t k = node.pending().seq;
    const ControlAnswer& a = node.answer();
    HDD_FUZZ_CHECK(a.seq == k && k >= 0 && k < config.samples);
    HDD_FUZZ_CHECK(a.out.n_u >= 1 && a.out.n_u <= kMaxSubsteps && a.out.n_ahead >= 0 &&
                   a.out.n_ahead <= kMaxAhead);
    for (int i = 0; i < a.out.n_u; ++i) HDD_FUZZ_CHECK(std::isfinite(a.out.u[i]));
    for (int h = 0; h < a.out.n_ahead; ++h)
      for (int i = 0; i < a.out.n_u; ++i) HDD_FUZZ_CHECK(std::isfinite(a.out.u_ahead[h][i]));
    node.sent(now_ns);
  };
  fuzz::for_each_frame(data, size, [&](const fuzz::Frame& f) {
    switch (f.kind % 4) {
      case 0:
        if (!fuzz::decode(f, pm)) return;
        transport::from_message(pm, y);
        node.on_position(y, now_ns);
        ++positions;
        break;
      case 1:
        if (!fuzz::decode(f, rm)) return;
        transport::from_message(rm, r);
        node.on_reference(r);
        ++references;
        break;
      case 2: {
        const int64_t periods = f.size >= 2 ? (f.data[0] | (f.data[1] << 8)) : 1;
        now_ns += periods * config.period_ns;
        break;
      }
      default:
        answer();
    }
  });
  answer();
  const controller::ControllerNodeCounts& c = node.counts();
  // Accepted positions are answered, superseded or still pending (answer() above took the last
  // one).
  HDD_FUZZ_CHECK(c.answered + c.superseded + c.refused_positions() == positions);
  HDD_FUZZ_CHECK(c.refused_references() <= references);
  return 0;
}
