#include "processes/bridge_process.hpp"

#include "transport/message_arrays.hpp"

namespace hddservo {

void BridgeOptions::add_to(CLI::App& app) {
  process.add_to(app);
  app.add_flag("--no-rt", no_rt, "no SCHED_FIFO for the bridge");
  app.add_option("--spy-every", spy_every,
                 "publish the position, control and truth of every Nth sample (1: all; default: "
                 "the rate's, "
                 "transport::default_live_view_every)")
      ->check(CLI::PositiveNumber);
}

int64_t BridgeOptions::live_view_every(const scenario::ScenarioSpec& spec) const {
  return spy_every > 0 ? spy_every
                       : transport::default_live_view_every(scenario::wall_period_ns(spec));
}

void require_shm_hot_channels(const scenario::ScenarioSpec& spec) {
  if (hot_transport_kind(spec) != transport::TransportKind::shm)
    throw TransportError("bridge: the scenario's hot channels are on " +
                         std::string(transport::to_string(spec.realtime.transport)) +
                         ", not shm: nothing to bridge");
}

void BridgeForwarder::forward(transport::HotChannel channel, const uint8_t* data, int size) {
  counts_.taken(channel, transport::wire_seq(data, size));
  if (!view_.publishes(channel, data, size)) return;
  counts_.published(channel);
  if (send_(transport::lcm_channel_name(channel), data, size) != 0) counts_.send_failed();
}

void BridgeForwarder::copy_only_published(transport::HotChannelIntake& intake) const {
  intake.copy_only_if([view = view_](transport::HotChannel ch, const uint8_t* data, int size) {
    return view.publishes(ch, data, size);
  });
}

int BridgeForwarder::drain(transport::HotChannelIntake& intake) {
  return intake.drain([this](transport::HotChannel ch, const uint8_t* data, int size,
                             int64_t) { forward(ch, data, size); },
                      [this](transport::HotChannel ch) { overflowed(ch); },
                      [this](transport::HotChannel ch, int64_t seq) { counts_.taken(ch, seq); });
}

LoopCounters::Snapshot BridgeForwarder::loop_counts(int64_t ring_full) const noexcept {
  const transport::BridgeCounts::Totals t = counts_.totals();
  return {.cycles = t.taken,
          .missing_inputs = t.lost + ring_full,
          .last_seq = counts_.channel(transport::HotChannel::position).last_seq,
          .refused_inputs = counts_.send_failures(),
          .skipped_inputs = t.overflows};
}

std::string BridgeForwarder::ready_text() const {
  return "shm -> LCM udpm for position, control, reference and truth; live view: " +
         (view_.every() == 1
              ? std::string("the full stream")
              : "the samples k with k mod " + std::to_string(view_.every()) + " = 0");
}

}  // namespace hddservo
