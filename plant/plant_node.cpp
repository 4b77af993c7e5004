#include "plant/plant_node.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace hddservo::plant {
namespace {

bool all_finite(const ControlOutput& out) noexcept {
  for (int i = 0; i < out.n_u; ++i)
    if (!std::isfinite(out.u[i])) return false;
  for (int h = 0; h < out.n_ahead; ++h)
    for (int i = 0; i < out.n_u; ++i)
      if (!std::isfinite(out.u_ahead[h][i])) return false;
  return true;
}

}  // namespace

std::string describe(const PlantNodeCounts& c) {
  auto n = [](int64_t v) { return std::to_string(v); };
  return "deadline misses " + n(c.deadline_misses) + " (" + n(c.predicted) +
         " bridged by predictions, " + n(c.held) + " held), skipped samples " + n(c.skipped) +
         ", controls accepted " + n(c.accepted) + ", refused: stale " + n(c.stale) + ", future " +
         n(c.future) + ", non-finite " + n(c.not_finite) + ", wrong sender " + n(c.wrong_sender) +
         ", bad size " + n(c.bad_size) + ", duplicates " + n(c.duplicates) + ", out of order " +
         n(c.out_of_order) + ", bad key " + n(c.bad_key);
}

std::string counts_json(const PlantNodeCounts& c) {
  std::string s = "{";
  auto add = [&](const char* key, int64_t v) {
    s += std::string(s.size() > 1 ? ", " : "") + "\"" + key + "\": " + std::to_string(v);
  };
  add("ticks", c.ticks);
  add("skipped", c.skipped);
  add("skipped_run", c.skipped_run);
  add("deadline_misses", c.deadline_misses);
  add("accepted", c.accepted);
  add("wrong_sender", c.wrong_sender);
  add("bad_key", c.bad_key);
  add("bad_size", c.bad_size);
  add("not_finite", c.not_finite);
  add("stale", c.stale);
  add("future", c.future);
  add("duplicates", c.duplicates);
  add("out_of_order", c.out_of_order);
  return s + "}";
}

PlantNode::PlantNode(PlantEmulator& emulator, const PlantNodeConfig& config)
    : emulator_(emulator), config_(config) {
  held_.seq = -1;
}

namespace {

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

}  // namespace

std::string safety_report_json(const PlantNode& node, const PlantEmulator& emulator) {
  const SafetyCounts& c = node.safety();
  const SafetyConfig& cfg = emulator.safety();
  const double T = emulator.info().sample_time_s;
  const bool latched = c.latched_seq >= 0;
  auto i = [](int64_t v) { return std::to_string(v); };
  auto seq_or_null = [](int64_t v) { return v >= 0 ? std::to_string(v) : std::string("null"); };
  std::string j = "{";
  j += "\"retracts\": " + i(c.retracts);
  j += ", \"cause\": " +
       (latched ? "\"" + std::string(to_string(c.cause)) + "\"" : std::string("null"));
  j += ", \"latched_seq\": " + seq_or_null(c.latched_seq);
  j += ", \"last_good_seq\": " + seq_or_null(c.last_good_seq);
  j += ", \"tracks_moved_before_latch\": " +
       (latched ? json_number(c.moved_before_latch()) : std::string("null"));
  j += ", \"parked\": " + std::string(c.parked_seq >= 0 ? "true" : "false");
  j += ", \"parked_seq\": " + seq_or_null(c.parked_seq);
  j += ", \"time_to_park_s\": " +
       (c.parked_seq >= 0 && latched
            ? json_number(static_cast<double>(c.parked_seq - c.latched_seq + 1) * T)
            : std::string("null"));
  j += ", \"ignored_controls\": " + i(c.ignored_controls);
  j += ", \"resets\": " + i(c.resets);
  j += ", \"crash_stop_hits\": " + i(emulator.crash_stop_hits());
  j += ", \"min_position\": " + json_number(c.min_position);
  j += ", \"max_position\": " + json_number(c.max_position);
  j += ", \"watchdog_samples\": " + i(node.config().watchdog_samples);
  j += ", \"watchdog_timeout_s\": " +
       json_number(static_cast<double>(node.config().watchdog_samples) * T);
  j += ", \"inner_crash_stop\": " + json_number(cfg.inner_crash_stop);
  j += ", \"outer_crash_stop\": " + json_number(cfg.outer_crash_stop);
  j += ", \"crash_stop_restitution\": " + json_number(cfg.crash_stop_restitution);
  j += ", \"park_position\": " + json_number(cfg.park_position);
  j += ", \"retract_velocity\": " + json_number(cfg.retract_velocity);
  j += ", \"retract_input_limit\": " + json_number(emulator.retract_input_limit());
  j += ", \"retract_gain\": " + json_number(emulator.retract_gain());
  return j + "}";
}

