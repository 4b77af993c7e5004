#pragma once
// Rebuilds a Trace from the loop's messages, joined by their sample index, never by arrival order
// (LCM logs and live traffic can be out of order under load). Used by the live monitor and by
// replay. Plain values in, no LCM types: the translation from messages lives in the mains.
#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "monitor/summary.hpp"
#include "monitor/trace.hpp"

namespace hddservo::monitor {

struct MessageCounts {
  int64_t positions = 0, truths = 0, controls = 0, references = 0, timing_reports = 0, events = 0;
  int64_t duplicates = 0;  // a second message for the same sample and channel
  int64_t out_of_order =
      0;                   // arrived with a lower sample index than one already seen on its channel
  int64_t bad_values = 0;  // NaN or infinite fields (and other impossible values), every cause
  // By cause, within bad_values: position messages whose position is NaN or infinite, and truth
  // entries whose true or measured position is. Neither enters the trace: the sample stays open for
  // its real message (else a rogue NaN that comes first takes the sample, and the honest one is a
  // duplicate).
  int64_t non_finite_positions = 0, non_finite_truths = 0;
  int64_t unknown = 0;  // messages that did not decode as the channel's type
  int64_t bad_key =
      0;  // hot messages with another key than the launch's (common/launch_key.hpp): not taken
  int64_t out_of_run =
      0;  // a sample index at or past the run's last sample (a rogue or corrupt seq)
  // Samples whose position message was lost (the monitor's queue overflowed) and whose measured
  // position came instead with the plant's truth batch (plant_truth_t.measured_position): not lost,
  // and counted.
  int64_t positions_from_truth = 0;
  int64_t controls_from_truth = 0;  // the same for controls (plant_truth_t.answered and answer_*)
};

class TraceBuilder;
// The `messages`, `skipped_samples`, `monitor_lost_samples`, `skipped_runs` and `gaps` keys of
// summary.json, from what a builder received. skipped_samples is the plant's own count (its timing
// report's overruns; null when no plant report arrived); monitor_lost_samples counts the samples
// with no position at the monitor beyond those (messages lost on the way or by the monitor itself),
// never mixed in.
void add_message_counts(Summary& summary, const TraceBuilder& builder);

// How far a run got, and whether what the monitor holds of it is whole (summary.json's `completed`,
// `samples_expected`, `samples_seen`, `log_complete`). Adds a failure naming why
// whenever the run did not reach its last sample, the plant did not report its stop, or samples
// were lost (positions beyond the plant's own overruns, or truth of published samples).
struct RunEnd {
  bool plant_stopped = false;  // the plant's "stopped" event arrived
  std::string source;          // "the run" (live) or "the log FILE" (replay), for the failure texts
};
void add_completeness(Summary& summary, const TraceBuilder& builder, const RunEnd& end);

// The most runs skipped_runs() lists (a reader that must have them all, such as a replay of a
// launch's gaps, checks the count against it).
inline constexpr size_t kSkippedRunsListed = 10000;

class TraceBuilder {
 public:
  TraceBuilder(double sample_time_s, int64_t expected_samples);

