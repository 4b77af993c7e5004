#include "refgen/streamer.hpp"

namespace hddservo::refgen {

ReferenceStreamer::ReferenceStreamer(double initial_position) : planning_origin_(initial_position) {
  hold_.position = hold_.target = initial_position;
}

PlannedSeek* ReferenceStreamer::acquire_slot() {
  reclaim();
  for (size_t i = 0; i < kPoolSize; ++i)
    if (!in_use_[i]) {
      in_use_[i] = true;
      return &pool_[i];
    }
  return nullptr;
}

bool ReferenceStreamer::submit(PlannedSeek* slot) {
  if (!to_rt_.try_push(slot)) return false;
  planning_origin_ = slot->to;
  return true;
}

void ReferenceStreamer::release_slot(PlannedSeek* slot) {
  in_use_[static_cast<size_t>(slot - pool_.data())] = false;
}

void ReferenceStreamer::reclaim() {
  PlannedSeek* done = nullptr;
  while (from_rt_.try_pop(done)) in_use_[static_cast<size_t>(done - pool_.data())] = false;
}

Reference ReferenceStreamer::reference(int64_t seq) noexcept {
  if (pending_ == nullptr) to_rt_.try_pop(pending_);
  if (pending_ != nullptr && seq >= pending_->start_seq) {
    if (active_ != nullptr) from_rt_.try_push(active_);
    active_ = pending_;
    pending_ = nullptr;
    // A seek handed over after its start sample was already streamed starts now, from its first
    // sample.
    if (seq > active_->start_seq) active_->start_seq = seq;
    hold_.target = active_->to;
    hold_.seek_id = active_->id;
  }
  if (active_ != nullptr) {
    const int64_t j = seq - active_->start_seq;
    const auto n = static_cast<int64_t>(active_->samples.size());
    if (j < n) {
      const ReferenceSample& s = active_->samples[static_cast<size_t>(j)];
      Reference r = hold_;
      r.position = s.position;
      r.velocity = s.velocity;
      r.current = s.current;
      r.feedforward = s.feedforward;
      r.seeking = j < n - 1;
      return r;
    }
    hold_.position = active_->to;
  }
  Reference r = hold_;
  r.velocity = r.current = r.feedforward = 0.0;
  r.seeking = false;
  return r;
}

}  // namespace hddservo::refgen