std::string describe_retract(const PlantNode& node, const PlantEmulator& emulator) {
  const SafetyCounts& c = node.safety();
  const double T = emulator.info().sample_time_s;
  return "RETRACT latched at sample " + std::to_string(c.latched_seq) + ", cause " +
         to_string(c.cause) + ": no valid control since sample " + std::to_string(c.last_good_seq) +
         " (" + std::to_string(node.config().watchdog_samples) + " held periods = " +
         std::to_string(static_cast<double>(node.config().watchdog_samples) * T * 1e3) +
         " ms past the control-ahead horizon); the head moved " +
         std::to_string(c.moved_before_latch()) + " " + emulator.info().output_unit +
         " since; retracting to the ramp at " + std::to_string(emulator.safety().park_position);
}

const char* to_string(RetractCause c) noexcept {
  switch (c) {
    case RetractCause::watchdog:
      return "watchdog";
    case RetractCause::none:
      break;
  }
  return "none";
}

ControlVerdict PlantNode::on_control(const ControlAnswer& c, int64_t arrival_ns) noexcept {
  auto refuse = [](int64_t& count, ControlVerdict v) {
    ++count;
    return v;
  };
  if (c.sender_id != config_.controller_id)
    return refuse(counts_.wrong_sender, ControlVerdict::wrong_sender);
  if (c.out.n_u < 1 || c.out.n_u > kMaxSubsteps || c.out.n_ahead < 0 || c.out.n_ahead > kMaxAhead)
    return refuse(counts_.bad_size, ControlVerdict::bad_size);
  if (!all_finite(c.out)) return refuse(counts_.not_finite, ControlVerdict::not_finite);
  // After the form checks, so that a malformed message is counted by what is wrong with its form.
  if (c.launch_key != config_.launch_key) return refuse(counts_.bad_key, ControlVerdict::bad_key);
  if (c.seq > last_published_) return refuse(counts_.future, ControlVerdict::future);
  // Arrival order (a negative seq is never the controller's: it is stale below, and leaves the
  // order alone).
  if (c.seq >= 0 && last_received_seq_ >= 0) {
    if (c.seq == last_received_seq_) return refuse(counts_.duplicates, ControlVerdict::duplicate);
    if (c.seq < last_received_seq_)
      return refuse(counts_.out_of_order, ControlVerdict::out_of_order);
  }
  if (c.seq >= 0) last_received_seq_ = c.seq;
  // A well-formed control in order: while RETRACT is latched it is ignored (the malformed and
  // misordered ones above are counted by their cause whatever the latch, so that a fault's count
  // never depends on whether a stall latched a retract meanwhile).
  if (retracting_) return refuse(safety_.ignored_controls, ControlVerdict::retracting);
  // Not newer than the newest control accepted (>= -1, so this also refuses every negative seq,
  // before the subtraction below, which overflows for seq = -2^63: a case of
  // tests/fuzz/plant_control_fuzz.cpp).
  if (c.seq <= newest_seq()) return refuse(counts_.stale, ControlVerdict::stale);
  // It answers the last published sample, or an older one whose predictions reach the period after
  // it.
  const bool reaches_next_period = last_published_ - c.seq - 1 < c.out.n_ahead;
  if (c.seq < last_published_ && !reaches_next_period)
    return refuse(counts_.stale, ControlVerdict::stale);
  if (n_pending_ == kMaxPending)
    promote(pending_[0].arrival_ns);  // full (no honest controller): the oldest goes in force
  pending_[static_cast<size_t>(n_pending_++)] = {c, arrival_ns};
  ++counts_.accepted;
  return ControlVerdict::accepted;
}

void PlantNode::promote(int64_t deadline_ns) noexcept {
  int newest = -1;
  for (int i = 0; i < n_pending_; ++i)
    if (pending_[static_cast<size_t>(i)].arrival_ns <= deadline_ns) newest = i;
  if (newest < 0) return;
  held_ = pending_[static_cast<size_t>(newest)].control;
  held_arrival_ns_ = pending_[static_cast<size_t>(newest)].arrival_ns;
  const int kept = n_pending_ - newest - 1;
  for (int i = 0; i < kept; ++i)
    pending_[static_cast<size_t>(i)] = pending_[static_cast<size_t>(newest + 1 + i)];
  n_pending_ = kept;
}

int64_t PlantNode::answer_arrival_ns() const noexcept {
  if (!started()) return kAlwaysInTime;
  if (n_pending_ > 0) {
    const Pending& p = pending_[static_cast<size_t>(n_pending_ - 1)];
    return p.control.seq == last_published_ ? p.arrival_ns : kNoArrival;
  }
  return held_.seq == last_published_ ? held_arrival_ns_ : kNoArrival;
}

