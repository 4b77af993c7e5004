#include "plant/plant_node.hpp"

#include <cmath>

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
  return "deadline misses " + n(c.deadline_misses) + " (" + n(c.predicted) + " bridged by predictions, " + n(c.held) +
         " held), skipped samples " + n(c.skipped) + ", controls accepted " + n(c.accepted) + ", refused: stale " +
         n(c.stale) + ", future " + n(c.future) + ", non-finite " + n(c.not_finite) + ", wrong sender " +
         n(c.wrong_sender) + ", bad size " + n(c.bad_size);
}

PlantNode::PlantNode(PlantEmulator& emulator, const PlantNodeConfig& config) : emulator_(emulator), config_(config) {
  held_.seq = -1;
}

const char* to_string(RetractCause c) noexcept {
  switch (c) {
    case RetractCause::watchdog: return "watchdog";
    case RetractCause::none: break;
  }
  return "none";
}

ControlVerdict PlantNode::on_control(const ControlAnswer& c) noexcept {
  auto refuse = [](int64_t& count, ControlVerdict v) {
    ++count;
    return v;
  };
  if (retracting_) return refuse(safety_.ignored_controls, ControlVerdict::retracting);
  if (c.sender_id != config_.controller_id) return refuse(counts_.wrong_sender, ControlVerdict::wrong_sender);
  if (c.out.n_u < 1 || c.out.n_u > kMaxSubsteps || c.out.n_ahead < 0 || c.out.n_ahead > kMaxAhead)
    return refuse(counts_.bad_size, ControlVerdict::bad_size);
  if (!all_finite(c.out)) return refuse(counts_.not_finite, ControlVerdict::not_finite);
  if (c.seq > last_published_) return refuse(counts_.future, ControlVerdict::future);
  // It answers the last published sample, or an older one whose predictions reach the period after it.
  const bool reaches_next_period = last_published_ - c.seq - 1 < c.out.n_ahead;
  if (c.seq <= held_.seq || (c.seq < last_published_ && !reaches_next_period))
    return refuse(counts_.stale, ControlVerdict::stale);
  held_ = c;
  ++counts_.accepted;
  return ControlVerdict::accepted;
}

const PlantSample* PlantNode::on_tick(int64_t k) noexcept {
  if (k >= config_.samples || k <= last_published_ || k < 0) return nullptr;
  const PlantSample* s = nullptr;
  if (!started()) {
    // The model starts on the first tick, whatever its index.
    s = &emulator_.start(config_.initial_position);
    counts_.skipped += k;
    safety_.position_at_last_good = s->true_position;  // at rest where the run starts
  } else {
    counts_.skipped += k - last_published_ - 1;
    const int64_t h = held_.seq < 0 ? kMaxAhead : last_published_ - held_.seq - 1;
    const bool covered = held_.seq == last_published_ || (held_.seq >= 0 && h < held_.out.n_ahead);
    if (!retracting_ && !covered && config_.watchdog_samples > 0 && consecutive_held_ >= config_.watchdog_samples) {
      // No valid control for watchdog_samples periods past the horizon: latch RETRACT for this period on.
      retracting_ = true;
      ++safety_.retracts;
      safety_.cause = RetractCause::watchdog;
      safety_.latched_seq = k;
      safety_.position_at_latch = emulator_.last().true_position;
      safety_.parked_seq = -1;
    }
    if (retracting_) {
      s = &emulator_.step_retract();
      if (s->parked && safety_.parked_seq < 0) safety_.parked_seq = k;
    } else if (held_.seq == last_published_) {
      s = &emulator_.step(held_.out.u, held_.out.n_u, AppliedInput::control);
    } else {
      ++counts_.deadline_misses;
      if (covered) {
        ++counts_.predicted;
        s = &emulator_.step(held_.out.u_ahead[h], held_.out.n_u, AppliedInput::prediction);
      } else {
        ++counts_.held;
        s = &emulator_.step(nullptr, 0, AppliedInput::held);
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
  last_published_ = k;
  ++counts_.ticks;
  return s;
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
