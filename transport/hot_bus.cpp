#include "transport/hot_bus.hpp"

namespace hddservo::transport {

std::string HotBus::fault_counts_json() const {
  return stage_ == nullptr ? std::string() : transport::fault_counts_json(process_, *stage_);
}

HotBus make_hot_bus(std::unique_ptr<LoopTransport> inner, const HotBusSpec& spec) {
  FaultStage* stage = nullptr;
  auto bus = with_channel_faults(std::move(inner), spec.faults, spec.published, spec.seed,
                                 spec.max_faulted_seq, spec.run_samples, stage);
  return HotBus(std::move(bus), stage, spec.process);
}

HotBus make_hot_bus(const HotBusSpec& spec) {
  return make_hot_bus(make_loop_transport(spec.kind, spec.process, spec.wait, spec.delivery), spec);
}

}  // namespace hddservo::transport
