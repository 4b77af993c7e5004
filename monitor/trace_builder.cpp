#include "monitor/trace_builder.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace hddservo::monitor {

TraceBuilder::TraceBuilder(double sample_time_s, int64_t expected_samples)
    : T_(sample_time_s), expected_(expected_samples) {
  t_.sample_time_s = sample_time_s;
  ensure(expected_samples > 0 ? expected_samples - 1 : 0);
}

void TraceBuilder::ensure(int64_t seq) {
  const auto need = static_cast<size_t>(seq + 1);
  if (need <= t_.size()) return;
  const size_t n = std::max(need, t_.size() * 2);
  t_.resize(n);
  for (auto* v : {&have_position_, &have_truth_, &have_control_, &have_reference_,
                  &position_from_truth_, &control_from_truth_})
    v->resize(n, 0);
}

bool TraceBuilder::accept(int64_t seq, std::vector<int8_t>& seen, int64_t& last_seen) {
  if (seq < 0) {
    ++counts_.bad_values;
    return false;
  }
  // The run has `expected_` samples: a seq past it is a rogue or corrupt message (it must neither
  // grow the trace without bound nor count as the run's progress).
  if (expected_ > 0 && seq >= expected_) {
    ++counts_.out_of_run;
    return false;
  }
  ensure(seq);
  if (seen[static_cast<size_t>(seq)]) {
    ++counts_.duplicates;
    return false;
  }
  if (seq < last_seen) ++counts_.out_of_order;
  last_seen = std::max(last_seen, seq);
  seen[static_cast<size_t>(seq)] = 1;
  return true;
}

bool TraceBuilder::came_after_its_stand_in(std::vector<int8_t>& stood_in, int64_t seq,
                                           int64_t& count) {
  if (seq < 0 || seq >= static_cast<int64_t>(stood_in.size()) ||
      !stood_in[static_cast<size_t>(seq)])
    return false;
  stood_in[static_cast<size_t>(seq)] = 0;
  --count;
  return true;
}

void TraceBuilder::on_position(int64_t seq, double measured) {
  ++counts_.positions;
  if (!std::isfinite(
          measured)) {  // kept out of the trace: a NaN PES made the summary's 3-sigma NaN
    ++counts_.bad_values;
    ++counts_.non_finite_positions;
    return;
  }
  // A truth batch stood in for this message, which came after all (the intake drained the truth
  // queue first): the sample was not lost, and this is no duplicate. The message's value wins.
  if (!came_after_its_stand_in(position_from_truth_, seq, counts_.positions_from_truth) &&
      !accept(seq, have_position_, last_position_))
    return;
  t_.measured[static_cast<size_t>(seq)] = measured;
}

bool TraceBuilder::on_truth(int64_t seq, double true_position, double velocity, double applied_u,
                            double output_disturbance, bool control_missed,
                            std::optional<double> measured_position) {
  ++counts_.truths;
  if (!std::isfinite(true_position)) {  // not a head position: the entry is not taken
    ++counts_.bad_values;
    ++counts_.non_finite_truths;
    return false;
  }
  if (!accept(seq, have_truth_, last_truth_)) return false;
  const auto k = static_cast<size_t>(seq);
  if (measured_position && !have_position_[k]) {
    // The position message for k is missing: the plant published k (its truth says so), and the
    // batch carries what went out. A non-finite value is a bad value, not a position.
    if (std::isfinite(*measured_position)) {
      have_position_[k] = position_from_truth_[k] = 1;
      last_position_ = std::max(last_position_, seq);
      t_.measured[k] = *measured_position;
      ++counts_.positions_from_truth;
    } else {
      ++counts_.bad_values;
      ++counts_.non_finite_truths;
    }
  }
  t_.true_position[k] = true_position;
  t_.velocity[k] = velocity;
  t_.applied_u[k] = applied_u;
  t_.output_disturbance[k] = output_disturbance;
  t_.control_missed[k] = control_missed ? 1 : 0;
  return true;
}

