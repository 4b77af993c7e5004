#pragma once
// The controller process's node: the rules of answering samples, with no transport, clock or file
// I/O.
//
// Inputs (plain structs, with the receiver's arrival time as an argument):
//   on_reference(run, now) - a reference run r_seq .. r_last_seq from the refgen, streamed ahead of
//   need,
//                            kept in a fixed table indexed by sample;
//   on_position(y, now)    - the plant's measured position y_k; only the newest is kept.
// Output: answer() runs the law on the newest pending sample k and returns u_k to send. The law
// sees r_k from the table; when r_k has not arrived the last reference is held, reference_missing
// is set and the miss counted. The references already here for k+1 .. k+kMaxAhead go with it
// (control-ahead).
//
// After a stall the transport delivers a backlog of positions; the main hands them all over before
// answering, the node keeps the newest and answers that one: positions superseded before they were
// answered are counted (`superseded`), and the law is told how many samples passed since its last
// update (ControlInput::skipped; each law's header says how it keeps its state coherent across
// them).
//
// Validation: a position is accepted only from the plant's sender id, with a finite value and a seq
// in the run ([0, samples)) that fits the sample clock's window (common/seq_window.hpp: newer than
// the last one, not further ahead than the time passed allows); a reference only from the refgen's
// sender id, with finite values and seq <= last_seq inside the run, each with the launch's key
// (bad_key: a message from outside the launch, common/launch_key.hpp). Everything else is counted
// by cause and ignored.
//
// Plausibility (`implausible`), as a drive checks its servo sectors: a position no head can have
// reached is refused, judged from the controller's own estimate of the head. A rigid-body estimator
// on the design model (SmcVelocityEstimator: acceleration constant K [output unit / (s^2 input
// unit)], corrected with every answered y_j, predicted with the controls sent, clamped to the
// amplifier's +-U, and through a gap with the predictions the plant applied) gives x̂_j = (p_j, v_j)
// at the last answered sample j. Over n = k - j periods of T, y_k = p + v n T + sum_i K T^2 (n - i
// - 1/2) u_i with every input |u_i| <= U (the weights, sum ½ n^2, are all positive), so whatever
// inputs the plant applied
//   |y_k - (p_j + v_j n T)| <= ½ K U (n T)^2 + m (R)
// where m [output unit] covers what the rigid body leaves out: sensor noise, run-out, resonances
// and the estimate's error (ControllerNodeConfig::reach_margin). The prediction with the controls
// sent lies inside (R); a position outside it is refused. The bound widens with n, so a refusal can
// never lock the loop out: a real head the estimate lost is accepted again once the reach covers
// it. Off when K or U is 0 (no rigid body at low frequency, or no amplifier limit). The plant's
// emergency retract (plant/safety.hpp) drives the head with its own velocity loop towards the ramp,
// at up to v_r with a current up to u_r, and ignores the controls the estimate is predicted with;
// no message says so. It latches only after the plant's watchdog saw no valid control for W
// periods, which the node sees as an answered gap of W samples or more (ControlInput::skipped) or W
// late answers in a row. From then on, until P positions in a row lie inside (R) again (the
// controls are applied: the retract was reset), the reach is widened by what the retract can put
// between the head and the estimate:
//   (v_r + |v_j|) n T + K (U + u_r) (n T)^2 / (1 - z)^2 (Rr)
// the head moving at up to v_r where the estimate has v_j, and the estimator's steady prediction
// error a T^2 / (1 - z)^2 under an input a = K (U + u_r) it does not know (observer double pole z).
// Off when W = 0.
//
// Deadline: the answer to k is late when it is sent after t_sample(k) + T' (sent(), counted).
//
// Real-time safety: every call after construction is allocation-, lock- and log-free and never
// throws.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/loop_signals.hpp"
#include "common/seq_window.hpp"
#include "controller/law.hpp"
#include "controller/smc.hpp"