const PlantSample* PlantNode::on_tick(int64_t k, int64_t deadline_ns) noexcept {
  if (k >= config_.samples || k <= last_published_ || k < 0) return nullptr;
  promote(deadline_ns);
  const PlantSample* s = nullptr;
  if (!started()) {
    // The model starts on the first tick, whatever its index.
    s = &emulator_.start(config_.initial_position, k);
    counts_.skipped += k;
    safety_.position_at_last_good = s->true_position;  // at rest where the run starts
    safety_.min_position = safety_.max_position = s->true_position;
  } else {
    const int64_t unpublished = k - last_published_ - 1;
    counts_.skipped += unpublished;
    const int64_t h = held_.seq < 0 ? kMaxAhead : last_published_ - held_.seq - 1;
    const bool covered = held_.seq == last_published_ || (held_.seq >= 0 && h < held_.out.n_ahead);
    // Armed once the first control has been accepted (a drive's watchdog arms when the servo
    // locks): the first answers of a freshly started controller may take longer than the watchdog,
    // and until one arrives the head rests where it started with no input.
    const bool armed = config_.watchdog_samples > 0 && counts_.accepted > 0;
    if (!retracting_ && !covered && armed && consecutive_held_ >= config_.watchdog_samples) {
      // No valid control for watchdog_samples periods past the horizon: latch RETRACT for this
      // period on.
      retracting_ = true;
      ++safety_.retracts;
      safety_.cause = RetractCause::watchdog;
      safety_.latched_seq = k;
      safety_.position_at_latch = emulator_.last().true_position;
      safety_.parked_seq = -1;
    }
    // Of the unpublished periods, those the held answer's plan covers run below (skipped_run); the
    // rest are a pause of the model, but not of the disk: it turned on, so the disturbances move on
    // first and y_k carries sector k's run-out, as it would have without the overrun.
    const int64_t planned =
        held_.seq < 0 || retracting_
            ? 0
            : std::clamp<int64_t>(held_.seq + held_.out.n_ahead - last_published_, 0, unpublished);
    emulator_.let_time_pass(unpublished - planned);
    if (retracting_) {
      s = &emulator_.step_retract();
      if (s->parked && safety_.parked_seq < 0) safety_.parked_seq = k;
    } else {
      const bool missed = held_.seq != last_published_;
      if (missed) {
        ++counts_.deadline_misses;
        ++(covered ? counts_.predicted : counts_.held);
      }
      // The period after sample p = last_published_: the answer to p, else its newest prediction,
      // else held.
      s = &step_period_after(last_published_, missed);
      // The periods of skipped indices that the answer and its predictions cover run in wall time,
      // with the inputs the controller chose for them (u_ahead[0], u_ahead[1], ...: what a law's
      // catch-up over a gap assumes); the rest of a longer gap is a pause, since the emulator is
      // not run on with an input nobody chose. None of them is a deadline miss or a held period: no
      // control could answer an unpublished sample.
      for (int64_t from = last_published_ + 1;
           from < k && held_.seq >= 0 && from - held_.seq <= held_.out.n_ahead; ++from) {
        safety_.min_position = std::min(safety_.min_position, s->true_position);
        safety_.max_position = std::max(safety_.max_position, s->true_position);
        s = &step_period_after(from, missed);
        ++counts_.skipped_run;
      }
    }
    if (!retracting_) {
      consecutive_held_ = covered ? 0 : consecutive_held_ + 1;
      if (covered) {
        safety_.last_good_seq = k;
        safety_.position_at_last_good = s->true_position;
      }
    }
  }
  safety_.min_position = std::min(safety_.min_position, s->true_position);
  safety_.max_position = std::max(safety_.max_position, s->true_position);
  last_published_ = k;
  ++counts_.ticks;
  return s;
}

const PlantSample& PlantNode::step_period_after(int64_t from, bool tick_missed) noexcept {
  const int64_t d =
      held_.seq < 0 ? -1 : from - held_.seq;  // 0: the answer to `from`; d >= 1: prediction d - 1
  if (d == 0) return emulator_.step(held_.out.u, held_.out.n_u, AppliedInput::control);
  // After an unpublished sample the prediction is the controller's own choice for the period, not a
  // stand-in for a late answer: applied as a control, unless this tick's answer was late. The
  // published sample's flags then say what the node counted for the tick (a miss or none), whatever
  // the overrun ran.
  const AppliedInput source =
      from > last_published_ && !tick_missed ? AppliedInput::control : AppliedInput::prediction;
  if (d >= 1 && d <= held_.out.n_ahead)
    return emulator_.step(held_.out.u_ahead[d - 1], held_.out.n_u, source);
  return emulator_.step(nullptr, 0, AppliedInput::held);
}

bool PlantNode::reset_retract() noexcept {
  if (!retracting_) return false;
  retracting_ = false;
  consecutive_held_ = 0;
  ++safety_.resets;
  emulator_.leave_ramp();
  return true;
}

}  // namespace hddservo::plant
