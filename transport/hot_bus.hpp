#pragma once
// A loop process's hot bus: its hot-channel transport (transport/loop_transport.hpp) with, when the
// process's --fault specs name the channel it publishes, the fault stage on that channel in front
// (transport/fault_stage.hpp). Every loop process (plant, controller, refgen) builds its bus here,
// so the rule of which faults make a stage, with what seed and up to which sample, is written once.
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "transport/fault_spec.hpp"
#include "transport/fault_stage.hpp"
#include "transport/loop_transport.hpp"

namespace hddservo::transport {

struct HotBusSpec {
  TransportKind kind = TransportKind::shm;
  std::string process;  // plant, controller, refgen: the transport's participant name
  WaitPolicy wait{};
  Delivery delivery = Delivery::drop_oldest;
  // The channel this process publishes its loop messages on (the one a drop/dup/reorder fault of
  // this process acts on), and the process's loop faults (those on other channels make no stage
  // here).
  HotChannel published = HotChannel::control;
  std::vector<FaultSpec> faults;
  uint64_t seed = 1;  // a fault's seed unless it gives its own
  int64_t max_faulted_seq = std::numeric_limits<int64_t>::max();  // later messages pass untouched
  int64_t run_samples =
      std::numeric_limits<int64_t>::max();  // a reference run is clipped to the run
};

class HotBus {
 public:
  HotBus(std::unique_ptr<LoopTransport> transport, FaultStage* stage, std::string process)
      : transport_(std::move(transport)), stage_(stage), process_(std::move(process)) {}
  LoopTransport& operator*() const noexcept { return *transport_; }
  LoopTransport* operator->() const noexcept { return transport_.get(); }
  // The fault stage in front of the transport (nullptr: none, the transport is used as it is).
  const FaultStage* fault_stage() const noexcept { return stage_; }
  // The text of the process's "fault_counts" event for its stage (fault_counts_json); "" without
  // one.
  std::string fault_counts_json() const;

 private:
  std::unique_ptr<LoopTransport> transport_;
  FaultStage* stage_;
  std::string process_;
};

// make_loop_transport(spec.kind, spec.process, spec.wait, spec.delivery) with its fault stage.
// Create it after entering real time (LCM's receive thread inherits the creator's scheduling).
// Start-up only.
HotBus make_hot_bus(const HotBusSpec& spec);
// The same around a transport the caller made (a test's, or one of a kind make_loop_transport has
// not).
HotBus make_hot_bus(std::unique_ptr<LoopTransport> inner, const HotBusSpec& spec);

}  // namespace hddservo::transport
