#pragma once
// The controller's own loop faults (`--fault nan-control:every=N`, `future-control:every=N`;
// transport/fault_spec.hpp): the encoded answer to every N-th sample k (0 < k <= max_seq) is
// corrupted before it is published, u[0] = NaN or seq = k + kFutureSeqOffset; a NaN wins when both
// fall on k. max_seq keeps the last samples of a run clean (processes/fault_options.hpp,
// last_faulted_seq), so that every corrupted answer reaches a plant that counts it. apply() is
// real-time safe: no allocation, no lock.
#include <cstdint>
#include <string>
#include <vector>

#include "hddservo/control_t.hpp"
#include "transport/fault_spec.hpp"

namespace hddservo::transport {

class ControlFaultInjector {
 public:
  // Takes the nan-control and future-control specs of `faults` (the last of each kind wins); others
  // are not its.
  ControlFaultInjector(const std::vector<FaultSpec>& faults, int64_t max_seq);
  bool active() const noexcept { return nan_every_ > 0 || future_every_ > 0; }
  // Corrupts `msg`, the answer to sample `seq`, if a fault falls on it.
  void apply(int64_t seq, hddservo::control_t& msg) noexcept;
  int64_t nan_controls() const noexcept { return nan_sent_; }
  int64_t future_controls() const noexcept { return future_sent_; }
  // The text of the controller's "fault_counts" event (JSON, keys sorted):
  // {"future_controls": .., "future_every": N, "future_offset": 1e9, "injector": "controller",
  // "max_seq": m,
  //  "nan_controls": .., "nan_every": N}.
  std::string counts_json() const;

 private:
  int64_t nan_every_ = 0, future_every_ = 0, max_seq_ = 0;
  int64_t nan_sent_ = 0, future_sent_ = 0;
};

}  // namespace hddservo::transport
