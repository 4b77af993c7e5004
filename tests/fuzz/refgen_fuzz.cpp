// libFuzzer target: the reference generator's input paths. LCM bytes on HDD_SEEK_CMD and
// HDD_POSITION -> seek_command_t / position_t decode -> transport::from_message ->
// RefgenNode::on_seek (seek admission, planning) and RefgenNode::on_position (sender and seq-window
// validation, streaming), as refgen_main does. Frames: kind 0 a seek command, kind 1 a position,
// kind 2 the clock advancing (first two bytes: by how many periods). Streaming starts before the
// first frame, as after the launcher's "go". Invariants: every seek is accepted or refused, with a
// reason in words; every position accepted or refused for one counted cause; every streamed run
// covers samples inside the run, in order, without gaps, with finite values, and a seeking sample's
// target is inside the stroke.
#include <cmath>
#include <cstdint>

#include "hddservo/position_t.hpp"
#include "hddservo/seek_command_t.hpp"
#include "refgen/refgen_node.hpp"
#include "tests/fuzz/fuzz_frames.hpp"
#include "transport/translators.hpp"

using namespace hddservo;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const scenario::ScenarioSpec& spec = fuzz::demo_spec();
  static const PlantDesignModel design = scenario::build_design_model(spec);
  static const PlantInfo info = scenario::build_plant(spec)->model().info();
  auto planner = scenario::build_planner(spec, design);
  const refgen::RefgenNodeConfig config = scenario::refgen_node_config(spec, false);
  refgen::RefgenNode node(*planner, info, config);
  int64_t next_expected = 0, now_ns = 0, seeks = 0, positions = 0;
  auto emit = [&](const ReferenceRun& run) {
    HDD_FUZZ_CHECK(run.seq == next_expected && run.last_seq >= run.seq);
    HDD_FUZZ_CHECK(std::isfinite(run.ref.position) && std::isfinite(run.ref.feedforward) &&
                   std::isfinite(run.ref.target));
    HDD_FUZZ_CHECK(run.ref.target >= 0.0 && run.ref.target <= info.last_track);
    next_expected = run.last_seq + 1;
  };
  node.start_streaming(emit);
  hddservo::seek_command_t sm{};
  hddservo::position_t pm{};
  SeekRequest request;
  MeasuredPosition y;
  fuzz::for_each_frame(data, size, [&](const fuzz::Frame& f) {
    switch (f.kind % 3) {
      case 0: {
        if (!fuzz::decode(f, sm)) return;
        transport::from_message(sm, request);
        const refgen::SeekDecision d = node.on_seek(request);
        HDD_FUZZ_CHECK(!d.text.empty());
        ++seeks;
        break;
      }
      case 1: {
        if (!fuzz::decode(f, pm)) return;
        transport::from_message(pm, y);
        // The main skips ahead to the newest sample after a stall; next_expected follows the node.
        const int64_t before = node.next_unstreamed();
        if (node.on_position(y, now_ns, [&](const ReferenceRun& run) {
              if (next_expected < run.seq && run.seq == std::max(before, y.seq))
                next_expected = run.seq;
              emit(run);
            }))
          ++positions;
        break;
      }
      default: {
        const int64_t periods = f.size >= 2 ? (f.data[0] | (f.data[1] << 8)) : 1;
        now_ns += periods * config.period_ns;
      }
    }
  });
  const refgen::RefgenNodeCounts& c = node.counts();
  HDD_FUZZ_CHECK(c.seeks_accepted + c.seeks_refused == seeks);
  HDD_FUZZ_CHECK(c.positions == positions);
  return 0;
}