void TraceBuilder::on_control(int64_t seq, double u0, double reference, int mode, bool saturated) {
  ++counts_.controls;
  if (!std::isfinite(u0)) ++counts_.bad_values;
  // As for positions: a truth batch stood in for this message, which came after all.
  if (!came_after_its_stand_in(control_from_truth_, seq, counts_.controls_from_truth) &&
      !accept(seq, have_control_, last_control_))
    return;
  store_control(static_cast<size_t>(seq), u0, reference, mode, saturated);
}

void TraceBuilder::store_control(size_t k, double u0, double reference, int mode, bool saturated) {
  t_.u[k] = u0;
  t_.reference[k] = reference;
  t_.mode[k] = static_cast<int8_t>(mode);
  t_.saturated[k] = saturated ? 1 : 0;
}

void TraceBuilder::on_control_from_truth(int64_t seq, double u0, double reference, int mode,
                                         bool saturated) {
  if (seq < 0 || (expected_ > 0 && seq >= expected_) || !std::isfinite(u0) ||
      !std::isfinite(reference)) {
    ++counts_.bad_values;
    return;
  }
  ensure(seq);
  const auto k = static_cast<size_t>(seq);
  if (have_control_[k]) return;  // the message came: it is the record
  have_control_[k] = control_from_truth_[k] = 1;
  last_control_ = std::max(last_control_, seq);
  ++counts_.controls_from_truth;
  store_control(k, u0, reference, mode, saturated);
}

void TraceBuilder::on_reference_run(int64_t seq, int64_t last_seq, double position, double target,
                                    double feedforward, bool seeking, int64_t seek_id) {
  // The refgen streams up to its lead past the run's end: those samples are not the run's.
  const int64_t last = expected_ > 0 ? std::min(last_seq, expected_ - 1) : last_seq;
  // A run that goes backwards, or starts before sample 0 (no sender makes one: a rogue or corrupt
  // message), is one bad value: walking one from seq = -9.2e18 up to the run would hang the monitor
  // (a case of tests/fuzz/monitor_ingest_fuzz.cpp).
  if (last_seq < seq || seq < 0) {
    ++counts_.references;
    ++counts_.bad_values;
    return;
  }
  for (int64_t q = seq; q <= last; ++q)
    on_reference(q, position, target, feedforward, seeking, seek_id);
}

void TraceBuilder::on_reference(int64_t seq, double position, double target, double feedforward,
                                bool seeking, int64_t seek_id) {
  ++counts_.references;
  if (!accept(seq, have_reference_, last_reference_)) return;
  const auto k = static_cast<size_t>(seq);
  // The controller's control_t carries the reference it used; this one fills the seek bookkeeping.
  if (!have_control_[k]) t_.reference[k] = position;
  t_.target[k] = target;
  t_.feedforward[k] = feedforward;
  t_.seeking[k] = seeking ? 1 : 0;
  t_.seek_id[k] = seek_id;
}

void TraceBuilder::on_timing(const LoopTimingStats& s) {
  ++counts_.timing_reports;
  timing_[s.process] = s;
}

Trace TraceBuilder::finish() const {
  Trace t = t_;
  t.resize(static_cast<size_t>(last_position_ + 1));
  // A gap is never read as a value: samples the plant never published (its own overruns: the model
  // paused through them) or whose position was lost hold the last known values; a sample whose
  // truth was lost takes its measured position as the head's position (the best estimate the log
  // holds; a lost truth batch read as position 0 would be a 1000-track overshoot), with velocity
  // and input held. The gaps themselves are listed by channel in summary.json (gaps()). Each value
  // is held only where its own message is missing: a sample whose position was lost keeps the
  // truth, control and reference that did arrive for it.
  for (size_t k = 0; k < t.size(); ++k) {
    if (!have_position_[k] && k > 0) {
      t.measured[k] = t.measured[k - 1];
      if (!have_truth_[k]) {
        t.true_position[k] = t.true_position[k - 1];
        t.applied_u[k] = t.applied_u[k - 1];
      }
      if (!have_control_[k]) t.u[k] = t.u[k - 1];
      if (!have_control_[k] && !have_reference_[k]) t.reference[k] = t.reference[k - 1];
    } else if (have_position_[k] && !have_truth_[k]) {
      t.true_position[k] = t.measured[k];
      if (k > 0) {
        t.velocity[k] = t.velocity[k - 1];
        t.applied_u[k] = t.applied_u[k - 1];
        t.output_disturbance[k] = t.output_disturbance[k - 1];
      }
    }
    if (!have_reference_[k] && k > 0) {
      t.target[k] = t.target[k - 1];
      t.seek_id[k] = t.seek_id[k - 1];
    }
    // The reference comes with the control message (the one the law used) or else the reference
    // message; with both lost the plot shows the last one rather than a drop to 0. (u stays 0: it
    // feeds the digest, and no control is what arrived.)
    if (!have_control_[k] && !have_reference_[k] && have_position_[k] && k > 0)
      t.reference[k] = t.reference[k - 1];
  }
  return t;
}

