#pragma once
// The plant process's node: the sample clock's rules, with no transport, clock or file I/O.
//
// The plant is the sample clock, like servo sectors passing under the head (docs/timing.md, "Timing
// semantics"). The main calls on_tick(k, t_k) at t_k = t_0 + k T' and publishes what it returns;
// controls are handed to on_control(c, arrival) as they arrive, in between ticks, with their
// arrival time (plant/sample_clock.hpp: which ticks are due, the emulator's stalls). A control
// counts for tick k only if it arrived by t_k: one that came later is kept (in arrival order, at
// most kMaxPending) for the ticks whose time it beat. Lockstep and `servo sim` pass neither time:
// every control that came is in time. The node decides, per tick:
//   - the first tick (whatever its index k_0: a late first wake-up may skip samples) starts the
//   model at
//     the scenario's initial position and publishes y_{k_0}; the indices before it count as
//     skipped;
//   - a later tick k applies the control answering the last published sample p if it has arrived;
//     otherwise it is a deadline miss: the newest accepted control j < p still covers this period
//     with its prediction u_ahead[p - j - 1] when p - j - 1 < its n_ahead (control-ahead), else the
//     last input is held; then the model advances one period and y_k is published;
//   - indices skipped (k > p + 1) are counted as skipped samples. The live plant never skips now
//     (an emulator stall dilates time, sample_clock.hpp); the rule stands for a wake-up that jumped
//     past the run's last sample (sample_for_tick). The periods after them that the controller's
//     answer and predictions cover run too, with those inputs (counted in skipped_run), so a short
//     overrun keeps the model in wall time, as the laws' catch-up over a gap assumes; the rest of a
//     longer gap is a pause of the model (running it on through a stall with an input nobody chose
//     can throw the head 150 tracks), but not of the disk: the disturbances move on through it
//     (PlantEmulator::let_time_pass), so y_k carries sector k's run-out whatever the gaps before
//     it, and the benchmark's per-sector scores of a live run mean what they mean offline. (A disk
//     paused with the model smears the RRO over the sectors: with 2 % of its samples paused, a 26.4
//     kHz ieej_follow launch scores RPEpp 0.40 % of the track pitch against 10.92 in `servo sim`.);
//   - ticks at or past the run's last sample are refused (the run is over).
//
// Control validation, in on_control(): a control is accepted only if it comes from the controller's
// sender id, has 1..kMaxSubsteps sub-samples and 0..kMaxAhead predictions, every value it carries
// is finite, and its seq answers the last published sample, or an earlier one whose predictions
// still reach the next period and that is newer than the control already held. Everything else is
// counted by cause and ignored: a far-future seq can never shadow the real controls that follow it.
// Arrival order is judged against the previous control from the controller (valid sizes and values,
// not future): the same seq again is a duplicate, a lower one arrived out of order (the one
// publisher sends its seqs in increasing order, so either is a fault of the way, never of timing);
// only an in-order control that came too late is stale.
//
// The watchdog and the latched retract (plant/safety.hpp): a tick whose period no valid control
// covers (the input would be held: past the answer to the previous sample and past its
// control-ahead horizon) counts as a held period; after watchdog_samples consecutive held periods
// the next one latches RETRACT. From then on every tick is one period of the emulator's retract
// loop (PlantEmulator::step_retract), every well-formed control is ignored (counted in
// ignored_controls; a malformed or misordered one is still counted by its cause), until
// reset_retract(). The watchdog arms with the first accepted control (before it the head rests
// where it started). The plant's own late wake-ups do not count towards the watchdog: a skipped
// index is not a period in which the controller failed. In lockstep a control answers every sample,
// so the watchdog never fires.
//
// Real-time safety: on_control(), on_tick() and reset_retract() never allocate, lock, log or throw.
#include <array>
#include <cstdint>
#include <string>

#include "common/loop_signals.hpp"
#include "plant/emulator.hpp"
#include "plant/sample_clock.hpp"

