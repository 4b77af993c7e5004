#pragma once
// Streams planned seeks sample by sample.
//
// Seeks are planned on the non-real-time side (planner.hpp) into PlannedSeek slots from a fixed
// pool and handed over through an SPSC ring; reference(seq) runs in the real-time loop, activates a
// seek when seq reaches its start sample, and otherwise holds the last target. Calls must come with
// non-decreasing seq.
#include <array>
#include <cstdint>
#include <vector>

#include "common/reference.hpp"
#include "common/spsc_ring.hpp"
#include "refgen/planner.hpp"

namespace hddservo::refgen {

struct PlannedSeek {
  int64_t id = 0;
  int64_t start_seq = 0;  // first sample of the profile
  double from = 0.0, to = 0.0;
  std::vector<ReferenceSample> samples;
};

class ReferenceStreamer {
 public:
  static constexpr size_t kPoolSize =
      64;  // a scenario's seeks are all submitted before the plant starts

  explicit ReferenceStreamer(double initial_position);

  // Non-real-time side: a free slot to plan into (nullptr when all are in use), then hand it over.
  PlannedSeek* acquire_slot();
  bool submit(PlannedSeek* slot);
  void release_slot(PlannedSeek* slot);  // give back a slot that was acquired but not submitted
  // The target the next submitted seek starts from (the last submitted seek's target).
  double planning_origin() const { return planning_origin_; }
  void set_planning_origin(double p) { planning_origin_ = p; }

  // Real-time side: the reference for sample seq. Never allocates or blocks.
  Reference reference(int64_t seq) noexcept;
  // Reclaims slots the real-time side has finished with (non-real-time side).
  void reclaim();

 private:
  std::array<PlannedSeek, kPoolSize> pool_;
  std::array<bool, kPoolSize> in_use_{};
  SpscRing<PlannedSeek*, kPoolSize> to_rt_;
  SpscRing<PlannedSeek*, kPoolSize> from_rt_;
  PlannedSeek* active_ = nullptr;
  PlannedSeek* pending_ = nullptr;  // popped but not yet started
  Reference hold_;
  double planning_origin_;
};

}  // namespace hddservo::refgen
