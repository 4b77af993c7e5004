#pragma once
// The controller process's node: the rules of answering samples, with no transport, clock or file I/O.
//
// Inputs (plain structs, with the receiver's arrival time as an argument):
//   on_reference(run, now) - a reference run r_seq .. r_last_seq from the refgen, streamed ahead of need,
//                            kept in a fixed table indexed by sample;
//   on_position(y, now)    - the plant's measured position y_k; only the newest is kept.
// Output: answer() runs the law on the newest pending sample k and returns u_k to send. The law sees r_k
// from the table; when r_k has not arrived the last reference is held, reference_missing is set and the
// miss counted. The references already here for k+1 .. k+kMaxAhead go with it (control-ahead).
//
// After a stall the transport delivers a backlog of positions; the main hands them all over before
// answering, the node keeps the newest and answers that one: positions superseded before they were
// answered are counted (`superseded`), and the law is told how many samples passed since its last update
// (ControlInput::skipped; each law's header says how it keeps its state coherent across them).
//
// Validation: a position is accepted only from the plant's sender id, with a finite value and a seq in
// the run ([0, samples)) that fits the sample clock's window (common/seq_window.hpp: newer than the last
// one, not further ahead than the time passed allows); a reference only from the refgen's sender id,
// with finite values and seq <= last_seq inside the run. Everything else is counted by cause and ignored.
//
// Deadline: the answer to k is late when it is sent after t_sample(k) + T' (sent(), counted).
//
// Real-time safety: every call after construction is allocation-, lock- and log-free and never throws.
#include <cstdint>
#include <string>
#include <vector>

#include "common/loop_signals.hpp"
#include "common/seq_window.hpp"
#include "controller/law.hpp"

namespace hddservo::controller {

struct ControllerNodeConfig {
  int64_t samples = 0;            // the run's length
  double initial_position = 0.0;  // [output unit]: the held reference before the first one arrives
  int64_t period_ns = 0;          // T' on the wall clock (0: lockstep, no deadline)
  bool send_predictions = true;   // false: control-ahead off (the plant holds u_k on a miss; A/B runs)
  int32_t plant_id = kPlant, refgen_id = kRefgen, sender_id = kController;
  int64_t window_slack = 64;      // SeqWindow slack [samples]
};

enum class InputVerdict : int8_t { accepted = 0, wrong_sender, not_finite, out_of_run, old, future, bad_range };

struct ControllerNodeCounts {
  int64_t answered = 0;
  int64_t superseded = 0;          // positions replaced by a newer one before they were answered
  int64_t missing_references = 0;  // answers made with the held reference
  int64_t bad_inputs = 0;          // the law returned a status other than ok
  int64_t late = 0;                // answers sent after their deadline t_sample + T'
  // Positions refused, by cause.
  int64_t position_wrong_sender = 0, position_not_finite = 0, position_out_of_run = 0, position_old = 0,
          position_future = 0;
  // References refused, by cause (bad_range: last_seq < seq).
  int64_t reference_wrong_sender = 0, reference_not_finite = 0, reference_out_of_run = 0, reference_bad_range = 0;
  int64_t refused_positions() const {
    return position_wrong_sender + position_not_finite + position_out_of_run + position_old + position_future;
  }
  int64_t refused_references() const {
    return reference_wrong_sender + reference_not_finite + reference_out_of_run + reference_bad_range;
  }
};

// The counts in words, for the controller's "stopped" event (not real-time: it allocates).
std::string describe(const ControllerNodeCounts& c);

class ControllerNode {
 public:
  static constexpr int64_t kReferenceTable = 8192;  // must exceed the refgen's lead; a power of two

  // Allocates the reference table; resets the law at the initial position.
  ControllerNode(ControlLaw& law, const ControllerNodeConfig& config);

  InputVerdict on_reference(const ReferenceRun& run) noexcept;
  // `state`: a full-state measurement to pass to the law with this sample (simulation studies only).
  InputVerdict on_position(const MeasuredPosition& y, int64_t now_ns, const StateMeasurement* state = nullptr) noexcept;

  bool has_pending() const { return has_pending_; }
  const MeasuredPosition& pending() const { return pending_; }
  // Lockstep: r_k for the pending sample k is in the table.
  bool reference_ready() const noexcept;

  // Runs the law on the newest pending sample (has_pending() must be true) and returns the answer.
  const ControlAnswer& answer() noexcept;
  // The answer went out at t_sent_ns: counts it late if after t_sample + T'.
  void sent(int64_t t_sent_ns) noexcept;

  int64_t last_answered() const { return last_answered_; }
  const Reference& reference_used() const { return held_; }  // r_k of the last answer (held if missing)
  // r_seq as streamed by the refgen, if it is in the table (nullptr otherwise); for an observer of a sample
  // no position came for (lockstep's replay of a plant's skips: scenario/lockstep.cpp).
  const Reference* streamed_reference(int64_t seq) const noexcept {
    const ReferenceSlot& s = slot(seq);
    return seq >= 0 && s.seq == seq ? &s.ref : nullptr;
  }
  UpdateStatus last_status() const { return last_status_; }
  const ControllerNodeCounts& counts() const { return counts_; }

 private:
  struct ReferenceSlot {
    int64_t seq = -1;
    Reference ref;
  };
  ReferenceSlot& slot(int64_t seq) noexcept { return refs_[static_cast<size_t>(seq) & (kReferenceTable - 1)]; }
  const ReferenceSlot& slot(int64_t seq) const noexcept {
    return refs_[static_cast<size_t>(seq) & (kReferenceTable - 1)];
  }

  ControlLaw& law_;
  ControllerNodeConfig config_;
  std::vector<ReferenceSlot> refs_;
  SeqWindow window_;
  MeasuredPosition pending_;
  StateMeasurement pending_state_;
  bool has_pending_ = false, pending_has_state_ = false;
  Reference held_;
  Reference ahead_[kMaxAhead];
  int64_t last_answered_ = -1;
  int64_t superseded_since_answer_ = 0;  // positions that arrived after the last answer and were not answered
  ControlAnswer answer_;
  UpdateStatus last_status_ = UpdateStatus::ok;
  ControllerNodeCounts counts_;
};

}  // namespace hddservo::controller