  void on_position(int64_t seq, double measured);
  // measured_position: the position that went out for the sample (plant_truth_t.measured_position).
  // When the position message for seq has not come, it stands in for it: the sample is not lost
  // (counts().positions_from_truth), and a position message that comes after it is taken quietly.
  // Returns whether the entry was taken (false: a duplicate, out of the run, or a bad seq).
  bool on_truth(int64_t seq, double true_position, double velocity, double applied_u,
                double output_disturbance, bool control_missed,
                std::optional<double> measured_position = std::nullopt);
  void on_control(int64_t seq, double u0, double reference, int mode, bool saturated);
  // The control answering seq as the plant received it, from its truth batch
  // (plant_truth_t.answer_*): it stands in for a control message that has not come
  // (counts().controls_from_truth), as on_truth's measured position does for a position. Only for
  // an entry on_truth took: a second copy of a batch (a duplicate or a rogue one) must not write a
  // control.
  void on_control_from_truth(int64_t seq, double u0, double reference, int mode, bool saturated);
  void on_reference(int64_t seq, double position, double target, double feedforward, bool seeking,
                    int64_t seek_id);
  // A reference run seq .. last_seq (reference_t), clipped to the run.
  void on_reference_run(int64_t seq, int64_t last_seq, double position, double target,
                        double feedforward, bool seeking, int64_t seek_id);
  void on_timing(const LoopTimingStats& stats);  // the latest report per process wins
  void on_unknown() { ++counts_.unknown; }
  // The launch's key (common/launch_key.hpp): a hot message with another is counted in bad_key and
  // not taken.
  void expect_launch_key(uint64_t key) {
    launch_key_ = key;
    launch_key_known_ = true;
  }
  // Whether a hot message's key is the launch's (counted in bad_key when not). A builder told no
  // key takes the first hot message's: a replay of a log whose launch.key is not beside it.
  bool launch_key_ok(uint64_t key) {
    if (!launch_key_known_) expect_launch_key(key);
    if (key == launch_key_) return true;
    ++counts_.bad_key;
    return false;
  }
  void on_event() { ++counts_.events; }

  // The trace up to the last sample that has a position; samples with no control are marked missed.
  Trace finish() const;
  std::vector<LoopTimingStats> timing() const;
  const MessageCounts& counts() const { return counts_; }
  int64_t last_position_seq() const { return last_position_; }
  int64_t expected_samples() const { return expected_; }
  // Samples up to the last position with no position message (the plant's overruns and losses
  // alike).
  int64_t skipped_samples() const;
  // [[first sample, length], ...] of the runs skipped_samples counts, at most kSkippedRunsListed of
  // them.
  nlohmann::json skipped_runs() const;
  int64_t positions_seen() const;  // distinct samples with a position
  // Samples up to the last position that have a position but no truth (a lost truth batch).
  int64_t truth_lost() const;
  // The plant's own skipped samples, from its latest timing report (-1: no report arrived).
  int64_t plant_overruns() const;
  // {"position": [[first seq, length], ...], "truth": ..., "control": ..., "reference": ...}: runs
  // of samples in [0, last position] with no message on that channel (at most 1,000 runs per
  // channel).
  nlohmann::json gaps() const;
  // {"position": runs, ...}: how many such runs there are in all, so that a reader knows when
  // gaps() lists only the first 1,000.
  nlohmann::json gap_runs() const;
  // 3 x std of measured - target over the last `window` samples that were not seeking (live
  // status).
  double recent_following_3sigma(int64_t window) const;
  // The PES (measured - target) of the track-following samples among the last `window`, oldest
  // first.
  std::vector<double> recent_following_pes(
      int64_t window) const;  // sample indices up to the last one with no position message

 private:
  void ensure(int64_t seq);
  // A message for seq whose value a truth batch had stood in for (`stood_in` set): clears the mark
  // and the count, and says so; the message is then taken as no duplicate.
  static bool came_after_its_stand_in(std::vector<int8_t>& stood_in, int64_t seq, int64_t& count);
  void store_control(size_t k, double u0, double reference, int mode, bool saturated);
  bool accept(int64_t seq, std::vector<int8_t>& seen, int64_t& last_seen);
  double T_;
  int64_t expected_;
  Trace t_;
  std::vector<int8_t> have_position_, have_truth_, have_control_, have_reference_;
  std::vector<int8_t>
      position_from_truth_;  // have_position_ set by on_truth, no position message (yet)
  std::vector<int8_t> control_from_truth_;  // have_control_ set by on_control_from_truth, likewise
  int64_t last_position_ = -1, last_truth_ = -1, last_control_ = -1, last_reference_ = -1;
  std::map<std::string, LoopTimingStats> timing_;
  MessageCounts counts_;
  uint64_t launch_key_ = 0;
  bool launch_key_known_ = false;
};

}  // namespace hddservo::monitor