double TraceBuilder::recent_following_3sigma(int64_t window) const {
  double sum = 0.0, sq = 0.0;
  int64_t n = 0;
  for (int64_t k = last_position_; k >= 0 && k > last_position_ - window; --k) {
    const auto i = static_cast<size_t>(k);
    if (!have_position_[i] || !have_reference_[i] || t_.seeking[i]) continue;
    const double e = t_.measured[i] - t_.target[i];
    sum += e;
    sq += e * e;
    ++n;
  }
  if (n < 2) return 0.0;
  const double mean = sum / static_cast<double>(n);
  return 3.0 * std::sqrt(std::max(
                   0.0, (sq - static_cast<double>(n) * mean * mean) / static_cast<double>(n - 1)));
}

std::vector<double> TraceBuilder::recent_following_pes(int64_t window) const {
  std::vector<double> pes;
  for (int64_t k = std::max<int64_t>(0, last_position_ - window + 1); k <= last_position_; ++k) {
    const auto i = static_cast<size_t>(k);
    if (!have_position_[i] || !have_reference_[i] || t_.seeking[i]) continue;
    pes.push_back(t_.measured[i] - t_.target[i]);
  }
  return pes;
}

int64_t TraceBuilder::skipped_samples() const {
  int64_t n = 0;
  for (int64_t k = 0; k <= last_position_; ++k) n += have_position_[static_cast<size_t>(k)] ? 0 : 1;
  return n;
}

int64_t TraceBuilder::positions_seen() const {
  int64_t n = 0;
  for (int64_t k = 0; k <= last_position_; ++k) n += have_position_[static_cast<size_t>(k)];
  return n;
}

int64_t TraceBuilder::truth_lost() const {
  int64_t n = 0;
  for (int64_t k = 0; k <= last_position_; ++k) {
    const auto i = static_cast<size_t>(k);
    n += have_position_[i] && !have_truth_[i] ? 1 : 0;
  }
  return n;
}

int64_t TraceBuilder::plant_overruns() const {
  const auto it = timing_.find("plant");
  return it == timing_.end() ? -1 : it->second.overruns;
}

namespace {
// Runs of samples in [0, last] with no message: [first seq, length] of the first `listed_max`, and
// how many runs there are in all.
std::pair<nlohmann::json, int64_t> missing_runs(const std::vector<int8_t>& have, int64_t last,
                                                size_t listed_max) {
  nlohmann::json listed = nlohmann::json::array();
  int64_t total = 0;
  for (int64_t k = 0; k <= last; ++k) {
    if (have[static_cast<size_t>(k)]) continue;
    int64_t end = k;
    while (end <= last && !have[static_cast<size_t>(end)]) ++end;
    if (listed.size() < listed_max) listed.push_back({k, end - k});
    ++total;
    k = end;
  }
  return {std::move(listed), total};
}
constexpr size_t kGapRunsListed = 1000;
}  // namespace

nlohmann::json TraceBuilder::gaps() const {
  return {{"position", missing_runs(have_position_, last_position_, kGapRunsListed).first},
          {"truth", missing_runs(have_truth_, last_position_, kGapRunsListed).first},
          {"control", missing_runs(have_control_, last_position_, kGapRunsListed).first},
          {"reference", missing_runs(have_reference_, last_position_, kGapRunsListed).first}};
}