namespace hddservo::plant {

struct PlantNodeConfig {
  int64_t samples = 0;            // the run's length: ticks 0 .. samples-1
  double initial_position = 0.0;  // [output unit]
  int32_t controller_id = kController;
  int64_t watchdog_samples = 0;  // held periods tolerated before RETRACT latches (0: no watchdog)
  uint64_t launch_key =
      0;  // the launch's key (common/launch_key.hpp): a control with another is refused
};

enum class RetractCause : int8_t { none = 0, watchdog = 1 };
const char* to_string(RetractCause c) noexcept;

// What the safety logic did, for the plant's events and summary.json's `safety` section.
struct SafetyCounts {
  int64_t retracts = 0;                     // latches so far
  RetractCause cause = RetractCause::none;  // of the last latch
  int64_t latched_seq = -1;                 // the sample whose period was the first retract period
  int64_t last_good_seq =
      -1;  // the last sample whose period a valid control (answer or prediction) covered
  double position_at_last_good = 0.0;  // true head position at that sample [output unit]
  double position_at_latch = 0.0;      // ... at the sample before the first retract period
  int64_t parked_seq = -1;  // the first sample with the head on the ramp (-1: not parked)
  int64_t ignored_controls =
      0;               // well-formed, in-order controls that arrived while RETRACT was latched
  int64_t resets = 0;  // reset_retract() calls that released a latch
  double min_position = 0.0, max_position = 0.0;  // extremes of the true head position over the run
  // Tracks the head moved between the last good control and the latch [output unit].
  double moved_before_latch() const { return position_at_latch - position_at_last_good; }
};

// Why a control was not taken (ControlVerdict::accepted: it was).
enum class ControlVerdict : int8_t {
  accepted = 0,
  wrong_sender,  // not from the controller's sender id
  bad_key,   // well-formed, but not the launch's key (common/launch_key.hpp): not from this launch
  bad_size,  // n_u outside 1..kMaxSubsteps or n_ahead outside 0..kMaxAhead
  not_finite,  // a NaN or infinite u or prediction
  stale,  // answers an older sample than the last published one, and its predictions do not reach
          // the next period (or a newer control is already held)
  duplicate,     // the same seq as the previous control from the controller
  out_of_order,  // a lower seq than the previous control from the controller
  future,        // answers a sample not yet published (no honest controller can)
  retracting,    // RETRACT is latched: controls are ignored until reset_retract()
};

struct PlantNodeCounts {
  int64_t ticks = 0;        // samples published
  int64_t skipped = 0;      // sample indices skipped by the plant's own late wake-ups (overruns)
  int64_t skipped_run = 0;  // of them, periods the model ran with the controller's predictions
  int64_t deadline_misses =
      0;                  // ticks at which the control answering the last sample had not arrived
  int64_t predicted = 0;  // ... of which bridged by a control-ahead prediction
  int64_t held = 0;       // ... of which the last input was held
  int64_t accepted = 0;   // controls accepted
  // Controls refused, by cause.
  int64_t wrong_sender = 0, bad_size = 0, not_finite = 0, stale = 0, future = 0, duplicates = 0,
          out_of_order = 0;
  int64_t bad_key = 0;
  int64_t refused() const {
    return wrong_sender + bad_size + not_finite + stale + future + duplicates + out_of_order +
           bad_key;
  }
};

// The counts in words, for the plant's "stopped" event (not real-time: it allocates).
std::string describe(const PlantNodeCounts& c);
// The counts as JSON text, for the plant's "counts" event (summary.json's faults.observed.plant):
// ticks, skipped, deadline_misses, accepted and every refusal cause under its field name. Not
// real-time.
std::string counts_json(const PlantNodeCounts& c);

class PlantNode;
// summary.json's `safety` section as JSON text (the plant's "safety" event carries it to the
// monitor): retracts, cause, latched_seq, last_good_seq, tracks_moved_before_latch, parked,
// parked_seq, time_to_park_s (from the latch to the head on the ramp), ignored_controls, resets,
// crash_stop_hits, min_position, max_position and the configuration (watchdog, stops, ramp, retract
// profile). Not real-time: it allocates.
std::string safety_report_json(const PlantNode& node, const PlantEmulator& emulator);
// The fault event's text for a latch, naming the cause and the sample.
std::string describe_retract(const PlantNode& node, const PlantEmulator& emulator);

class PlantNode {
 public:
  PlantNode(PlantEmulator& emulator, const PlantNodeConfig& config);

