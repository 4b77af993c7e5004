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

ControlVerdict PlantNode::on_control(const ControlAnswer& c) noexcept {
  auto refuse = [](int64_t& count, ControlVerdict v) {
    ++count;
    return v;
  };
  if (c.sender_id != config_.controller_id) return refuse(counts_.wrong_sender, ControlVerdict::wrong_sender);
  if (c.out.n_u < 1 || c.out.n_u > kMaxSubsteps || c.out.n_ahead < 0 || c.out.n_ahead > kMaxAhead)
    return refuse(counts_.bad_size, ControlVerdict::bad_size);
  if (!all_finite(c.out)) return refuse(counts_.not_finite, ControlVerdict::not_finite);
  if (c.seq > last_published_) return refuse(counts_.future, ControlVerdict::future);
  // Not newer than the control already held (held_.seq >= -1, so this also refuses every negative seq,
  // before the subtraction below: with seq = -2^63 it overflowed, found by tests/fuzz/plant_control_fuzz.cpp).
  if (c.seq <= held_.seq) return refuse(counts_.stale, ControlVerdict::stale);
  // It answers the last published sample, or an older one whose predictions reach the period after it.
  const bool reaches_next_period = last_published_ - c.seq - 1 < c.out.n_ahead;
  if (c.seq < last_published_ && !reaches_next_period) return refuse(counts_.stale, ControlVerdict::stale);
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
  } else {
    counts_.skipped += k - last_published_ - 1;
    if (held_.seq == last_published_) {
      s = &emulator_.step(held_.out.u, held_.out.n_u, AppliedInput::control);
    } else {
      ++counts_.deadline_misses;
      const int64_t h = held_.seq < 0 ? kMaxAhead : last_published_ - held_.seq - 1;
      if (held_.seq >= 0 && h < held_.out.n_ahead) {
        ++counts_.predicted;
        s = &emulator_.step(held_.out.u_ahead[h], held_.out.n_u, AppliedInput::prediction);
      } else {
        ++counts_.held;
        s = &emulator_.step(nullptr, 0, AppliedInput::held);
      }
    }
  }
  last_published_ = k;
  ++counts_.ticks;
  return s;
}

}  // namespace hddservo::plant