namespace hddservo::controller {

struct ControllerNodeConfig {
  int64_t samples = 0;            // the run's length
  double initial_position = 0.0;  // [output unit]: the held reference before the first one arrives
  int64_t period_ns = 0;          // T' on the wall clock (0: lockstep, no deadline)
  bool send_predictions =
      true;  // false: control-ahead off (the plant holds u_k on a miss; A/B runs)
  int32_t plant_id = kPlant, refgen_id = kRefgen, sender_id = kController;
  int64_t window_slack = 64;  // SeqWindow slack [samples]
  // The plausibility check (R) (header); off when reach_acceleration or reach_input_limit is 0.
  double reach_acceleration =
      0.0;  // K: the design model's rigid body [output unit / (s^2 input unit)]
  double reach_input_limit = 0.0;  // U: the amplifier's limit [input unit]
  double sample_time_s = 0.0;      // T [s]
  double reach_margin = 2.0;       // m [output unit]
  // The plant's retract (header, (Rr)); no widening when watchdog_samples is 0.
  int64_t watchdog_samples = 0;      // W: the plant's watchdog [samples]
  double retract_velocity = 0.0;     // v_r [output unit / s]
  double retract_input_limit = 0.0;  // u_r [input unit]
  uint64_t launch_key =
      0;  // the launch's key (common/launch_key.hpp): stamped on answers, checked on inputs
};

enum class InputVerdict : int8_t {
  accepted = 0,
  wrong_sender,
  not_finite,
  out_of_run,
  old,
  future,
  bad_range,
  implausible,
  bad_key
};

struct ControllerNodeCounts {
  int64_t answered = 0;
  int64_t superseded = 0;          // positions replaced by a newer one before they were answered
  int64_t missing_references = 0;  // answers made with the held reference
  int64_t bad_inputs = 0;          // the law returned a status other than ok
  int64_t late = 0;                // answers sent after their deadline t_sample + T'
  // Positions refused, by cause.
  int64_t position_wrong_sender = 0, position_not_finite = 0, position_out_of_run = 0,
          position_old = 0, position_future = 0;
  int64_t position_implausible =
      0;  // beyond the head's reach from the last answered sample (header, (R))
  int64_t position_bad_key = 0,
          reference_bad_key = 0;  // not the launch's key (common/launch_key.hpp)
  // References refused, by cause (bad_range: last_seq < seq).
  int64_t reference_wrong_sender = 0, reference_not_finite = 0, reference_out_of_run = 0,
          reference_bad_range = 0;
  int64_t refused_positions() const {
    return position_wrong_sender + position_not_finite + position_out_of_run + position_old +
           position_future + position_implausible + position_bad_key;
  }
  int64_t refused_references() const {
    return reference_wrong_sender + reference_not_finite + reference_out_of_run +
           reference_bad_range + reference_bad_key;
  }
};

// The counts in words, for the controller's "stopped" event (not real-time: it allocates).
std::string describe(const ControllerNodeCounts& c);
// The counts by cause, the text of the controller's "counts" event (summary.json's
// faults.observed.controller; JSON, keys sorted): answered, superseded, missing_references, late,
// position_* and reference_* by cause, and wrong_type, the messages of no known type the transport
// counted (not a node count).
std::string counts_json(const ControllerNodeCounts& c, int64_t wrong_type);

class ControllerNode {
 public:
  static constexpr int64_t kReferenceTable = 8192;  // must exceed the refgen's lead; a power of two

  // Allocates the reference table; resets the law at the initial position.
  ControllerNode(ControlLaw& law, const ControllerNodeConfig& config);

  InputVerdict on_reference(const ReferenceRun& run) noexcept;
  // `state`: a full-state measurement to pass to the law with this sample (simulation studies
  // only).
  InputVerdict on_position(const MeasuredPosition& y, int64_t now_ns,
                           const StateMeasurement* state = nullptr) noexcept;

  bool has_pending() const { return has_pending_; }
  const MeasuredPosition& pending() const { return pending_; }
  // Lockstep: r_k for the pending sample k is in the table.
  bool reference_ready() const noexcept;

  // Runs the law on the newest pending sample (has_pending() must be true) and returns the answer.
  const ControlAnswer& answer() noexcept;
  // The answer went out at t_sent_ns: counts it late if after t_sample + T'.
  void sent(int64_t t_sent_ns) noexcept;

  int64_t last_answered() const { return last_answered_; }
  const Reference& reference_used() const {
    return held_;
  }  // r_k of the last answer (held if missing)
  // r_seq as streamed by the refgen, if it is in the table (nullptr otherwise); for an observer of
  // a sample no position came for (lockstep's replay of a plant's skips: scenario/lockstep.cpp).
  const Reference* streamed_reference(int64_t seq) const noexcept {
    const ReferenceSlot& s = slot(seq);
    return seq >= 0 && s.seq == seq ? &s.ref : nullptr;
  }
  UpdateStatus last_status() const { return last_status_; }
  const ControllerNodeCounts& counts() const { return counts_; }
  // The head's reach (R) for sample `seq`: the centre p_j + v_j n T and the half-width ½ K U (n
  // T)^2 + m [output unit], widened by (Rr) while the plant may be retracting; false when the check
  // is off or nothing was answered yet.
  bool reach(int64_t seq, double& centre, double& half_width) const noexcept;
  // The plant may have latched its retract (header): the reach is widened by (Rr).
  bool retract_possible() const { return retract_possible_; }
  // P: positions in a row inside (R) that end the widening.
  static constexpr int64_t kInsideToTrustAgain = 64;

 private:
  struct ReferenceSlot {
    int64_t seq = -1;
    Reference ref;
  };
  ReferenceSlot& slot(int64_t seq) noexcept {
    return refs_[static_cast<size_t>(seq) & (kReferenceTable - 1)];
  }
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
  ControlAnswer answer_;
  UpdateStatus last_status_ = UpdateStatus::ok;
  ControllerNodeCounts counts_;
  // The plausibility check's estimate of the head (present when the check is on), and its corrected
  // state at the last answered sample.
  std::optional<SmcVelocityEstimator> head_;
  int64_t head_seq_ = -1;
  double head_position_ = 0.0, head_velocity_ = 0.0;
  void might_retract() noexcept;
  bool retract_possible_ = false;
  int64_t inside_in_a_row_ = 0, late_in_a_row_ = 0;
};

}  // namespace hddservo::controller