  // A control arrived at `arrival_ns` (sample_clock.hpp control_arrival_ns; kAlwaysInTime:
  // clockless). Real-time safe.
  ControlVerdict on_control(const ControlAnswer& control,
                            int64_t arrival_ns = kAlwaysInTime) noexcept;

  // The clock ticked for sample k, due at `deadline_ns` = t_k (kNoDeadline: clockless): the newest
  // accepted control that arrived by then is the one the rules below apply. Returns the sample to
  // publish (its seq is the emulator's step count; publish it under k), or nullptr when k is past
  // the run's end or not after the last tick.
  const PlantSample* on_tick(int64_t k, int64_t deadline_ns = kNoDeadline) noexcept;
  // When the control answering the last published sample arrived: kNoArrival if it has not,
  // kAlwaysInTime before the first tick (nothing to answer).
  int64_t answer_arrival_ns() const noexcept;
  // The sample a clock tick k stands for: k itself, except that a late wake-up that jumped past the
  // run's last sample before it was published stands for that last sample (published late, the
  // periods before it skipped as after any overrun), so that a run always reaches its last sample.
  int64_t sample_for_tick(int64_t k) const noexcept {
    return k >= config_.samples && last_published_ < config_.samples - 1 ? config_.samples - 1 : k;
  }

  // The explicit reset that releases a latched RETRACT: the head leaves the ramp under the controls
  // that follow (answering the last published sample or later). Returns false when nothing was
  // latched.
  bool reset_retract() noexcept;
  bool retracting() const { return retracting_; }
  const SafetyCounts& safety() const { return safety_; }

  bool started() const { return last_published_ >= 0; }
  int64_t last_published() const { return last_published_; }  // -1 before the first tick
  // Lockstep: the control answering the last published sample has arrived.
  bool answered() const { return started() && newest_seq() == last_published_; }
  // The newest accepted control (seq -1: none), whether or not it is in force yet.
  const ControlAnswer& held() const {
    return n_pending_ > 0 ? pending_[static_cast<size_t>(n_pending_ - 1)].control : held_;
  }
  // The control in force for the last tick (applied or predicted from): the newest accepted one
  // that had arrived by its deadline (seq -1: none).
  const ControlAnswer& in_force() const { return held_; }
  static constexpr int kMaxPending = 4;  // accepted controls kept for later ticks (honestly: one)
  bool finished() const { return last_published_ >= config_.samples - 1; }
  const PlantNodeCounts& counts() const { return counts_; }
  const PlantNodeConfig& config() const { return config_; }

 private:
  // One model period after sample `from`, with the input the controller chose for it: the answer to
  // `from`, else the held control's prediction u_ahead[from - seq - 1] while it reaches, else held.
  const PlantSample& step_period_after(int64_t from, bool tick_missed) noexcept;

  // The newest accepted control, pending or held (the order and staleness checks judge against it).
  int64_t newest_seq() const noexcept {
    return n_pending_ > 0 ? pending_[static_cast<size_t>(n_pending_ - 1)].control.seq : held_.seq;
  }
  // Makes the newest pending control that arrived by `deadline_ns` the held one (older ones with
  // it).
  void promote(int64_t deadline_ns) noexcept;

  struct Pending {
    ControlAnswer control;
    int64_t arrival_ns = 0;
  };
  PlantEmulator& emulator_;
  PlantNodeConfig config_;
  ControlAnswer held_;  // the control in force for the last tick (seq -1: none)
  int64_t held_arrival_ns_ = kAlwaysInTime;
  std::array<Pending, kMaxPending> pending_{};  // accepted, not yet in force, in arrival order
  int n_pending_ = 0;
  int64_t last_received_seq_ = -1;  // the previous control from the controller, for arrival order
  int64_t last_published_ = -1;
  int64_t consecutive_held_ = 0;
  bool retracting_ = false;
  PlantNodeCounts counts_;
  SafetyCounts safety_;
};

}  // namespace hddservo::plant