nlohmann::json TraceBuilder::gap_runs() const {
  return {{"position", missing_runs(have_position_, last_position_, 0).second},
          {"truth", missing_runs(have_truth_, last_position_, 0).second},
          {"control", missing_runs(have_control_, last_position_, 0).second},
          {"reference", missing_runs(have_reference_, last_position_, 0).second}};
}

namespace {
// Positions missing at the monitor beyond the plant's own skipped samples: lost on the way or by a
// starved monitor. Without the plant's timing report (plant_overruns() < 0) every missing one
// counts as lost.
int64_t monitor_lost_positions(const TraceBuilder& b) {
  const int64_t missing = b.skipped_samples();
  const int64_t plant_skipped = b.plant_overruns();
  return plant_skipped < 0 ? missing : std::max<int64_t>(0, missing - plant_skipped);
}
}  // namespace

void add_completeness(Summary& summary, const TraceBuilder& b, const RunEnd& end) {
  const int64_t expected = b.expected_samples();
  const int64_t seen = b.positions_seen();
  const bool reached_end = expected > 0 && b.last_position_seq() == expected - 1;
  const bool completed = reached_end && end.plant_stopped;
  const int64_t plant_skipped = b.plant_overruns();
  const int64_t lost_positions = monitor_lost_positions(b);
  const int64_t lost_truth = b.truth_lost();
  const bool whole = lost_positions == 0 && lost_truth == 0;
  summary.completed = completed;
  summary.ended_early = false;  // the launcher sets it when a process ended before the run did
  summary.samples_expected = expected;
  summary.samples_seen = seen;
  summary.log_complete = whole;
  auto fail = [&summary](const std::string& why) { summary.fail(why); };
  if (!reached_end)
    fail(end.source + " ends at sample " + std::to_string(b.last_position_seq()) + " of " +
         std::to_string(expected) + " (samples 0.." + std::to_string(expected - 1) +
         "): it did not reach its last sample");
  if (!end.plant_stopped) fail("the plant did not report a clean stop in " + end.source);
  if (!whole)
    fail(end.source + " is incomplete: " + std::to_string(lost_positions) +
         " position samples lost (beyond the plant's " +
         std::to_string(std::max<int64_t>(0, plant_skipped)) + " own skipped samples), " +
         std::to_string(lost_truth) + " truth samples lost (gaps by channel and seq in `gaps`)");
}

void add_message_counts(Summary& summary, const TraceBuilder& builder) {
  const MessageCounts& c = builder.counts();
  summary.messages = MessagesSection{.positions = c.positions,
                                     .truths = c.truths,
                                     .controls = c.controls,
                                     .references = c.references,
                                     .timing_reports = c.timing_reports,
                                     .events = c.events,
                                     .duplicates = c.duplicates,
                                     .out_of_order = c.out_of_order,
                                     .bad_values = c.bad_values,
                                     .non_finite_positions = c.non_finite_positions,
                                     .non_finite_truths = c.non_finite_truths,
                                     .unknown = c.unknown,
                                     .out_of_run = c.out_of_run,
                                     .bad_key = c.bad_key,
                                     .positions_from_truth = c.positions_from_truth,
                                     .controls_from_truth = c.controls_from_truth};
  const int64_t plant_skipped = builder.plant_overruns();
  summary.skipped_samples =
      plant_skipped < 0 ? Nullable<int64_t>() : Nullable<int64_t>(plant_skipped);
  summary.monitor_lost_samples = monitor_lost_positions(builder);
  summary.skipped_runs = builder.skipped_runs().get<std::vector<SampleRun>>();
  summary.gaps = builder.gaps().get<PerChannel<std::vector<SampleRun>>>();
  summary.gap_runs = builder.gap_runs().get<PerChannel<int64_t>>();
}

nlohmann::json TraceBuilder::skipped_runs() const {
  // [first skipped sample, run length] per run of samples the plant never published.
  return missing_runs(have_position_, last_position_, kSkippedRunsListed).first;
}

std::vector<LoopTimingStats> TraceBuilder::timing() const {
  std::vector<LoopTimingStats> v;
  for (const auto& [name, s] : timing_) v.push_back(s);
  return v;
}

}  // namespace hddservo::monitor
